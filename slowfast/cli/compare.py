"""``slowfast compare NAME``: model and direct simulation on the same ensembles and seeds.

Writes to ``--out-dir``: ``report.md`` and ``NAME_rates.json`` (rates per method and
m, the m -> 0 fits, published numbers where the plugin declares them), and PNG
figures (``Delta KE(t)`` overlays per ensemble, rates against sqrt(m)). Runs go
through a resumable store in ``--out-dir/store``: rerunning after an interruption
recomputes nothing that finished. This is :func:`slowfast.compare`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..api.compare import compare
from ..api.runs import defaults
from .common import (
    add_lanes_arg,
    add_max_events_arg,
    add_system_args,
    api_arguments,
    bound_system,
    describe,
)
from .output import sweep_outputs
from .sweep_args import add_sweep_args


def register(sub) -> None:
    d = defaults(compare)
    p = sub.add_parser("compare", help="compare the model with the direct simulation",
                       description=describe(__doc__, 1))
    add_system_args(p)
    p.add_argument("--masses", default=None, metavar="M1,M2",
                   help="comma-separated mass ratios (default: the plugin's published ones, "
                        "else 1e-4,1e-5)")
    p.add_argument("--ensembles", default=",".join(f"{e:g}" for e in d["ensembles"]),
                   metavar="F1,F2", help="E_b(0)/E values, each in (0, 1)")
    p.add_argument("--members", type=int, default=d["members"], help="direct members per run")
    p.add_argument("--runs", type=int, default=d["runs"], help="direct runs per case")
    p.add_argument("--model-members", type=int, default=d["model_members"],
                   help="model members per run")
    p.add_argument("--model-runs", type=int, default=d["model_runs"],
                   help="model runs per case")
    p.add_argument("--t-max", type=float, default=None,
                   help="end time (default: the plugin's experiment, else 60)")
    p.add_argument("--model-t-max", type=float, default=None,
                   help="model end time (default: the experiment's, else --t-max)")
    add_lanes_arg(p)
    add_max_events_arg(p)
    add_sweep_args(p, "compare-out")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..arguments import number_list
    from ..io import check_directory
    from ..sweeps import accepting_stale

    system = bound_system(args)
    out = Path(args.out_dir)
    ensembles = number_list("--ensembles", args.ensembles)
    check_directory(out, "--out-dir", ("report.md", f"{system.name}_rates.json",  # before any work
                                       f"{system.name}_rates_vs_sqrt_m.png",
                                       *(f"{system.name}_delta_ke_Eb{e:g}.png" for e in ensembles)))
    with accepting_stale(args.accept_stale):  # the run store that compare() opens
        cmp = compare(system, **api_arguments(
            args, compare, ensembles=ensembles, store=out / "store",
            masses=number_list("--masses", args.masses) if args.masses is not None else None))
    with sweep_outputs(out / "store", cmp.rows()):
        files = cmp.write_report(out)
    print(files[0].read_text())
    print(f"wrote {', '.join(str(f) for f in files)}")
    return 0
