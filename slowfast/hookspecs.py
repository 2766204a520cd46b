"""Hook specifications: what a slowfast plugin may implement.

A plugin is a module (or object) exposed through the entry-point group
``slowfast.plugins`` whose functions carry :data:`slowfast.hookimpl`. A hook that only
registers what the plugin defines is one line, :func:`provides`::

    slowfast_systems = provides(SYSTEM)
    slowfast_direct_kernels = provides(KERNEL)
"""

from __future__ import annotations

from collections.abc import Callable

import pluggy

hookspec = pluggy.HookspecMarker("slowfast")
hookimpl = pluggy.HookimplMarker("slowfast")


def provides(*items: object) -> Callable[[Callable[[object], None]], None]:
    """An implementation of any of the hooks below that registers ``items``, in order.

    pluggy finds a hook by the name it has in the plugin, so bind the result to the
    hook's name: ``slowfast_experiments = provides(EXPERIMENT)``.
    """

    @hookimpl
    def hook(register: Callable[[object], None]) -> None:
        for item in items:
            register(item)

    return hook


@hookspec
def slowfast_systems(register: Callable[[object], None]) -> None:
    """Call ``register(system)`` once for every :class:`slowfast.spec.System` you provide."""


@hookspec
def slowfast_direct_kernels(register: Callable[[object], None]) -> None:
    """Call ``register(kernel)`` with a :class:`slowfast.direct.kernels.Kernel` for every
    specialised direct-simulation kernel you provide.

    A table selects it by setting ``Table.kernel = kernel.name``. The record names the
    kernel's hooks modules, its table record and its shape check; slowfast compiles, runs
    and checks it, so a plugin writes no entry point. The generic kernel still runs every
    table (``kernel="generic"``). See :mod:`slowfast.direct.toolkit` and ``docs/toolkit.md``.
    """


@hookspec
def slowfast_experiments(register: Callable[[object], None]) -> None:
    """Call ``register(experiment)`` with :class:`slowfast.spec.experiments.Experiment` objects:
    published runs of your systems that ``slowfast reproduce`` should repeat."""
