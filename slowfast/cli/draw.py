"""``slowfast draw NAME``: the table, a member's path, the boundary map or an animation.

Draws the table of an installed system with the bar at ``--y-b`` and the band of bar
heights its energy reaches; ``--trajectory`` adds a member's path over ``[0, --t-max]``
(the frozen billiard, or the direct simulation with ``--m``), ``--boundary-map`` draws the
frozen billiard's boundary (Birkhoff) map, ``--animate`` writes a GIF (or MP4 where ffmpeg
exists) of a member, the bar moving with ``--m`` (slowfast.report.drawing).
"""

from __future__ import annotations

import argparse
from pathlib import Path

from ..errors import ParameterError
from .common import add_system_args, bound_system, describe

FIGURES = (".png", ".pdf", ".svg")
ANIMATIONS = (".gif", ".mp4")


def register(sub) -> None:
    p = sub.add_parser("draw", help="draw a system's table, a path, its boundary map or an "
                                    "animation", description=describe(__doc__))
    add_system_args(p)
    what = p.add_mutually_exclusive_group()
    what.add_argument("--trajectory", action="store_true",
                      help="a member's path on the table, coloured by time")
    what.add_argument("--boundary-map", action="store_true",
                      help="the frozen billiard's boundary map (s against v_tangent/|v|)")
    what.add_argument("--animate", action="store_true",
                      help="a member as an animation (.gif, or .mp4 where ffmpeg exists); "
                           "with --m the bar moves")
    p.add_argument("--y-b", type=float, default=None, metavar="Y",
                   help="bar position (default 0, its rest; the frozen billiard's bar)")
    p.add_argument("--t-max", type=float, default=None, metavar="T",
                   help="end of the path's time window (> 0; default 10, animations 5)")
    p.add_argument("--m", type=float, default=None,
                   help="mass ratio in (0, 1): the path from the direct simulation with the "
                        "moving bar (default: the frozen billiard; compiles on first use)")
    p.add_argument("--orbits", type=int, default=60, help="boundary map: orbits (>= 1)")
    p.add_argument("--bounces", type=int, default=400, help="boundary map: hits per orbit (>= 1)")
    p.add_argument("--seed", type=int, default=0, help="seed of the initial states (>= 0)")
    p.add_argument("--out", default=None, metavar="FILE",
                   help="file to write: .png, .pdf or .svg (animations .gif or .mp4; "
                        "default NAME.png, NAME-trajectory.png, NAME-map.png, NAME.gif)")
    p.set_defaults(func=run)


def _out(args: argparse.Namespace) -> Path:
    from .output import check_out

    kind = "-trajectory" if args.trajectory else "-map" if args.boundary_map else ""
    out = args.out if args.out is not None else (
        f"{args.name}.gif" if args.animate else f"{args.name}{kind}.png")
    allowed = ANIMATIONS if args.animate else FIGURES
    if not out.strip() or Path(out).suffix.lower() not in allowed:
        raise ParameterError(f"--out {out!r} must end in {', '.join(allowed)}")
    check_out(out)
    return Path(out)


def run(args: argparse.Namespace) -> int:
    from ..arguments import integer, open_interval, positive
    from ..report import drawing

    system = bound_system(args)
    out = _out(args)
    table = system.table()
    # every option is checked, used or not: a typo never passes silently
    y_b = drawing._check_y_b(table, args.y_b)
    t_max = positive("t_max", args.t_max if args.t_max is not None else
                     (5.0 if args.animate else 10.0))
    m = None if args.m is None else open_interval("m", args.m, 0.0, 1.0)
    orbits = integer("orbits", args.orbits, high=10**5)
    bounces = integer("bounces", args.bounces, high=10**6)
    seed = integer("seed", args.seed, low=0)
    if args.animate:
        written = drawing.animate(system, out, t_max, y_b=y_b, m=m, seed=seed)
        print(f"wrote {written} ({'MP4, ffmpeg' if written.suffix == '.mp4' else 'GIF, Pillow'})")
        return 0
    from matplotlib.figure import Figure

    from ..io import save_figure

    if args.boundary_map:
        fig = Figure(figsize=(7.0, 4.4))
        drawing.plot_boundary_map(system, y_b, orbits, bounces, fig.subplots(), seed=seed)
    elif args.trajectory:
        fig = Figure(figsize=(5.6, 5.6))
        drawing.plot_trajectory(system, t_max, y_b=y_b, m=m, seed=seed, ax=fig.subplots())
    else:
        fig = Figure(figsize=(5.0, 5.6))
        drawing.plot_table(system, y_b, fig.subplots())
    save_figure(fig, out, dpi=130, bbox_inches="tight")
    print(f"wrote {out}")
    return 0
