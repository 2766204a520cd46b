"""Options of the commands that run sweeps (``compare``, ``reproduce``, ``scan``).

They write a directory (``--out-dir``; ``--out`` is a file everywhere else, and here
says so) and run on dask: a local cluster, an existing ``--scheduler`` (checked
within ``--connect-timeout``), or this process with ``--local``.
"""

from __future__ import annotations

import argparse
import contextlib
import os
from collections.abc import Iterator
from pathlib import Path

from .output import add_progress_arg


class _NotADirectoryOption(argparse.Action):
    """``--out`` names a file in every command; a sweep's output is a directory."""

    def __call__(self, parser, namespace, values, option_string=None):
        parser.error(f"--out names a file in every slowfast command; the output directory "
                     f"of this one is --out-dir {values}")


def _out_dir(text: str) -> str:
    """A directory that exists or can be made: refused at parse time, before any work."""
    if not text.strip():
        raise argparse.ArgumentTypeError("the output directory must not be empty")
    path = Path(text)
    try:
        if path.exists() and not path.is_dir():
            raise argparse.ArgumentTypeError(f"{text} exists and is not a directory")
        for parent in path.absolute().parents:
            if parent.exists():
                if not parent.is_dir():
                    raise argparse.ArgumentTypeError(f"{text}: {parent} is not a directory")
                break
    except OSError as exc:  # a name too long, a loop of links
        raise argparse.ArgumentTypeError(f"{text}: {exc.strerror or exc}") from None
    return text


class _Scheduler(argparse.Action):
    """An address of a form dask can use here; refused at parse time, before any work."""

    def __call__(self, parser, namespace, values, option_string=None):
        from ..api.cluster import address_problem

        why = address_problem(values)  # an empty one would silently mean a local cluster
        if why:
            parser.error(f"--scheduler {values!r} is not a dask scheduler address: {why}")
        setattr(namespace, self.dest, values)


def add_sweep_args(p: argparse.ArgumentParser, default_out: str) -> None:
    p.add_argument("--out-dir", type=_out_dir, default=default_out, metavar="DIR",
                   help="output directory: report, figures and the resumable run store "
                        "DIR/store (created if missing)")
    p.add_argument("--out", action=_NotADirectoryOption, help=argparse.SUPPRESS)
    p.add_argument("--scheduler", action=_Scheduler, default=None, metavar="ADDRESS",
                   help="address of an existing dask scheduler, tcp://HOST:PORT (default: "
                        "start a local cluster)")
    p.add_argument("--connect-timeout", type=float, default=10.0, metavar="SECONDS",
                   help="give up on --scheduler after this many seconds")
    p.add_argument("--dashboard", action="store_true",
                   help="start the local cluster with its dask dashboard and print the link "
                        "(an existing --scheduler's link is always printed)")
    p.add_argument("--workers", type=int, default=os.cpu_count() or 1,
                   help="local cluster worker processes (default: one per core, here %(default)s)")
    p.add_argument("--local", action="store_true",
                   help="run in this process, without dask (same results)")
    p.add_argument("--seed", type=int, default=1, help="root seed (>= 0)")
    p.add_argument("--accept-stale", action="store_true",
                   help="use stored runs computed by other slowfast code or under other defaults "
                        "(reported as stale) instead of moving them aside and computing them again")
    add_progress_arg(p)


@contextlib.contextmanager
def cluster(args: argparse.Namespace) -> Iterator[str | None]:
    """The scheduler address to hand to ``run_sweep`` (settled before any work)."""
    from ..api.cluster import sweep_cluster
    from ..sweeps import accepting_stale

    with sweep_cluster(args.scheduler, workers=args.workers, local=args.local,
                       dashboard=args.dashboard,
                       connect_timeout=args.connect_timeout) as found, \
            accepting_stale(args.accept_stale):  # the stores opened meanwhile follow it
        yield found.scheduler
