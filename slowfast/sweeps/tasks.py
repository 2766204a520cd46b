"""One unit of work in a sweep, identified by a stable key."""

from __future__ import annotations

import functools
import hashlib
import importlib
import inspect
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import xarray as xr


def _key(label: str, function: str, kwargs: dict[str, Any]) -> str:
    blob = json.dumps([function, kwargs], sort_keys=True, default=str)
    digest = hashlib.sha256(blob.encode()).hexdigest()[:16]
    return f"{label}-{digest}" if label else digest


def resolved_kwargs(fn: Callable[..., Any], kwargs: dict[str, Any]) -> dict[str, Any]:
    """``kwargs`` with every default filled in: ``fn``'s signature's, then whatever
    ``fn.resolve_defaults(kw)`` adds, if ``fn`` has it (the task functions of
    :mod:`slowfast.report.runs` fill in the system's parameter defaults there)."""
    sig = inspect.signature(fn)
    bound = sig.bind(**kwargs)
    bound.apply_defaults()
    kw = dict(bound.arguments)
    for name, p in sig.parameters.items():
        if p.kind is inspect.Parameter.VAR_KEYWORD:
            kw.update(kw.pop(name, {}))
        elif p.kind is inspect.Parameter.VAR_POSITIONAL:
            kw.pop(name, None)
    hook = getattr(fn, "resolve_defaults", None)
    if hook is not None:
        kw = hook(kw)
    # as their JSON text reads back: what the key hashes and a file records
    return json.loads(json.dumps(kw, sort_keys=True, default=str))


@dataclass(frozen=True)
class Task:
    """``function`` (``"package.module:name"``) called with ``kwargs``; returns a Dataset.

    ``kwargs`` must be JSON-serialisable: they are the task's provenance. Its identity
    (:attr:`key`) is a hash of the function and of :attr:`params`, the kwargs with
    every default resolved, so a run whose defaults changed (a function's keyword
    default, a system's parameter default) is another task, stored apart.
    """

    function: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    label: str = ""

    @functools.cached_property
    def params(self) -> dict[str, Any]:
        """Every argument the function is called with, defaults included."""
        return resolved_kwargs(self.resolve(), self.kwargs)

    @functools.cached_property
    def key(self) -> str:
        return _key(self.label, self.function, self.params)

    @property
    def legacy_key(self) -> str:
        """The key slowfast gave this task before keys held resolved defaults (a hash of
        the kwargs as given): how a store finds files of earlier versions to report."""
        return _key(self.label, self.function, self.kwargs)

    def resolve(self):
        module, _, name = self.function.partition(":")
        return getattr(importlib.import_module(module), name)

    def run(self) -> xr.Dataset:
        """Compute the task and attach its provenance: key, kwargs as given and resolved,
        the code that computed it (:mod:`.provenance`) and the wall time."""
        from .provenance import code_attrs

        t0 = time.perf_counter()
        ds = self.resolve()(**self.kwargs)
        ds.attrs.update(task_key=self.key, task_function=self.function,
                        task_kwargs=json.dumps(self.kwargs, sort_keys=True, default=str),
                        task_params=json.dumps(self.params, sort_keys=True), **code_attrs(),
                        wall_time_s=time.perf_counter() - t0)
        return ds
