"""``slowfast scan NAME --vary KEY=V1,V2``: what moves the model's equilibration rate.

Prints (and writes to ``--out``) a table of rate mean +- spread per variant and
ensemble; see :mod:`slowfast.report.scan`.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from ..errors import ParameterError
from .common import add_system_args, parse_params, positive, print_json, registry
from .sweep_args import add_sweep_args, check_sweep_args, float_list


def register(sub) -> None:
    p = sub.add_parser("scan", help="one-at-a-time sensitivity scan of the model's rate")
    add_system_args(p)
    p.add_argument("--vary", action="append", default=[], metavar="KEY=V1,V2",
                   help="a convention (phase, initial, dt, threshold, fit_start) or a "
                        "parameter, with the values to try (repeatable)")
    p.add_argument("--ensembles", default="0.9,0.1", help="E_b(0)/E values")
    p.add_argument("--members", type=int, default=3000)
    p.add_argument("--runs", type=int, default=5)
    p.add_argument("--t-max", type=float, default=60.0)
    p.add_argument("--json", action="store_true", help="print one JSON object")
    add_sweep_args(p, "scan-out")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..report.aggregate import runset
    from ..report.scan import FIT_KEYS, variant_tasks, variants
    from ..sweeps import Store, run_sweep

    check_sweep_args(args)
    positive("--members", args.members, integer=True)
    positive("--runs", args.runs, integer=True)
    positive("--t-max", args.t_max)
    system = registry().get(args.name)
    params = parse_params(args.param)
    system.resolve(params)
    vary = {}
    for item in args.vary:
        key, sep, vals = item.partition("=")
        if not sep or not vals:
            raise ParameterError(f"--vary {item!r} must look like KEY=V1,V2")
        vary[key.strip()] = [v.strip() for v in vals.split(",") if v.strip()]
    ens = float_list(args.ensembles, "--ensembles", 0.0, 1.0)
    vs = variants(system, vary, ens)
    out = Path(args.out)
    store = Store(out / "store")
    plan = {v: variant_tasks(system.name, v, args.members, args.runs, args.t_max, args.seed,
                             params) for v in vs}
    run_sweep([t for ts in plan.values() for t in ts], store, scheduler=args.scheduler,
              workers=args.workers, local=args.local, progress=not args.no_progress)
    rows = []
    for v, ts in plan.items():
        fit = {"threshold": 1.0, "fit_start": 0.0}
        if v.key in FIT_KEYS:
            fit[v.key] = float(v.value)
        rs = runset([store.get(t) for t in ts], fit["threshold"], fit["fit_start"])
        rows.append({"variant": v.label, "ensemble": v.ensemble, "rate_mean": rs.rate_mean,
                     "rate_std": rs.rate_std, "fit_T": float(sum(rs.fit_T) / len(rs.fit_T)),
                     "rates": [float(x) for x in rs.rates]})
    (out / f"{system.name}_scan.json").write_text(json.dumps(rows, indent=2))
    if args.json:
        print_json({"system": system.name, "rows": rows})
        return 0
    print(f"{system.name}: model rate per unit time, {args.runs} runs x {args.members} members")
    print(f"{'variant':28s} {'E_b(0)':>7s} {'rate':>10s} {'spread':>8s} {'fit T':>7s}")
    for r in rows:
        print(f"{r['variant']:28s} {r['ensemble']:7.2f} {r['rate_mean']:10.4g} "
              f"{r['rate_std']:8.2g} {r['fit_T']:7.3g}")
    return 0
