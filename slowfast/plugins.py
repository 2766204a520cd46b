"""Finding systems: the plugin manager.

Every system, built-in or third-party, comes through the entry-point group
``slowfast.plugins`` and :func:`load`. A plugin that fails to import, raises in its hook,
or registers an invalid :class:`~slowfast.spec.System` is recorded in
:attr:`Registry.failures` and the others still load (an invalid system is reported by
its own name, the plugin's other systems load beside it). ``SLOWFAST_PLUGINS=a,b``
restricts which entry points are loaded.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field
from importlib import metadata

import pluggy

from . import hookspecs
from .errors import PluginError
from .spec import System
from .spec.experiments import Experiment

ENTRY_POINT_GROUP = "slowfast.plugins"


@dataclass
class Registry:
    """Systems by name, the plugin that registered each, and the plugins that failed."""

    systems: dict[str, System] = field(default_factory=dict)
    origin: dict[str, str] = field(default_factory=dict)
    #: name -> :class:`slowfast.direct.kernels.Kernel` (checked there: the engines sit above)
    direct_kernels: dict[str, object] = field(default_factory=dict)
    experiments: list[Experiment] = field(default_factory=list)
    failures: dict[str, str] = field(default_factory=dict)

    def get(self, name: str) -> System:
        """The system called ``name``; an unknown name says which plugins failed to load."""
        if name in self.systems:
            return self.systems[name]
        known = ", ".join(sorted(self.systems)) or "none"
        if name in self.failures:  # the usual case: a plugin named after its system
            raise PluginError(f"system {name!r} is unavailable: plugin {name!r} failed to "
                              f"load: {self.failures[name]}; installed systems: {known}")
        for plugin, why in sorted(self.failures.items()):
            if f"system {name!r}: " in why:  # the plugin loaded, this one system did not
                raise PluginError(f"system {name!r} of plugin {plugin!r} failed to load: "
                                  f"{why}; installed systems: {known}")
        msg = f"unknown system {name!r}; installed systems: {known}"
        if self.failures:
            msg += "; plugins that failed to load (one of them may provide it): " + "; ".join(
                f"{plugin}: {why}" for plugin, why in sorted(self.failures.items()))
        raise PluginError(msg)


def _entry_points() -> list[metadata.EntryPoint]:
    eps = list(metadata.entry_points(group=ENTRY_POINT_GROUP))
    if only := os.environ.get("SLOWFAST_PLUGINS"):
        wanted = {s.strip() for s in only.split(",") if s.strip()}
        eps = [ep for ep in eps if ep.name in wanted]
    return sorted(eps, key=lambda ep: ep.name)


def load(extra: dict[str, object] | None = None) -> Registry:
    """Load every plugin; ``extra`` maps names to plugin objects registered directly (tests)."""
    pm = pluggy.PluginManager("slowfast")
    pm.add_hookspecs(hookspecs)
    reg = Registry()
    for ep in _entry_points():
        try:
            plugin = ep.load()
            pm.register(plugin, name=ep.name)
        except Exception as exc:  # a broken plugin must not stop the others
            reg.failures[ep.name] = _failure(exc, f"failed to import {ep.value}: ")
            continue
        if not pm.get_hookcallers(plugin):
            # Importing found something with the plugin's name but none of its hooks:
            # almost always a same-named folder on sys.path (the working directory
            # comes first for `python -m`) shadowing the installed package.
            pm.unregister(plugin)
            reg.failures[ep.name] = _shadowed(ep.value, plugin)
    for name, obj in (extra or {}).items():
        pm.register(obj, name=name)

    for impl in pm.hook.slowfast_systems.get_hookimpls():
        name = impl.plugin_name
        found: list[System] = []

        def register(system, _found=found):
            if not isinstance(system, System):
                raise PluginError(f"registered {type(system).__name__}, not a slowfast System")
            _found.append(system)

        try:
            impl.function(register=register)
        except Exception as exc:
            reg.failures[name] = _failure(exc)
        bad: list[str] = []
        for system in found:
            try:
                if system.name in reg.systems:
                    raise PluginError(f"system {system.name!r} is already registered by "
                                      f"plugin {reg.origin[system.name]!r}")
                system.resolve()  # defaults must give a valid system
            except Exception as exc:
                bad.append(_failure(exc, f"system {system.name!r}: "))
                continue
            reg.systems[system.name] = system
            reg.origin[system.name] = name
        if bad:
            reg.failures[name] = "; ".join(([reg.failures[name]] if name in reg.failures
                                            else []) + bad)

    for impl in pm.hook.slowfast_direct_kernels.get_hookimpls():
        found_k: list[object] = []

        def register_kernel(kernel, _found=found_k):
            if not isinstance(getattr(kernel, "name", None), str):
                raise PluginError(f"registered {type(kernel).__name__}, not a direct kernel "
                                  "(slowfast.direct.kernels.Kernel)")
            _found.append(kernel)

        try:
            impl.function(register=register_kernel)
            for kernel in found_k:
                # a plugin may register another's kernel too (the mushroom names the
                # stadium's): the same record twice is one kernel
                if reg.direct_kernels.get(kernel.name, kernel) != kernel:
                    raise PluginError(f"direct kernel {kernel.name!r} is already registered "
                                      "as a different kernel")
                reg.direct_kernels[kernel.name] = kernel
        except Exception as exc:
            reg.failures[impl.plugin_name] = _failure(exc, "direct kernel hook: ")
    for impl in pm.hook.slowfast_experiments.get_hookimpls():
        found_exp: list[Experiment] = []
        try:
            impl.function(register=found_exp.append)
            for exp in found_exp:
                if not isinstance(exp, Experiment) or exp.system not in reg.systems:
                    raise PluginError(f"registered an invalid experiment {exp!r}")
            reg.experiments.extend(found_exp)
        except Exception as exc:
            reg.failures[impl.plugin_name] = _failure(exc, "experiments hook: ")
    return reg


@functools.lru_cache(maxsize=1)
def registry() -> Registry:
    """:func:`load`, once per process: every part of a command shares one load."""
    return load()


def _failure(exc: Exception, prefix: str = "") -> str:
    """Failures are printed one per line (``slowfast list``, error messages)."""
    return " ".join(f"{prefix}{type(exc).__name__}: {exc}".split())


def _shadowed(target: str, plugin: object) -> str:
    where = getattr(plugin, "__file__", None)
    if where is None:  # a namespace package: a bare folder, no __init__.py
        where = ", ".join(getattr(plugin, "__path__", [])) or "?"
    return (f"{target} was imported from {where}, which defines no slowfast hooks: a "
            f"same-named folder (in the working directory?) shadows the installed plugin; "
            f"run slowfast from another directory or rename that folder")
