"""A cheap deterministic task, for testing the sweep machinery and trying a cluster.

``slowfast.sweeps.toy:draw`` sleeps ``delay`` seconds and returns ``n`` normal
draws from ``SeedSequence(seed).spawn(runs)[run]``; with ``log`` set it appends
its key to that file each time it actually computes, so tests can count reruns.
"""

from __future__ import annotations

import os
import time

import numpy as np
import xarray as xr


def draw(seed: int, run: int, runs: int, n: int = 8, delay: float = 0.0,
         log: str | None = None) -> xr.Dataset:
    rng = np.random.default_rng(np.random.SeedSequence(seed).spawn(runs)[run])
    if delay:
        time.sleep(delay)
    if log:
        with open(log, "a") as fh:
            fh.write(f"{seed}-{run} {os.getpid()}\n")
    return xr.Dataset({"x": ("i", rng.standard_normal(n))}, attrs={"seed": seed, "run": run})
