"""Hook specifications: what a slowfast plugin may implement.

A plugin is a module (or object) exposed through the entry-point group
``slowfast.plugins`` whose functions carry :data:`slowfast.hookimpl`.
"""

from __future__ import annotations

from collections.abc import Callable

import pluggy

hookspec = pluggy.HookspecMarker("slowfast")
hookimpl = pluggy.HookimplMarker("slowfast")


@hookspec
def slowfast_systems(register: Callable[[object], None]) -> None:
    """Call ``register(system)`` once for every :class:`slowfast.spec.System` you provide."""


@hookspec
def slowfast_direct_kernels(register: Callable[[str, Callable], None]) -> None:
    """Call ``register(system_name, kernel)`` to offer a specialised direct-simulation kernel.

    The generic engine runs every table; a specialised kernel is an optional fast path
    with the same signature as :func:`slowfast.direct.engine.simulate`.
    """


@hookspec
def slowfast_experiments(register: Callable[[object], None]) -> None:
    """Call ``register(experiment)`` with :class:`slowfast.spec.experiments.Experiment` objects:
    published runs of your systems that ``slowfast reproduce`` should repeat."""
