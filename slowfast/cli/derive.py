"""``slowfast derive NAME``: invariants, forces, potentials, equilibria and switching laws."""

from __future__ import annotations

import argparse

from .common import add_system_args, bound_system, print_json


def register(sub) -> None:
    p = sub.add_parser("derive", help="derive the averaged laws of a system (sympy)",
                       description="Adiabatic invariants, averaged forces, effective "
                                   "potentials, y_f and J_f, and the switching laws, derived "
                                   "with sympy from the description (slowfast.derive).")
    add_system_args(p)
    fmt = p.add_mutually_exclusive_group()
    fmt.add_argument("--json", action="store_true",
                     help="print one JSON object (expressions as sympy-parseable strings)")
    fmt.add_argument("--latex", action="store_true", help="print expressions as LaTeX")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..api import derive

    derived = derive(bound_system(args))
    if args.json:
        print_json(derived.to_dict())
    else:
        print(derived.to_text(latex=args.latex))
    return 0
