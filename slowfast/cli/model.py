"""``slowfast model``: equilibration rates of the Markov-switching model.

Runs ``--runs`` independent ensembles (``SeedSequence(seed).spawn(runs)``) of
``--members`` members from the ensemble ``E_b(0) = --ensemble * E``, fits the
rate of each run (the paper's estimator) and prints a table, or one JSON object with
``--json``; ``--out`` writes every run's ``Delta KE(t)`` to netCDF. The options
the paper leaves open (schedule phase, initial component draw, step, fit window) are
flags; their defaults are documented in :mod:`slowfast.model.engine`. This is
:func:`slowfast.model_runs`.
"""

from __future__ import annotations

import argparse

from ..api import runs as api_runs
from .common import add_ensemble_args, add_system_args, describe, print_rates, run_command


def register(sub) -> None:
    d = api_runs.defaults(api_runs.model_runs)
    p = sub.add_parser("model", help="simulate the Markov-switching model; equilibration rates",
                       description=describe(__doc__, 1))
    add_system_args(p)
    add_ensemble_args(p, api_runs.model_runs)
    p.add_argument("--until-fit", action="store_true",
                   help="stop each run once its fit window is complete (at most --t-max)")
    p.add_argument("--phase", default=d["phase"],
                   help="schedule phase: synchronised | random | a fraction of the period "
                        "in [0, 1)")
    p.add_argument("--initial", default=d["initial"], choices=("volume", "equal", "chaotic"),
                   help="initial component draw: proportional to phase volume, equal, or "
                        "never trapped")
    p.add_argument("--dt", type=float, default=None, help="RK4 step (default: bar period / 24)")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    def text(rs, system, summary):
        print_rates(f"{system.name}: model, E_b(0) = {args.ensemble} E, {args.runs} runs x "
                    f"{args.members} members, phase {args.phase}, initial {args.initial}, "
                    f"dt {float(rs.attrs['dt']):.4g}", rs, None)

    return run_command(args, api_runs.model_runs, text)
