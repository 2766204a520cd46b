"""Options of the commands that run sweeps (``compare``, ``reproduce``)."""

from __future__ import annotations

import argparse
import os

from ..errors import ParameterError


def add_sweep_args(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument("--out", default=default_out, help=f"output directory (default {default_out})")
    p.add_argument("--scheduler", default=None, metavar="ADDRESS",
                   help="dask scheduler of an existing cluster (default: a local cluster)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                   help="local cluster worker processes (default: one per core)")
    p.add_argument("--local", action="store_true",
                   help="run in this process, without dask (same results)")
    p.add_argument("--seed", type=int, default=1, help="root seed (SeedSequence)")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def check_sweep_args(args: argparse.Namespace) -> None:
    if args.workers < 1:
        raise ParameterError(f"--workers = {args.workers} must be >= 1")


def float_list(text: str, name: str, low: float, high: float) -> tuple[float, ...]:
    try:
        vals = tuple(float(x) for x in text.split(",") if x.strip())
    except ValueError:
        raise ParameterError(f"{name} must be a comma-separated list of numbers, "
                             f"got {text!r}") from None
    if not vals:
        raise ParameterError(f"{name} is empty")
    for v in vals:
        if not low < v < high:
            raise ParameterError(f"{name} value {v} must lie in ({low:g}, {high:g})")
    return vals
