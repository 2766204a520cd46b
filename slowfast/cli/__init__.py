"""The ``slowfast`` command: one small module per subcommand.

Each subcommand module defines ``register(subparsers)`` (adds its parser and sets
``func``) and ``run(args) -> int``. User mistakes raise
:class:`~slowfast.errors.SlowfastError`; :func:`main` prints them as one line and
exits with status 2, without a traceback.
"""

from __future__ import annotations

import argparse
import importlib
import sys

from .. import __version__
from ..errors import SlowfastError

#: Subcommand modules, in the order ``--help`` lists them. Missing ones are skipped
#: so that a partial checkout still runs.
COMMANDS = ("list", "derive", "model", "direct", "compare", "reproduce", "scan")


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="slowfast",
        description="Slow-fast systems with non-ergodic fast parts: derive, model, simulate.",
    )
    parser.add_argument("--version", action="version", version=f"slowfast {__version__}")
    sub = parser.add_subparsers(dest="command", metavar="COMMAND")
    for name in COMMANDS:
        try:
            module = importlib.import_module(f"{__name__}.{name}")
        except ModuleNotFoundError as exc:
            if exc.name == f"{__name__}.{name}":
                continue
            raise
        module.register(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    try:
        return int(args.func(args) or 0)
    except SlowfastError as exc:
        print(f"slowfast {args.command}: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stderr.close()
        return 0
    except KeyboardInterrupt:
        print(f"slowfast {args.command}: interrupted", file=sys.stderr)
        return 130


