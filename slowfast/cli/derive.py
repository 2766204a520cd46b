"""``slowfast derive NAME``: invariants, forces, potentials, equilibria and switching laws."""

from __future__ import annotations

import argparse

from ..symbolic.report import derivation_report
from .common import add_system_args, parse_params, print_json, registry


def register(sub) -> None:
    p = sub.add_parser("derive", help="derive the averaged laws of a system (sympy)")
    add_system_args(p)
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true", help="print one JSON object")
    fmt.add_argument("--latex", action="store_true", help="print expressions as LaTeX")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    system = registry().get(args.name)
    report = derivation_report(system, parse_params(args.param), latex=args.latex)
    if args.json:
        print_json(report)
        return 0
    print(f"{system}\nparameters: {report['parameters']}\nU(y) = {report['potential']}")
    for name, c in report["components"].items():
        print(f"\n[{name}] ({c['kind']})")
        for key in ("J", "force", "U_eff", "acceleration"):
            print(f"  {key:13s}= {c[key]}")
        if "G_numeric" in c:
            print(f"  G({name})     : {c['G_numeric']}")
        if "y_f" in c:
            print(f"  y_f = {c['y_f']:.6f}, J_f = {c['J_f']:.6f}")
    for r in report["rules"]:
        body = {k: val for k, val in r.items() if k != "type"}
        print(f"\nrule {r['type']}: {body}")
    return 0
