"""``slowfast check NAME``: the table held against the description over the reachable range.

At --points bar positions spread over the reachable range (and at each --y), the frozen
table's free area against V_c/2pi (d = 2; the vertical chords for d = 1), a leaky
component's measured trapped fraction against V_ell(w(y))/V, the boundary's length,
Santalo's mean free path and the description's potential against the table's spring;
each row with its tolerance (4 statistical errors, or round-off) (slowfast.direct.held).
--dynamics adds a short seeded direct run of the system (4 members, m = 1e-3, t = 20):
its energy drift and containment held to round-off (compiles the table's kernel on its
first use). A row that cannot be measured (a system without a planar table, d = 3) is
refused with its reason shown. Exit status 0 when every measured row holds, 1 naming
the rows that fail.
"""

from __future__ import annotations

import argparse
import sys

from ..errors import ParameterError
from .common import add_system_args, bound_system, describe, print_json


def register(sub) -> None:
    p = sub.add_parser("check", help="hold a system's table against its description",
                       description=describe(__doc__))
    add_system_args(p)
    p.add_argument("--points", type=int, default=5,
                   help="bar positions spread over the reachable range (1 to 100)")
    p.add_argument("--y", type=float, action="append", default=[], metavar="Y",
                   help="also check at bar position Y, inside the reachable range (repeatable)")
    p.add_argument("--samples", type=int, default=200_000,
                   help="Monte Carlo points per area and fraction (1000 to 1e7)")
    p.add_argument("--flights", type=int, default=20_000,
                   help="boundary states for Santalo's mean free path (100 to 2e5; "
                        "memory grows with their number times the boundary's pieces)")
    p.add_argument("--seed", type=int, default=0, help="seed of the samples (>= 0)")
    p.add_argument("--dynamics", action="store_true",
                   help="also run the system directly for a moment (4 members, m = 1e-3, "
                        "t = 20) and hold its energy drift and containment to round-off")
    p.add_argument("--json", action="store_true", help="print the rows as one JSON object")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..arguments import _number, integer
    from ..direct.engine import system_table
    from ..direct.held import format_rows, table_checks

    system = bound_system(args)
    points = integer("points", args.points, high=100)
    samples = integer("samples", args.samples, low=1000, high=10**7)
    flights = integer("flights", args.flights, low=100, high=200_000)
    seed = integer("seed", args.seed, low=0)
    at = [_number("y", v) for v in args.y]
    spec, p = system.spec, system.spec.resolve(system.params)
    if spec.table is None and at:
        raise ParameterError(f"--y: system {args.name!r} has no table to check at a bar position")
    if at:
        table = system_table(spec, p)
        lo, hi = spec.reachable_range(p)
        lo, hi = max(lo, table.y_range[0]), min(hi, table.y_range[1])
        for v in at:
            if not lo < v < hi:
                raise ParameterError(f"--y {v} must lie in the reachable range "
                                     f"({lo:.6g}, {hi:.6g})")
    rows = table_checks(spec, p, points=points, at=at, samples=samples, flights=flights,
                        seed=seed, dynamics=args.dynamics)
    failed = [r for r in rows if r.failed]
    if args.json:
        print_json({"system": args.name, "passed": not failed,
                    "rows": [r.to_dict() for r in rows]})
    else:
        print(format_rows(rows))
    if failed:
        names = sorted({r.check for r in failed})
        print(f"{args.name}: {len(failed)} of {len(rows)} rows fail: {', '.join(names)}",
              file=sys.stderr)
        return 1
    if all(r.refused for r in rows):
        print(f"{args.name}: no row could be measured: {rows[0].refused}", file=sys.stderr)
    return 0
