"""``slowfast drive``: the fast energy's growth when the slow variable follows a prescribed y(t).

The bar is infinitely heavy and moves as ``--motion`` says (an expression in t,
e.g. "0.1*sin(9*t)", read but never run as code: numbers, names, + - * / **, and
functions such as sin, cos, exp, sqrt; other symbols get values with --motion-param; the period
is derived by sympy or given with --period). ``--method theory`` prints the
growth rates in closed form where the switches are scheduled,
``--method model`` runs the Markov-switching model on the prescribed path and
fits the slopes of <ln E_p>, ln <E_p> and Var(ln E_p) in every run,
``--method direct`` (with --epsilon) is the direct simulation of the table with its
bar moved as prescribed (exact collisions with the moving wall, v_n -> 2 v_wall - v_n);
a direct member stops when E_p/E_p(0) reaches --stop-ratio, and each run's fits end
before its first stop. This is slowfast.drive_runs / slowfast.drive_theory.
"""

from __future__ import annotations

import argparse

from ..api import runs as api
from ..arguments import cli_flag, named_as
from .common import (
    add_fit_start_arg,
    add_output_args,
    add_size_args,
    add_system_args,
    describe,
    parse_params,
    run_command,
)

RATES = ("log_energy_rate", "mean_energy_rate", "variance_rate")

def register(sub) -> None:
    d = api.defaults(api.drive_runs)
    p = sub.add_parser("drive", help="growth of the fast energy under a prescribed slow "
                                     "motion (theory, model, direct)",
                       description=describe(__doc__, 1))
    add_system_args(p)
    p.add_argument("--motion", required=True, metavar="EXPR",
                   help="y(t), an expression in t, e.g. '0.1*sin(9*t)': numbers, names, "
                        "+ - * / **, sin, cos, tan, exp, log, sqrt, tanh, Abs, Min, Max, ...")
    p.add_argument("--motion-param", action="append", default=[], metavar="NAME=VALUE",
                   help="value of a symbol of the motion other than t (repeatable)")
    p.add_argument("--period", type=float, default=None,
                   help="the motion's period (default: derived by sympy, and checked)")
    p.add_argument("--method", default=d["method"], choices=api.METHODS,
                   help="theory (closed form), model (Markov-switching model on the path), "
                        "direct (the table with its bar moved as prescribed; needs --epsilon)")
    p.add_argument("--epsilon", type=float, default=None,
                   help="direct only (and required there): largest wall speed / initial "
                        "particle speed, in (0, 1); theory and model are the epsilon -> 0 "
                        "limit (default: none)")
    p.add_argument("--stop-ratio", type=float, default=None,
                   help="direct only: a member stops when E_p/E_p(0) reaches this (> 1; default: "
                        "e^18 = 6.6e7); each run's fit window ends before its first stop")
    add_size_args(p, d, members_low=2,
                  sample_dt_help="spacing of the curves (default: about the shortest period "
                                 "/ 8, on a grid through every multiple of the motion's "
                                 "period, which the fits use; at most 4000 samples)")
    add_fit_start_arg(p, d)
    p.add_argument("--fit-end", type=float, default=None,
                   help="end of the fit window (default: t-max)")
    p.add_argument("--phase", default=d["phase"],
                   help="schedule phase: random (uniform per member) | synchronised | a "
                        "fraction in [0, 1)")
    p.add_argument("--initial", default=d["initial"], choices=("volume", "chaotic"),
                   help="initial component draw: by phase volume, or never trapped")
    add_output_args(p, out_metavar="FILE",
                    out_help="also write the result: netCDF for runs (read back with "
                             "slowfast.open_results), JSON for the theory (default: none)")
    p.set_defaults(func=run)


def _flag(name: str) -> str:
    """How the command spells an API argument (``motion_values`` is ``--motion-param``)."""
    return "--motion-param" if name == "motion_values" else cli_flag(name)


def run(args: argparse.Namespace) -> int:
    def given():  # parsed in the call: after --out and the system are checked
        return {"motion_values": parse_params(args.motion_param, "--motion-param")}

    with named_as(_flag):
        api.check_epsilon(args.method, args.epsilon)
        api.check_stop_ratio(args.method, args.stop_ratio)
        if args.method == "theory":
            return run_command(args, api.drive_theory, _theory_text, given=given,
                               write=lambda th: th.to_json)
        return run_command(args, api.drive_runs, given=given,
                           text=lambda rs, system, summary: _runs_text(args, rs, system))


def _theory_text(th, system, summary) -> None:
    sa = th.small_amplitude
    print(f"{system.name}: theory, y(t) = {th.attrs['motion']}")
    for key in RATES:
        small = f" (small amplitude: {sa[key]:.6g})" if key in sa else ""
        print(f"  {key:17s} = {getattr(th, key):.6g} per unit time{small}")
    for note in th.notes:
        print(f"  note: {note}")


def _runs_text(args: argparse.Namespace, rs, system) -> None:
    print(f"{system.name}: driven {rs.method}, y(t) = {rs.attrs['motion']}, {args.runs} runs x "
          f"{args.members} members, t_max {args.t_max:g}, fit window [{rs.fit_start:g}, "
          f"{float(rs.windows[:, 1].min()):g}]")
    if rs.method == "direct":
        print(f"  epsilon {float(rs.attrs['epsilon']):g} (particle speed "
              f"{float(rs.attrs['particle_speed']):.6g}), stop ratio "
              f"{float(rs.attrs['stop_ratio']):.3g}: {int(rs.attrs['count_stopped_members'])} "
              f"members stopped, {int(rs.attrs['count_bar_collisions'])} bar collisions, "
              f"kernel {rs.attrs['kernel']}, largest bookkeeping error "
              f"{float(rs.attrs['max_bookkeeping_error']):.2g}")
    for i in range(len(rs.rates_of("log_energy_rate"))):
        print(f"  run {i}: " + ", ".join(f"{k} {rs.rates_of(k)[i]:.5g}" for k in RATES))
    from ..analysis.uncertainty import no_error

    for key in RATES:
        n = rs.runs_of(key)  # +- is the standard error of the mean over runs
        print(f"  {key:17s} = {getattr(rs, key):.6g} +- {getattr(rs, key + '_sem'):.2g} per "
              f"unit time (s.e.m. over {n} runs, spread {getattr(rs, key + '_std'):.2g})"
              if n > 1 else f"  {key:17s} = {getattr(rs, key):.6g} per unit time ({no_error(n)})")
    print(f"  (wall {float(rs.attrs.get('elapsed_s', 0.0)):.1f} s)")
