"""Where the command's messages go: results on stdout, everything else on stderr.

Library code logs to the ``slowfast`` logger (a dask dashboard link, timings); the
command shows INFO and up by default, DEBUG with ``-v``, only errors with ``-q``.
"""

from __future__ import annotations

import argparse
import contextlib
import logging
import math
import os
import sys
from collections.abc import Callable, Iterator, Mapping, Sequence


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
    # no_progress: the Namespace of older callers
    if value is None and (getattr(args, "no_progress", False) or getattr(args, "quiet", False)):
        return False
    return value


def add_progress_arg(p: argparse.ArgumentParser) -> None:
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="progress bars on stderr (default: only when stderr is a terminal)")


def check_out(path: str | None, flag: str = "--out") -> None:
    """Refuse, before any work, an output file that could not be written: a directory, a
    device such as /dev/full, a read-only file, a missing or unwritable directory."""
    if path is None:
        return
    from ..io import check_writable

    if path.endswith(("/", os.sep)) or os.path.isdir(path):
        from ..errors import ParameterError

        raise ParameterError(f"{flag} {path}: is a directory; {flag} names a file (FILE.nc)")
    check_writable(path, flag)


def save(path: str | None, write: Callable[[str], object], announce: bool = True) -> None:
    """``write(path)`` after the results are on stdout (flushed first: a failed write, or a
    crash in it, must not take the printed numbers with it); ``announce``: say so."""
    if path is None:
        return
    sys.stdout.flush()
    write(path)
    if announce:
        print(f"  wrote {path}")


@contextlib.contextmanager
def sweep_outputs(store: os.PathLike, rows: Sequence[Mapping[str, object]]) -> Iterator[None]:
    """Around the writing of a sweep's report and figures: if one cannot be written, the
    rates in ``rows`` (``Comparison.rows()``-like dicts) go to stdout, then one line says
    what failed and that a rerun only redraws (every run is in ``store``)."""
    from ..io import OutputError

    try:
        yield
    except OutputError as exc:
        print("rates (per unit time; the report could not be written):")
        for r in rows:
            m = r.get("m")
            rate, err = r.get("rate"), r.get("rate_err")
            pm = f" +- {err:.2g}" if isinstance(err, float) and math.isfinite(err) else ""
            print(f"  {r.get('system', '')}{' ' if r.get('system') else ''}{r.get('method')}"
                  f"{'' if m is None else f', m = {m:g}'}, E_b(0) = {r.get('ensemble'):g} E: "
                  f"{rate:.6g}{pm} ({r.get('runs')} runs x {r.get('members')} members)")
        sys.stdout.flush()
        raise OutputError(f"{exc}; the runs are kept in {store}: rerun the same command to "
                          "write the report (stored runs are not computed again)") from None
