"""``slowfast scan NAME --vary KEY=V1,V2``: what moves the model's equilibration rate.

Prints (and writes ``NAME_scan.json`` into ``--out-dir``) a table of the rate per variant
and ensemble: mean over runs, its standard error (s.e.m.) and the spread over runs; see
:mod:`slowfast.report.scan`. This is :func:`slowfast.scan`.
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from .. import arguments as A  # noqa: N812
from ..errors import ParameterError
from .common import (
    add_max_events_arg,
    add_system_args,
    api_arguments,
    describe,
    parse_params,
    print_json,
    registry,
)
from .sweep_args import add_sweep_args


def register(sub) -> None:
    p = sub.add_parser("scan", help="one-at-a-time sensitivity scan of the model's rate",
                       description=describe(__doc__, 0))
    add_system_args(p)
    p.add_argument("--vary", action="append", default=[], metavar="KEY=V1,V2",
                   help="a convention (phase, initial, dt, bar_phase, threshold, fit_start) "
                        "or a parameter, with the values to try (repeatable; default: the "
                        "baseline only)")
    p.add_argument("--ensembles", default="0.9,0.1", metavar="F1,F2",
                   help="E_b(0)/E values, each in (0, 1)")
    p.add_argument("--members", type=int, default=3000, help="model members per run (>= 1)")
    p.add_argument("--runs", type=int, default=5, help="runs per variant and ensemble (>= 1)")
    p.add_argument("--t-max", type=float, default=60.0, help="end time (> 0)")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    add_max_events_arg(p)
    add_sweep_args(p, "scan-out")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..api.scan import scan
    from ..sweeps import accepting_stale

    system = registry().get(args.name)
    params = parse_params(args.param)
    vary: dict[str, list[str]] = {}
    for item in args.vary:
        key, sep, vals = item.partition("=")
        if not sep or not vals:
            raise ParameterError(f"--vary {item!r} must look like KEY=V1,V2")
        key = key.strip()
        if key in vary:  # a second --vary KEY would silently replace the first
            raise ParameterError(f"--vary {key} is given twice: list its values once, {key}=V1,V2")
        vary[key] = A.text_list(f"--vary {key}", vals)
    out = Path(args.out_dir)
    with accepting_stale(args.accept_stale):  # the run store that scan() opens
        sc = scan(system.name, **api_arguments(args, scan, params=params, vary=vary, out_dir=out,
            ensembles=A.number_list("--ensembles", args.ensembles)))
    if args.json:
        print_json({"system": sc.system, "rows": sc.rows})
    else:
        print(f"{sc.system}: model rate per unit time, {sc.runs} runs x {sc.members} members"
              + ("; 1 run: no error" if sc.runs == 1 else
                 "; s.e.m.: standard error of the mean over runs, spread: their std"))
        print(f"{'variant':28s} {'E_b(0)':>7s} {'rate':>10s} {'s.e.m.':>8s} {'spread':>8s} "
              f"{'fit T':>7s}")
        for r in sc.rows:
            print(f"{r['variant']:28s} {r['ensemble']:7.2f} {r['rate_mean']:10.4g} "
                  f"{r['rate_sem']:8.2g} {r['rate_std']:8.2g} {r['fit_T']:7.3g}")
    # the table as JSON once it is on stdout (an atomic write: a failure keeps the old
    # file, and the store keeps the runs)
    sys.stdout.flush()
    sc.to_json(out / f"{sc.system}_scan.json")
    return 0
