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
    """Call ``register(kernel_name, kernel)`` to offer a specialised direct-simulation kernel.

    A table selects it by setting ``Table.kernel = kernel_name``. The kernel takes
    ``(packed, opt, state0, t_grid, out, tally)`` and fills the same arrays as the
    generic one (see :mod:`slowfast.direct.engine` and the kernel toolkit,
    :mod:`slowfast.direct.toolkit`); the generic kernel still runs every table
    (``kernel="generic"``).
    """


@hookspec
def slowfast_experiments(register: Callable[[object], None]) -> None:
    """Call ``register(experiment)`` with :class:`slowfast.spec.experiments.Experiment` objects:
    published runs of your systems that ``slowfast reproduce`` should repeat."""
