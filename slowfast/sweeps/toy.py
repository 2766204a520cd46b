"""A cheap deterministic task, for testing the sweep machinery and trying a cluster.

``draw`` sleeps ``delay`` seconds and returns ``n`` normal draws from
``SeedSequence(seed).spawn(runs)[run]``, logging each computation to ``log`` if given (so
tests can count reruns). ``python -m slowfast.sweeps.toy STORE --tasks 8 [--local |
--workers 2 | --scheduler ADDRESS]`` runs such a sweep and ends like the ``slowfast``
command (exit 2 on a sweep error, 130 on Ctrl-C), for fault tests without a compile.
"""

from __future__ import annotations

import argparse
import os
import sys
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


def tasks(n_tasks: int, *, seed: int = 7, n: int = 16, delay: float = 0.0,
          log: str | None = None) -> list:
    from .tasks import Task

    return [Task("slowfast.sweeps.toy:draw",
                 dict(seed=seed, run=i, runs=n_tasks, n=n, delay=delay, log=log),
                 label=f"toy{i}") for i in range(n_tasks)]


def computed(log: str | os.PathLike) -> list[str]:
    """The ``seed-run`` of every computation ``draw`` has logged in ``log`` so far."""
    if not os.path.exists(log):
        return []
    with open(log) as fh:
        return [line.split()[0] for line in fh.read().splitlines()]


def values(store, tasks: list) -> list[np.ndarray]:
    """Each task's draws, as ``store`` holds them."""
    return [store.get(t)["x"].values for t in tasks]


def main(argv: list[str] | None = None) -> int:
    from ..errors import SlowfastError
    from .runner import NO_WORKER_TIMEOUT_S, run_sweep

    p = argparse.ArgumentParser(prog="python -m slowfast.sweeps.toy")
    p.add_argument("store")
    p.add_argument("--tasks", type=int, default=8)
    p.add_argument("--delay", type=float, default=0.5)
    p.add_argument("--log", default=None)
    p.add_argument("--local", action="store_true")
    p.add_argument("--workers", type=int, default=2)
    p.add_argument("--scheduler", default=None)
    p.add_argument("--connect-timeout", type=float, default=10.0)
    p.add_argument("--no-worker-timeout", type=float, default=NO_WORKER_TIMEOUT_S)
    args = p.parse_args(argv)
    try:
        status = run_sweep(tasks(args.tasks, delay=args.delay, log=args.log), args.store,
                           scheduler=args.scheduler, workers=args.workers, local=args.local,
                           progress=False, connect_timeout=args.connect_timeout,
                           no_worker_timeout=args.no_worker_timeout)
    except SlowfastError as exc:
        print(f"toy sweep: error: {exc}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("toy sweep: interrupted", file=sys.stderr)
        return 130
    values = list(status.values())
    print(f"stored {values.count('stored')} cached {values.count('cached')}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
