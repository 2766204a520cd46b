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
from .common import add_system_args, parse_params, print_json, registry


def register(sub) -> None:
    p = sub.add_parser("model", help="simulate the Markov-switching model; equilibration rates")
    add_system_args(p)
    p.add_argument("--ensemble", type=float, default=0.9,
                   help="initial bar energy fraction E_b(0)/E, in (0, 1) (default 0.9)")
    p.add_argument("--members", type=int, default=6000, help="members per run (>= 1)")
    p.add_argument("--runs", type=int, default=10, help="independent runs (>= 1)")
    p.add_argument("--t-max", type=float, default=60.0, help="end time (> 0)")
    p.add_argument("--until-fit", action="store_true",
                   help="stop each run once its fit window is complete (at most --t-max)")
    p.add_argument("--seed", type=int, default=1, help="root seed (SeedSequence)")
    p.add_argument("--phase", default="synchronised",
                   help="schedule phase: synchronised | random | a fraction of the period in [0,1)")
    p.add_argument("--initial", default="volume", choices=("volume", "equal", "chaotic"),
                   help="initial component draw (default: proportional to phase volume)")
    p.add_argument("--dt", type=float, default=None, help="RK4 step (default: bar period / 40)")
    p.add_argument("--sample-dt", type=float, default=None,
                   help="spacing of the Delta KE samples (default: shortest period / 8)")
    p.add_argument("--threshold", type=float, default=1.0,
                   help="fit window ends where ln|dKE(0)/dKE(T)| first reaches this (default 1)")
    p.add_argument("--fit-start", type=float, default=0.0, help="start of the fit window")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", default=None, metavar="FILE.nc", help="write a netCDF file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    p.set_defaults(func=run)


def _check(args: argparse.Namespace) -> None:
    if not 0.0 < args.ensemble < 1.0:
        raise ParameterError(f"--ensemble = {args.ensemble} must lie in (0, 1)")
    if args.members < 1:
        raise ParameterError(f"--members = {args.members} must be >= 1")
    if args.runs < 1:
        raise ParameterError(f"--runs = {args.runs} must be >= 1")
    if not args.t_max > 0:
        raise ParameterError(f"--t-max = {args.t_max} must be > 0")
    if args.dt is not None and not args.dt > 0:
        raise ParameterError(f"--dt = {args.dt} must be > 0")
    if args.sample_dt is not None and not args.sample_dt > 0:
        raise ParameterError(f"--sample-dt = {args.sample_dt} must be > 0")
    if not args.threshold > 0:
        raise ParameterError(f"--threshold = {args.threshold} must be > 0")
    if args.fit_start < 0:
        raise ParameterError(f"--fit-start = {args.fit_start} must be >= 0")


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
    print(f"{args.name}: model, E_b(0) = {args.ensemble} E, {args.runs} runs x {args.members} "
          f"members, phase {conv.phase}, initial {conv.initial}, dt {model.default_dt(conv):.4g}")
    for i, (r, T) in enumerate(zip(rs.rates, rs.fit_T, strict=True)):
        note = "" if T == T else "  (threshold not reached: rate undefined)"
        print(f"  run {i}: rate {r:.6g} per unit time, fit T = {T:.4g}{note}")
    print(f"  rate = {rs.rate_mean:.6g} +- {rs.rate_std:.2g} per unit time "
          f"(wall {rs.attrs['wall_time_s']:.1f} s)")
    if args.out:
        print(f"  wrote {args.out}")
    return 0
