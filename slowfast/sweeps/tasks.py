"""One unit of work in a sweep, identified by a stable key."""

from __future__ import annotations

import hashlib
import importlib
import json
import time
from dataclasses import dataclass, field
from typing import Any

import xarray as xr

from .. import __version__


@dataclass(frozen=True)
class Task:
    """``function`` (``"package.module:name"``) called with ``kwargs``; returns a Dataset.

    ``kwargs`` must be JSON-serialisable: they are the task's provenance and its
    identity (the key is a hash of function and kwargs).
    """

    function: str
    kwargs: dict[str, Any] = field(default_factory=dict)
    label: str = ""

    @property
    def key(self) -> str:
        blob = json.dumps([self.function, self.kwargs], sort_keys=True, default=str)
        digest = hashlib.sha256(blob.encode()).hexdigest()[:16]
        return f"{self.label}-{digest}" if self.label else digest

    def resolve(self):
        module, _, name = self.function.partition(":")
        return getattr(importlib.import_module(module), name)

    def run(self) -> xr.Dataset:
        """Compute the task and attach its provenance (kwargs, version, wall time)."""
        t0 = time.perf_counter()
        ds = self.resolve()(**self.kwargs)
        ds.attrs.update(
            task_key=self.key,
            task_function=self.function,
            task_kwargs=json.dumps(self.kwargs, sort_keys=True, default=str),
            slowfast_version=__version__,
            wall_time_s=time.perf_counter() - t0,
        )
        return ds
