"""``slowfast reproduce``: every experiment the installed plugins declare, and a report.

``--quick`` (the default) runs small ensembles and the cheaper masses so that the
whole job finishes in minutes on two cores; ``--full`` uses the published
ensemble sizes and every mass. Output in ``--out-dir``: ``report.md`` with each
number beside the published one, ``<system>_rates.json``, PNG figures
(``Delta KE(t)`` overlays, rates against sqrt(m), level-set portraits) and the
resumable run store ``store/``. This is :func:`slowfast.reproduce`.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from .common import add_lanes_arg, add_max_events_arg, api_arguments, describe, registry
from .output import progress, sweep_outputs
from .sweep_args import add_sweep_args


def register(sub) -> None:
    p = sub.add_parser("reproduce", help="rerun the published experiments; write a report",
                       description=describe(__doc__, 1))
    size = p.add_mutually_exclusive_group()
    size.add_argument("--quick", action="store_true",
                      help="small ensembles and the cheaper masses, minutes (the default)")
    size.add_argument("--full", action="store_true",
                      help="the published ensemble sizes and every mass (hours)")
    p.add_argument("--systems", default=None, metavar="S1,S2",
                   help="comma-separated subset of systems (default: every system with "
                        "declared experiments)")
    p.add_argument("--no-portraits", action="store_true", help="skip the level-set portraits")
    p.add_argument("--no-driven", action="store_true",
                   help="skip the driven-wall experiments the plugins declare")
    for name, what in (("members", "direct members per run"), ("runs", "direct runs per case"),
                       ("model-members", "model members per run"),
                       ("model-runs", "model runs per case")):
        p.add_argument(f"--{name}", type=int, default=None,
                       help=f"override the experiments' {what} (the report says so; "
                            "default: the experiment's)")
    add_lanes_arg(p)
    add_max_events_arg(p)
    add_sweep_args(p, "reproduce-out")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..api.reproduce import reproduce
    from ..arguments import text_list
    from ..sweeps import accepting_stale

    registry()  # a plugin that failed to load is a warning, before any work
    out = Path(args.out_dir)
    with accepting_stale(args.accept_stale):  # the run store that reproduce() opens
        rep = reproduce(**api_arguments(
            args, reproduce, out_dir=out,
            systems=None if args.systems is None else text_list("--systems", args.systems)))
    with sweep_outputs(out / "store", rep.rows()):  # a figure or the report fails: one line
        path = rep.write_report(out, portraits=not args.no_portraits,
                                driven=not args.no_driven, progress=progress(args))
    print(f"wrote {path} ({rep.wall_s:.0f} s)")
    return 0
