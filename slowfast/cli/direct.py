"""``slowfast direct NAME --m M``: equilibration rates of the direct simulation.

The same runs, seeds, observables and output keys as ``slowfast model``, plus the
number of bar collisions and boundary events and the worst relative energy drift.
"""

from __future__ import annotations

import argparse
import sys

from ..errors import ParameterError
from .common import (
    add_ensemble_args,
    add_system_args,
    check_ensemble_args,
    parse_params,
    print_json,
    print_rates,
    registry,
)


def register(sub) -> None:
    p = sub.add_parser("direct", help="simulate the springy billiard event by event")
    add_system_args(p)
    p.add_argument("--m", type=float, default=1e-5, help="mass ratio m/M, in (0, 1)")
    add_ensemble_args(p, members=6000, t_max=60.0)
    p.add_argument("--batch", type=int, default=2000, help="members simulated at once (memory)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from ..report.aggregate import runset
    from ..report.runs import direct_run

    check_ensemble_args(args)
    if not 0.0 < args.m < 1.0:
        raise ParameterError(f"--m = {args.m} must lie in (0, 1)")
    if args.batch < 1:
        raise ParameterError(f"--batch = {args.batch} must be >= 1")
    system = registry().get(args.name)
    if system.table is None:
        raise ParameterError(f"system {args.name!r} has no billiard table (System.table): "
                             "it can only be modelled")
    params = system.resolve(parse_params(args.param))
    dss = []
    with tqdm(total=args.runs, desc=f"direct {args.name} m={args.m:g}", unit="run",
              file=sys.stderr, disable=args.no_progress) as bar:
        for r in range(args.runs):
            dss.append(direct_run(args.name, args.m, args.ensemble, args.members, r, args.runs,
                                  args.seed, args.t_max, params, args.sample_dt, args.batch))
            bar.update()
    rs = runset(dss, args.threshold, args.fit_start)
    if args.out:
        rs.to_netcdf(args.out)
    summary = rs.summary()
    summary["parameters"] = params
    summary["collisions"] = rs.attrs.get("count_bar_collisions", 0)
    summary["boundary_events"] = sum(int(rs.attrs.get(f"count_{k}", 0)) for k in
                                     ("bar_collisions", "wall_events", "arc_events", "gap_events"))
    summary["max_energy_drift"] = rs.attrs.get("max_energy_drift")
    if args.json:
        print_json(summary)
        return 0
    print_rates(f"{args.name}: direct, m = {args.m:g}, E_b(0) = {args.ensemble} E, {args.runs} "
                f"runs x {args.members} members", rs, args.out)
    print(f"  bar collisions {summary['collisions']:.3e}, boundary events "
          f"{summary['boundary_events']:.3e}, worst relative energy drift "
          f"{summary['max_energy_drift']:.2e}")
    return 0
