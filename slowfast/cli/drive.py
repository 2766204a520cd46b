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

from ..api import driven as api
from ..api.runs import defaults
from .common import (
    add_max_events_arg,
    add_system_args,
    bound_system,
    describe,
    parse_params,
    print_json,
    saved_summary,
)
from .output import add_progress_arg, check_out, progress, save


def register(sub) -> None:
    d = defaults(api.drive_runs)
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
                   help="direct only: a member stops when E_p/E_p(0) reaches this (> 1; "
                        "default: e^18 = 6.6e7); each run's fit window ends before its first "
                        "stop")
    p.add_argument("--members", type=int, default=d["members"], help="members per run (>= 2)")
    p.add_argument("--runs", type=int, default=d["runs"], help="independent runs (>= 1)")
    p.add_argument("--t-max", type=float, default=d["t_max"], help="end time (> 0)")
    p.add_argument("--seed", type=int, default=d["seed"],
                   help="root seed (>= 0); run r draws from SeedSequence(seed).spawn(runs)[r]")
    p.add_argument("--sample-dt", type=float, default=None,
                   help="spacing of the curves (default: about the shortest period / 8, "
                        "on a grid through every multiple of the motion's period, which the "
                        "fits use; at most 4000 samples)")
    p.add_argument("--fit-start", type=float, default=d["fit_start"],
                   help="start of the fit window (>= 0)")
    p.add_argument("--fit-end", type=float, default=None,
                   help="end of the fit window (default: t-max)")
    p.add_argument("--phase", default=d["phase"],
                   help="schedule phase: random (uniform per member) | synchronised | a "
                        "fraction in [0, 1)")
    p.add_argument("--initial", default=d["initial"], choices=("volume", "chaotic"),
                   help="initial component draw: by phase volume, or never trapped")
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument("--out", default=None, metavar="FILE",
                   help="also write the result: netCDF for runs (read back with "
                        "slowfast.driven.results.open_drive_results), JSON for the theory "
                        "(default: none)")
    add_max_events_arg(p)
    add_progress_arg(p)
    p.set_defaults(func=run)


def _motion_values(items: list[str]) -> dict[str, float]:
    from ..errors import ParameterError

    try:
        return parse_params(items)
    except ParameterError as exc:
        raise ParameterError(str(exc).replace("--param", "--motion-param")) from None


def _flag(name: str) -> str:
    """How the command spells an API argument (``motion_values`` is ``--motion-param``)."""
    from ..arguments import cli_flag

    return "--motion-param" if name == "motion_values" else cli_flag(name)


def run(args: argparse.Namespace) -> int:
    from ..arguments import named_as

    with named_as(_flag):
        return _run(args)


def _run(args: argparse.Namespace) -> int:
    api.check_epsilon(args.method, args.epsilon)
    api.check_stop_ratio(args.method, args.stop_ratio)
    check_out(args.out)
    system = bound_system(args)
    values = _motion_values(args.motion_param)
    if args.method == "theory":
        th = api.drive_theory(system, motion=args.motion, period=args.period,
                              motion_values=values)
        summary = th.summary()
        summary["parameters"] = dict(system.params)
        if args.json:  # printed before the file is written: a failed write loses nothing
            print_json(summary)
            save(args.out, th.to_json, announce=False)
            return 0
        sa = th.small_amplitude
        print(f"{system.name}: theory, y(t) = {th.attrs['motion']}")
        for key in ("log_energy_rate", "mean_energy_rate", "variance_rate"):
            small = f" (small amplitude: {sa[key]:.6g})" if key in sa else ""
            print(f"  {key:17s} = {getattr(th, key):.6g} per unit time{small}")
        for note in th.notes:
            print(f"  note: {note}")
        save(args.out, th.to_json)
        return 0
    rs = api.drive_runs(system, motion=args.motion, method=args.method, epsilon=args.epsilon,
                        members=args.members, runs=args.runs, t_max=args.t_max, seed=args.seed,
                        period=args.period, motion_values=values, sample_dt=args.sample_dt,
                        fit_start=args.fit_start, fit_end=args.fit_end, phase=args.phase,
                        initial=args.initial, stop_ratio=args.stop_ratio,
                        max_events=getattr(args, "max_events", None), progress=progress(args))
    summary = saved_summary(rs, system, None)  # written after printing: nothing is lost
    if args.json:
        print_json(summary)
        save(args.out, rs.to_netcdf, announce=False)
        return 0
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
        print(f"  run {i}: " + ", ".join(f"{k} {rs.rates_of(k)[i]:.5g}"
                                          for k in ("log_energy_rate", "mean_energy_rate",
                                                    "variance_rate")))
    from ..analysis.uncertainty import no_error

    for key in ("log_energy_rate", "mean_energy_rate", "variance_rate"):
        n = rs.runs_of(key)  # +- is the standard error of the mean over runs
        print(f"  {key:17s} = {getattr(rs, key):.6g} +- {getattr(rs, key + '_sem'):.2g} per "
              f"unit time (s.e.m. over {n} runs, spread {getattr(rs, key + '_std'):.2g})"
              if n > 1 else f"  {key:17s} = {getattr(rs, key):.6g} per unit time "
              f"({no_error(n)})")
    print(f"  (wall {float(rs.attrs.get('elapsed_s', 0.0)):.1f} s)")
    save(args.out, rs.to_netcdf)
    return 0
