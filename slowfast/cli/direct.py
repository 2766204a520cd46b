"""``slowfast direct NAME --m M``: equilibration rates of the direct simulation.

The same runs, seeds, observables and output keys as ``slowfast model``, plus the
number of bar collisions and boundary events and the worst relative energy drift.
This is :func:`slowfast.direct_runs`.
"""

from __future__ import annotations

import argparse

from ..api import runs as api_runs
from .common import (
    add_ensemble_args,
    add_lanes_arg,
    add_system_args,
    describe,
    print_rates,
    run_command,
)
from .stress import ReplayAction


def register(sub) -> None:
    d = api_runs.defaults(api_runs.direct_runs)
    p = sub.add_parser("direct", help="simulate the springy billiard event by event",
                       description=describe(__doc__, 1))
    add_system_args(p)
    p.add_argument("--m", type=float, default=d["m"], help="mass ratio m/M, in (0, 1)")
    add_ensemble_args(p, api_runs.direct_runs)
    p.add_argument("--batch", type=int, default=d["batch"],
                   help="members simulated at once (memory; >= 1)")
    add_lanes_arg(p)
    p.add_argument("--replay", action=ReplayAction, metavar="FILE", help="rerun a `slowfast "
                   "stress` reproducer to its failing event instead (NAME and the other options "
                   "are not needed); exit 1 if it fails again (default: none, a normal run)")
    p.set_defaults(func=run)


def counts(rs) -> dict:
    """What the direct simulation adds to a summary: its event counts and energy drift."""
    return {"collisions": rs.attrs.get("count_bar_collisions", 0),
            "boundary_events": sum(int(rs.attrs.get(f"count_{k}", 0)) for k in (
                "bar_collisions", "wall_events", "arc_events", "disk_events", "gap_events")),
            "max_energy_drift": rs.attrs.get("max_energy_drift")}


def run(args: argparse.Namespace) -> int:
    def text(rs, system, summary):
        print_rates(f"{system.name}: direct, m = {args.m:g}, E_b(0) = {args.ensemble} E, "
                    f"{args.runs} runs x {args.members} members", rs, None)
        print(f"  bar collisions {summary['collisions']:.3e}, boundary events "
              f"{summary['boundary_events']:.3e}, worst relative energy drift "
              f"{summary['max_energy_drift']:.2e}")

    return run_command(args, api_runs.direct_runs, text, extra=counts)
