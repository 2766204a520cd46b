"""Argument helpers shared by the subcommands.

Nothing heavy is imported here: ``slowfast --help`` must start at once.
"""

from __future__ import annotations

import argparse
import json
import logging
import re
import sys
from collections.abc import Callable
from typing import TYPE_CHECKING, Any

from ..errors import ParameterError
from .output import add_progress_arg, check_out, progress, save

if TYPE_CHECKING:
    from ..analysis.results import RunSet
    from ..api import BoundSystem
    from ..plugins import Registry

log = logging.getLogger("slowfast")


def describe(doc: str | None, paragraph: int = 1) -> str:
    """A paragraph of a module docstring as ``--help`` text (no reST markup)."""
    text = (doc or "").split("\n\n")[paragraph]
    text = re.sub(r":\w+:`~?([^`]+)`", r"\1", text)
    return text.replace("``", "")


def parse_params(items: list[str] | None, flag: str = "--param") -> dict[str, float]:
    """``["k=81", "E=1"]`` -> ``{"k": 81.0, "E": 1.0}``; malformed items are user errors,
    naming the option ``flag``."""
    out: dict[str, float] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ParameterError(f"{flag} {item!r} must look like KEY=VALUE")
        if key in out:  # the second would silently win
            raise ParameterError(f"{flag} {key} is given twice")
        try:
            out[key] = float(value)
        except ValueError:
            raise ParameterError(f"{flag} {key}={value!r}: the value must be a number") from None
    return out


def add_system_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="system name (see `slowfast list`)")
    parser.add_argument("--param", "-p", action="append", metavar="KEY=VALUE", default=[],
                        help="override a parameter, checked against its range (repeatable; "
                             "default: the plugin's values, see `slowfast derive NAME`)")


def registry() -> Registry:
    """The installed plugins; each one that failed to load is a warning on stderr."""
    from ..api import registry as load

    reg = load()
    for plugin, why in reg.failures.items():
        log.warning("plugin %r skipped: %s", plugin, why)
    return reg


def bound_system(args: argparse.Namespace) -> BoundSystem:
    """``NAME --param K=V ...`` as a :func:`slowfast.system`."""
    from ..api import system

    return system(registry().get(args.name), **parse_params(getattr(args, "param", [])))


def print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=2, default=float)
    sys.stdout.write("\n")


def api_arguments(args: argparse.Namespace, fn: Callable, **given: Any) -> dict[str, Any]:
    """The keyword arguments of the API function ``fn`` that the command has options of the
    same name for (``--t-max`` is ``t_max``), as parsed (``progress``: :func:`.output.progress`),
    and ``given`` (options that need converting first) over them."""
    from ..api.runs import defaults

    names = defaults(fn)
    return {**{k: getattr(args, k) for k in names if hasattr(args, k)},
            **({"progress": progress(args)} if "progress" in names else {}), **given}


# ---------------------------------------------------------------------- run commands
# ``model``, ``direct`` and ``drive`` run ensembles, whatever moves the wall (the springy
# bar or a prescribed path): they share their options, and end the same way.
def add_size_args(p: argparse.ArgumentParser, d: dict[str, Any], *, members_low: int = 1,
                  sample_dt_help: str) -> None:
    """``--members``, ``--runs``, ``--t-max``, ``--seed``, ``--sample-dt``; ``d``: the
    runner's defaults (:func:`slowfast.api.runs.defaults`)."""
    p.add_argument("--members", type=int, default=d["members"],
                   help=f"members per run (>= {members_low})")
    p.add_argument("--runs", type=int, default=d["runs"], help="independent runs (>= 1)")
    p.add_argument("--t-max", type=float, default=d["t_max"], help="end time (> 0)")
    p.add_argument("--seed", type=int, default=d["seed"],
                   help="root seed (>= 0); run r draws from SeedSequence(seed).spawn(runs)[r]")
    p.add_argument("--sample-dt", type=float, default=None, help=sample_dt_help)


def add_fit_start_arg(p: argparse.ArgumentParser, d: dict[str, Any]) -> None:
    p.add_argument("--fit-start", type=float, default=d["fit_start"],
                   help="start of the fit window (>= 0)")


def add_output_args(p: argparse.ArgumentParser, *, out_metavar: str, out_help: str) -> None:
    """``--json``, ``--out``, ``--max-events``, ``--progress``: how a run command ends."""
    p.add_argument("--json", action="store_true", help="print one JSON object instead of text")
    p.add_argument("--out", default=None, metavar=out_metavar, help=out_help)
    add_max_events_arg(p)
    add_progress_arg(p)


def add_ensemble_args(p: argparse.ArgumentParser, runner: Callable) -> None:
    """Options every springy ensemble command shares (``model``, ``direct``); the defaults
    are the Python API's (``runner`` is :func:`slowfast.model_runs` or ``direct_runs``)."""
    from ..api.runs import defaults

    d = defaults(runner)
    p.add_argument("--ensemble", type=float, default=d["ensemble"],
                   help="initial bar energy fraction E_b(0)/E, in (0, 1)")
    add_size_args(p, d, sample_dt_help="spacing of the Delta KE samples (default: shortest "
                                       "period / 8)")
    p.add_argument("--threshold", type=float, default=d["threshold"],
                   help="the fit window ends where ln|dKE(0)/dKE(T)| first reaches this (> 0)")
    add_fit_start_arg(p, d)
    add_output_args(p, out_metavar="FILE.nc",
                    out_help="also write every run's Delta KE(t) and fit to this netCDF file "
                             "(read it back with slowfast.open_results; default: none)")


def run_command(args: argparse.Namespace, fn: Callable[..., Any],
                text: Callable[[Any, BoundSystem, dict[str, Any]], None], *,
                given: Callable[[], dict[str, Any]] | None = None,
                extra: Callable[[Any], dict[str, Any]] | None = None,
                write: Callable[[Any], Callable[[str], object]] | None = None) -> int:
    """The one path of every run command: ``--out`` checked before any work, the system
    bound from ``NAME --param``, ``fn(system, **api_arguments(args, fn, **given()))``, its
    summary (with the parameters, and ``extra(result)``) printed as one JSON object (``--json``)
    or as ``text(result, system, summary)``, then ``--out`` written: after the printing, so
    that a failed write loses nothing. ``write(result)``: the writer (default ``to_netcdf``)."""
    check_out(args.out)
    system = bound_system(args)
    result = fn(system, **api_arguments(args, fn, **(given() if given else {})))
    summary = {**result.summary(), "parameters": dict(system.params),
               **(extra(result) if extra is not None else {})}
    if args.json:
        print_json(summary)
    else:
        text(result, system, summary)
    save(args.out, result.to_netcdf if write is None else write(result),
         announce=not args.json)
    return 0


def add_max_events_arg(p: argparse.ArgumentParser) -> None:
    """``--max-events N``: the budget every run is estimated against before it starts."""
    from ..api.budget import DEFAULT_MAX_EVENTS

    p.add_argument("--max-events", type=float, default=None, metavar="N",
                   help="refuse a run whose estimated events (direct: boundary events, "
                        "model: RK4 steps or path segments, over all members and runs) "
                        f"exceed N (default: {DEFAULT_MAX_EVENTS:g})")


def add_lanes_arg(p: argparse.ArgumentParser) -> None:
    """``--lanes K`` of the commands that run the direct simulation."""
    p.add_argument("--lanes", type=int, default=None, metavar="K",
                   help="run K members per thread side by side (4, 8 or 16) where the system's "
                        "direct kernel has a lanes version: the same events, about 2x faster at m "
                        "= 1e-7, slower at m >= 1e-5 (default: none, one member at a time)")


def print_rates(label: str, rs: RunSet, out: str | None) -> None:
    """The human-readable summary of a RunSet."""
    print(label)
    for i, (r, T) in enumerate(zip(rs.rates, rs.fit_T, strict=True)):
        note = "" if T == T else "  (threshold not reached: rate undefined)"
        print(f"  run {i}: rate {r:.6g} per unit time, fit T = {T:.4g}{note}")
    from ..analysis.uncertainty import count, no_error

    n = rs.rate_runs  # +- is the standard error of the mean, as in the API and the reports
    wall = f"wall {rs.attrs.get('wall_time_s', float('nan')):.1f} s"
    if rs.rate_status == "not reached":  # a mean of the runs that crossed on noise is no rate
        print(f"  rate = none ({rs.rate_flag}; a rate needs more than half): rate < "
              f"{rs.rate_bound:.3g} per unit time (threshold / run length); {wall}")
    else:
        err = (f" +- {rs.rate_sem:.2g} per unit time (s.e.m. over {n} runs, spread "
               f"{rs.rate_std:.2g}" if n > 1 else f" per unit time ({no_error(n)}")
        flag = f"; {rs.rate_flag}" if rs.rate_flag else ""
        print(f"  rate = {rs.rate_mean:.6g}{err}{flag}; {wall})")
    k = count(rs.rates_logfit)
    lerr = (f" +- {rs.rate_logfit_sem:.2g} (s.e.m. over {k} runs)" if k > 1
            else f" ({no_error(k)})")
    print(f"  log-fit rate = {rs.rate_logfit:.6g}{lerr} per unit time "
          f"(no threshold; fit of {rs.logfit_window})")
    if out:
        print(f"  wrote {out}")
