"""Where the command's messages go: results on stdout, everything else on stderr.

Library code logs to the ``slowfast`` logger (a dask dashboard link, timings); the
command shows INFO and up by default, DEBUG with ``-v``, only errors with ``-q``.
"""

from __future__ import annotations

import argparse
import logging
import sys


class _Stderr(logging.Handler):
    """Writes to the *current* ``sys.stderr`` (tests swap it between calls)."""

    def emit(self, record: logging.LogRecord) -> None:
        kind = "warning: " if record.levelno >= logging.WARNING else ""
        print(f"slowfast: {kind}{record.getMessage()}", file=sys.stderr)


def configure_logging(quiet: bool = False, verbose: int = 0) -> None:
    log = logging.getLogger("slowfast")
    for h in [h for h in log.handlers if isinstance(h, _Stderr)]:
        log.removeHandler(h)  # main() may run many times in one process
    log.addHandler(_Stderr())
    log.propagate = False
    log.setLevel(logging.ERROR if quiet else logging.DEBUG if verbose else logging.INFO)
    # dask's own INFO chatter only with -vv; its warnings (lost workers) by default
    logging.getLogger("distributed").setLevel(
        logging.ERROR if quiet else logging.INFO if verbose >= 2 else logging.WARNING)


def progress(args: argparse.Namespace) -> bool | None:
    """``--progress``/``--no-progress`` as given; ``None`` (only on a terminal) unless ``-q``."""
    value = getattr(args, "progress", None)
    if value is None and getattr(args, "no_progress", False):  # older callers' Namespace
        return False
    if value is None and getattr(args, "quiet", False):
        return False
    return value


def add_progress_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bars on stderr (default: only when stderr is a terminal)")
