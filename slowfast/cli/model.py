"""``slowfast model``: equilibration rates of the Markov-switching model.

Runs ``--runs`` independent ensembles (``SeedSequence(seed).spawn(runs)``) of
``--members`` members from the ensemble ``E_b(0) = --ensemble * E``, fits the
rate of each run (SPEC 6) and prints a table, or one JSON object with
``--json``; ``--out`` writes every run's ``Delta KE(t)`` to netCDF. The options
SPEC leaves open (schedule phase, initial component draw, step, fit window) are
flags; their defaults are documented in :mod:`slowfast.model.engine`.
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
    p = sub.add_parser("model", help="simulate the Markov-switching model; equilibration rates")
    add_system_args(p)
    add_ensemble_args(p, members=6000, t_max=60.0)
    p.add_argument("--until-fit", action="store_true",
                   help="stop each run once its fit window is complete (at most --t-max)")
    p.add_argument("--phase", default="synchronised",
                   help="schedule phase: synchronised | random | a fraction of the period in [0,1)")
    p.add_argument("--initial", default="volume", choices=("volume", "equal", "chaotic"),
                   help="initial component draw (default: proportional to phase volume)")
    p.add_argument("--dt", type=float, default=None, help="RK4 step (default: bar period / 24)")
    p.set_defaults(func=run)


def _check(args: argparse.Namespace) -> None:
    check_ensemble_args(args)
    if args.dt is not None and not args.dt > 0:
        raise ParameterError(f"--dt = {args.dt} must be > 0")


def run(args: argparse.Namespace) -> int:
    from tqdm import tqdm

    from ..model import Conventions, compile_model, run_ensemble

    _check(args)
    system = registry().get(args.name)
    params = parse_params(getattr(args, "param", []))
    conv = Conventions(phase=args.phase, initial=args.initial, dt=args.dt)
    model = compile_model(system, params)
    quiet = getattr(args, "no_progress", False)
    with tqdm(total=args.runs, desc=f"model {args.name}", unit="run", file=sys.stderr,
              disable=quiet) as bar:
        rs = run_ensemble(model, args.ensemble, args.members, args.runs, args.t_max,
                          seed=args.seed, conventions=conv, sample_dt=args.sample_dt,
                          until_fit=getattr(args, "until_fit", False),
                          threshold=args.threshold, fit_start=args.fit_start,
                          progress=bar.update)
    if args.out:
        rs.to_netcdf(args.out)
    summary = rs.summary()
    summary["parameters"] = dict(model.params)
    if args.json:
        print_json(summary)
        return 0
    print_rates(f"{args.name}: model, E_b(0) = {args.ensemble} E, {args.runs} runs x "
                f"{args.members} members, phase {conv.phase}, initial {conv.initial}, "
                f"dt {model.default_dt(conv):.4g}", rs, args.out)
    return 0
