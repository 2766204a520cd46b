"""Argument helpers shared by the subcommands."""

from __future__ import annotations

import argparse
import json
import sys
from typing import Any

from ..errors import ParameterError
from ..plugins import Registry, load


def parse_params(items: list[str] | None) -> dict[str, float]:
    """``["k=81", "E=1"]`` -> ``{"k": 81.0, "E": 1.0}``; malformed items are user errors."""
    out: dict[str, float] = {}
    for item in items or []:
        key, sep, value = item.partition("=")
        key = key.strip()
        if not sep or not key:
            raise ParameterError(f"--param {item!r} must look like KEY=VALUE")
        try:
            out[key] = float(value)
        except ValueError:
            raise ParameterError(f"--param {key}={value!r}: the value must be a number") from None
    return out


def add_system_args(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("name", help="system name (see `slowfast list`)")
    parser.add_argument(
        "--param", "-p", action="append", metavar="KEY=VALUE", default=[],
        help="override a parameter (repeatable)",
    )


def registry() -> Registry:
    reg = load()
    for plugin, why in reg.failures.items():
        print(f"slowfast: warning: plugin {plugin!r} skipped: {why}", file=sys.stderr)
    return reg


def positive(name: str, value: float, *, integer: bool = False) -> None:
    if integer and (value != int(value) or value < 1):
        raise ParameterError(f"{name} = {value} must be an integer >= 1")
    if not value > 0:
        raise ParameterError(f"{name} = {value} must be > 0")


def print_json(obj: Any) -> None:
    json.dump(obj, sys.stdout, indent=2, default=float)
    sys.stdout.write("\n")


def add_ensemble_args(p: argparse.ArgumentParser, *, members: int, t_max: float) -> None:
    """Options every ensemble command shares (``model``, ``direct``)."""
    p.add_argument("--ensemble", type=float, default=0.9,
                   help="initial bar energy fraction E_b(0)/E, in (0, 1) (default 0.9)")
    p.add_argument("--members", type=int, default=members, help="members per run (>= 1)")
    p.add_argument("--runs", type=int, default=10, help="independent runs (>= 1)")
    p.add_argument("--t-max", type=float, default=t_max, help="end time (> 0)")
    p.add_argument("--seed", type=int, default=1, help="root seed (SeedSequence)")
    p.add_argument("--sample-dt", type=float, default=None,
                   help="spacing of the Delta KE samples (default: shortest period / 8)")
    p.add_argument("--threshold", type=float, default=1.0,
                   help="fit window ends where ln|dKE(0)/dKE(T)| first reaches this (default 1)")
    p.add_argument("--fit-start", type=float, default=0.0, help="start of the fit window")
    p.add_argument("--json", action="store_true", help="print one JSON object")
    p.add_argument("--out", default=None, metavar="FILE.nc", help="write a netCDF file")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")


def check_ensemble_args(args: argparse.Namespace) -> None:
    if not 0.0 < args.ensemble < 1.0:
        raise ParameterError(f"--ensemble = {args.ensemble} must lie in (0, 1)")
    if args.members < 1:
        raise ParameterError(f"--members = {args.members} must be >= 1")
    if args.runs < 1:
        raise ParameterError(f"--runs = {args.runs} must be >= 1")
    if not args.t_max > 0:
        raise ParameterError(f"--t-max = {args.t_max} must be > 0")
    if args.sample_dt is not None and not args.sample_dt > 0:
        raise ParameterError(f"--sample-dt = {args.sample_dt} must be > 0")
    if not args.threshold > 0:
        raise ParameterError(f"--threshold = {args.threshold} must be > 0")
    if args.fit_start < 0:
        raise ParameterError(f"--fit-start = {args.fit_start} must be >= 0")


def print_rates(label: str, rs, out: str | None) -> None:
    """The human-readable summary of a RunSet."""
    print(label)
    for i, (r, T) in enumerate(zip(rs.rates, rs.fit_T, strict=True)):
        note = "" if T == T else "  (threshold not reached: rate undefined)"
        print(f"  run {i}: rate {r:.6g} per unit time, fit T = {T:.4g}{note}")
    print(f"  rate = {rs.rate_mean:.6g} +- {rs.rate_std:.2g} per unit time "
          f"(wall {rs.attrs.get('wall_time_s', float('nan')):.1f} s)")
    if out:
        print(f"  wrote {out}")
