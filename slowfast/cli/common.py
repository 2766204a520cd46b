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
