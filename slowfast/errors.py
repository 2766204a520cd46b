"""Exceptions that mean "the user asked for something invalid".

The command line turns these into a one-line message and exit status 2; anything
else is a bug and keeps its traceback.
"""


class SlowfastError(Exception):
    """Base class for user-facing errors."""


class DescriptionError(SlowfastError, ValueError):
    """A system description is inconsistent (bad volume, unknown component, ...)."""


class ParameterError(SlowfastError, ValueError):
    """A parameter value is unknown or outside its allowed range."""


class PluginError(SlowfastError):
    """A plugin failed to load or returned something that is not a valid description."""
