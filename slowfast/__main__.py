"""``python -m slowfast`` is the ``slowfast`` command."""

from .cli import command

command()
