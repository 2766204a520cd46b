"""``slowfast compare NAME``: model and direct simulation on the same ensembles and seeds.

Writes to ``--out``: ``NAME_rates.json`` and ``report.md`` (rates per method and m, the
m -> 0 fits, published numbers where the plugin declares them), and PNG figures
(``Delta KE(t)`` overlays per ensemble, rates against sqrt(m)). Runs go through a
resumable store in ``--out/store``: rerunning after an interruption recomputes
nothing that finished.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import ParameterError
from .common import add_system_args, parse_params, positive, registry
from .sweep_args import add_sweep_args, check_sweep_args, float_list


def register(sub) -> None:
    p = sub.add_parser("compare", help="compare the model with the direct simulation")
    add_system_args(p)
    p.add_argument("--masses", default=None,
                   help="comma-separated mass ratios (default: the plugin's published ones)")
    p.add_argument("--ensembles", default="0.9,0.1", help="E_b(0)/E values (default 0.9,0.1)")
    p.add_argument("--members", type=int, default=1000, help="direct members per run")
    p.add_argument("--runs", type=int, default=3, help="direct runs per case")
    p.add_argument("--model-members", type=int, default=4000, help="model members per run")
    p.add_argument("--model-runs", type=int, default=5, help="model runs per case")
    p.add_argument("--t-max", type=float, default=None, help="end time (default: plugin's)")
    p.add_argument("--model-t-max", type=float, default=None, help="model end time")
    add_sweep_args(p, "compare-out")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..report.compare import run_cases, system_report
    from ..report.markdown import write_report
    from ..report.plan import comparison_cases

    check_sweep_args(args)
    reg = registry()
    system = reg.get(args.name)
    params = system.resolve(parse_params(args.param))
    exp = next((e for e in reg.experiments if e.system == system.name), None)
    if args.masses:
        masses = float_list(args.masses, "--masses", 0.0, 1.0)
    elif exp is not None and exp.masses:
        masses = exp.masses
    else:
        masses = (1e-4, 1e-5)
    ensembles = float_list(args.ensembles, "--ensembles", 0.0, 1.0)
    for name in ("members", "runs", "model_members", "model_runs"):
        positive(f"--{name.replace('_', '-')}", getattr(args, name), integer=True)
    t_max = args.t_max or (exp.t_max if exp else 60.0)
    positive("--t-max", t_max)
    has_table = system.table is not None
    if not has_table and args.masses:
        raise ParameterError(f"system {system.name!r} has no billiard table: --masses "
                             "cannot be simulated directly")
    cases = comparison_cases(
        system.name, masses, ensembles, members=args.members, runs=args.runs,
        model_members=args.model_members, model_runs=args.model_runs, t_max=t_max,
        model_t_max=args.model_t_max or (exp.model_t_max if exp else None), seed=args.seed,
        params=parse_params(args.param), direct=has_table,
        sample_dt=t_max / 1500 if t_max > 200 else None)
    out = Path(args.out)
    results = run_cases(cases, out / "store", scheduler=args.scheduler, workers=args.workers,
                        local=args.local, progress=not args.no_progress)
    rep = system_report(system, results, out, exp.references if exp else (), True, params)
    if not has_table:
        rep.notes.append(f"{system.name} has no billiard table: model only.")
    path = write_report([rep], out / "report.md", f"slowfast compare {system.name}")
    print(path.read_text())
    print(f"wrote {path} and {', '.join(str(f) for f in rep.figures)}")
    return 0
