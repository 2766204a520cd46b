"""The ``slowfast`` command: one small module per subcommand, each a thin layer over
:mod:`slowfast.api`.

Each subcommand module defines ``register(subparsers)`` (adds its parser and sets
``func``) and ``run(args) -> int``. User mistakes raise
:class:`~slowfast.errors.SlowfastError`; :func:`main` prints them as one line and
exits with status 2, without a traceback, and so does a malformed command line; an
output file that could not be written after the work was done (a full disk) is one
line and status 1, with the results already on stdout. Ctrl-C is one line and status
130, SIGTERM the same with status 143: both unwind the command (a sweep closes its
cluster and keeps its finished tasks). Every subcommand takes ``-q``/``-v``; messages
other than results go to stderr.
"""

from __future__ import annotations

import argparse
import contextlib
import importlib
import os
import re
import signal
import sys
import threading
import warnings

from .. import __version__, own_process
from ..errors import SlowfastError
from .output import configure_logging

#: Subcommand modules, in the order ``--help`` lists them. Missing ones are skipped
#: so that a partial checkout still runs.
COMMANDS = ("list", "derive", "model", "direct", "compare", "reproduce", "scan", "cache", "drive",
            "stress", "draw", "check")


class HelpFormatter(argparse.HelpFormatter):
    """Every option's help ends with its default, unless the text already gives it."""

    def _get_help_string(self, action: argparse.Action) -> str:
        text = action.help or ""
        shown = "default" in text.lower() or "%(default)" in text
        d = action.default  # identity: 0 and 0.0 are defaults worth showing, False is not
        if (shown or not action.option_strings or d is None or d is False or d == []
                or d is argparse.SUPPRESS):
            return text
        return text + " (default: %(default)s)"


class Parser(argparse.ArgumentParser):
    """An argument parser whose errors are one line and exit status 2, like every other
    user mistake (argparse's own prints the usage first)."""

    def __init__(self, *args, **kwargs) -> None:
        kwargs.setdefault("formatter_class", HelpFormatter)
        super().__init__(*args, **kwargs)
        # argparse takes "-1e-3" and "-inf" for options ("expected one argument"); no
        # option here looks like a number, so every negative number is a value and
        # gets its range message
        number = r"(\d+\.?\d*|\.\d+)([eE][-+]?\d+)?|inf|infinity|nan"
        self._negative_number_matcher = re.compile(  # a list too: --masses -1e-3,1e-4
            rf"^-({number})(\s*,\s*-?({number})?)*$", re.IGNORECASE)

    def error(self, message: str):  # noqa: D102 - argparse's hook
        print(f"{self.prog}: error: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    parser = Parser(prog="slowfast", description="Slow-fast systems with non-ergodic fast "
                                                 "parts: derive, model, simulate.")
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
    for p in sub.choices.values():
        p.add_argument("-q", "--quiet", action="store_true",
                       help="only results and errors: no progress bars, notes or warnings")
        p.add_argument("-v", "--verbose", action="count", default=0,
                       help="also timings and details on stderr (-vv: dask's own messages)")
    return parser


@contextlib.contextmanager
def _agg():
    """Agg while the command runs (it only writes files); ``MPLBACKEND`` is put back
    afterwards, so a process that goes on (a notebook) keeps its own backend."""
    if "matplotlib" in sys.modules:
        import matplotlib

        matplotlib.use("Agg")
        yield
        return
    old = os.environ.get("MPLBACKEND")
    os.environ["MPLBACKEND"] = "Agg"
    try:
        yield
    finally:
        if old is None:
            os.environ.pop("MPLBACKEND", None)
        else:
            os.environ["MPLBACKEND"] = old


class Terminated(KeyboardInterrupt):
    """SIGTERM, raised where Ctrl-C raises ``KeyboardInterrupt``, so that everything that
    cleans up after Ctrl-C (a sweep's cluster, a half-written file) does so for both."""


@contextlib.contextmanager
def _sigterm_unwinds():
    """Turn SIGTERM into :class:`Terminated` while a command runs, so a local cluster is
    closed rather than left to the resource tracker; a second SIGTERM kills at once."""
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers can only be set from the main thread
        return

    def raise_terminated(signum, frame):
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        # raised inside a blocking dask call, it leaves a coroutine never awaited, whose
        # RuntimeWarning at unwinding would come before the command's one line
        warnings.filterwarnings("ignore", "coroutine .* was never awaited", RuntimeWarning)
        raise Terminated

    def swallowed(unraisable):
        # the signal landed in a finaliser or weakref callback, whose exceptions Python
        # drops: deliver it again shortly, where it can unwind the command
        if isinstance(unraisable.exc_value, Terminated):
            signal.signal(signal.SIGTERM, raise_terminated)
            threading.Timer(0.05, os.kill, (os.getpid(), signal.SIGTERM)).start()
            return
        hook(unraisable)

    previous = signal.signal(signal.SIGTERM, raise_terminated)
    hook, sys.unraisablehook = sys.unraisablehook, swallowed
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, previous)
        sys.unraisablehook = hook


def command() -> None:
    """The ``slowfast`` executable (and ``python -m slowfast``): :func:`main` in a process
    of its own, with the settings of :mod:`slowfast.own_process` (collector, BLAS probe)."""
    own_process.configure()
    sys.exit(main())


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, --version, or a malformed line (already one line)
        return int(exc.code or 0)
    if not getattr(args, "func", None):
        parser.print_help()
        return 2
    with _agg():
        return _run(args)


def _run(args) -> int:
    from ..cache import notice

    quiet = getattr(args, "quiet", False)
    configure_logging(quiet=quiet, verbose=getattr(args, "verbose", 0))
    enabled = notice.ENABLED
    if quiet:  # the compile cache's "compiling ..." status lines, for this command only
        notice.ENABLED = False
    from ..arguments import cli_flag, named_as

    try:
        with _sigterm_unwinds(), named_as(cli_flag):  # checks name --flags, not arguments
            return int(args.func(args) or 0)
    except SlowfastError as exc:
        print(f"slowfast {args.command}: error: {exc}", file=sys.stderr)
        return int(getattr(exc, "exit_status", 2))  # 1: an output file after the work
    except BrokenPipeError:  # output piped into `head` and the like
        sys.stderr.close()
        return 0
    except Terminated:
        print(f"slowfast {args.command}: terminated (SIGTERM)", file=sys.stderr)
        return 143
    except KeyboardInterrupt:
        print(f"slowfast {args.command}: interrupted", file=sys.stderr)
        return 130
    finally:
        notice.ENABLED = enabled  # main() called from Python leaves the process as it was
