"""``slowfast stress [SYSTEMS]``: fuzz the direct simulation with every invariant checked.

Random tables from each system's parameter ranges, masses log-uniform in [1e-9, 1e-2],
initial states weighted towards grazing hits, corners, the ends of the bar, the
throat's edges, particles at rest or riding the bar and bars at their turning points;
every kernel of each table (its own and the generic one) in a checking build that
tests, after every event, that the particle is inside the table and on its side of the
bar (also anywhere between events), that time does not go back, that nothing is NaN,
and that the energy stays within its round-off bound. Counts go to OUT/stress.json
after every case (run again to continue); each failing member writes a reproducer
that `slowfast direct --replay FILE` reruns to the failing event. Exit status 1 if any
invariant was violated. With --driven, the driven kernels (the wall moved as
prescribed): the wall follows the free springy bar from each drawn state, and the energy
check is the bookkeeping E_p - E_p(0) = work of the wall. With --potential EXPR, every
system's bar moves in U(y) = EXPR instead of its description's potential (any polynomial
well: the general wall, checked against an independent integration of U).
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

from ..api.stress import replay_reproducer, stress, stress_systems
from ..errors import ParameterError
from .common import describe, print_json, registry


def _systems(words: list[str], reg=None) -> tuple[str, ...]:
    """The positional words as system names (a comma separates names too), checked by
    :func:`slowfast.api.stress.stress_systems`; none: every installed system with a table."""
    names = []
    for word in words:
        parts = [w.strip() for w in word.split(",")]
        if not any(parts):
            raise ParameterError(f"system list {word!r} names no system")
        names += [w for w in parts if w]
    return stress_systems(names)


def register(sub) -> None:
    p = sub.add_parser("stress", help="fuzz the direct simulation, every invariant checked",
                       description=describe(__doc__, 1))
    p.add_argument("systems", nargs="*", metavar="SYSTEM",
                   help="systems to fuzz (default: every installed system with a table)")
    p.add_argument("--collisions", type=float, default=1e7,
                   help="bar collisions to reach in all (the last case is finished)")
    p.add_argument("--seed", type=int, default=0, help="campaign seed (>= 0)")
    p.add_argument("--tables", type=int, default=8,
                   help="random tables per system (drawn in turn; they share their "
                        "kernels' checking builds)")
    p.add_argument("--members", type=int, default=16,
                   help="members per case and kernel, each with its own mass and state")
    p.add_argument("--out-dir", default="slowfast-stress", metavar="DIR",
                   help="checkpoint DIR/stress.json and reproducers DIR/reproducers/")
    p.add_argument("--driven", action="store_true",
                   help="fuzz the driven kernels instead (a prescribed harmonic wall)")
    p.add_argument("--potential", default=None, metavar="EXPR",
                   help="fuzz with this slow potential U(y) in place of the description's "
                        "(in y and the system's parameters, e.g. 'k**2*y**4/4' or "
                        "'k*y**2/2 + 100*y**4': the general wall; default: the description's own)")
    p.add_argument("--json", action="store_true", help="print the summary as JSON")
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from ..direct.stress.campaign import markdown_table

    registry()  # a plugin that failed to load is a warning, before any work
    def log(msg):
        if not args.quiet:
            print(f"slowfast stress: {msg}", file=sys.stderr, flush=True)

    def progress(s):
        log(f"case {s['cases_done']}: {s['bar_collisions']:.3e} of {args.collisions:.3e} bar "
            f"collisions, {s['violations']} violations, {s['wall_s']:.0f} s")

    systems = _systems(args.systems) if args.systems else None
    summary = stress(systems, collisions=args.collisions, seed=args.seed, tables=args.tables,
                     members=args.members, out_dir=args.out_dir, driven=args.driven,
                     potential=args.potential, progress=progress, log=log)
    out = Path(args.out_dir)
    if args.json:
        print_json(summary)
    else:
        print(f"slowfast stress: {', '.join(summary['config']['systems'])}, seed {args.seed}: "
              f"{summary['bar_collisions']:.3e} bar collisions, {summary['events']:.3e} "
              f"boundary events, {summary['violations']} violations "
              f"({summary['wall_s']:.0f} s; {out / 'stress.json'})")
        print(markdown_table(summary), end="")
        for path in summary["reproducers"]:
            print(f"  reproducer: {path}  (slowfast direct --replay {path})")
    return 1 if summary["violations"] else 0


class ReplayAction(argparse.Action):
    """``slowfast direct --replay FILE``: rerun a stress reproducer to its failing event.

    Runs while the command line is read (like ``--version``), so the file replaces the
    system and every other option. Exit status 1 if the violation happens again, 0 if
    not, 2 for a file that is not a reproducer.
    """

    def __call__(self, parser, namespace, values, option_string=None):
        from ..errors import SlowfastError

        try:
            code = replay_file(values)
        except SlowfastError as exc:
            print(f"slowfast direct: error: {exc}", file=sys.stderr)
            parser.exit(2)
        except KeyboardInterrupt:
            print("slowfast direct: interrupted", file=sys.stderr)
            parser.exit(130)
        parser.exit(code)


def replay_file(path: str) -> int:
    from ..arguments import cli_flag, named_as
    from ..direct.stress.records import MEANING

    with named_as(cli_flag):  # read while parsing, before the command names its flags
        found = replay_reproducer(path)
    rep, res, again = found.reproducer, found.result, found.reproduced
    v = rep["violation"]
    print(f"reproducer {path}: {rep['system']} {rep['params']}")
    print(f"  kernel {rep['kernel']} (ran {res.kernel}), m = {rep['m']:.6g}, "
          f"state {rep.get('kind', '?')} {rep['state']}")
    print(f"  recorded: {v.get('kind')} at event {rep['event_index']} "
          f"(value {v.get('value')}): {MEANING.get(v.get('kind'), '')}")
    if res.trace:
        print("  the last events (counters after each):")
        print("    event            t                  x                   y              "
              "v_y              y_b              v_b   what")
        prev = None
        for row in res.trace:
            what = "" if prev is None else "+".join(
                f for f in ("bar", "wall", "arc", "disk", "gap", "stick") if row[f] != prev[f])
            print(f"    {int(row['event']):>6} {row['t']:.17g} {row['x']:.17g} {row['y']:.17g} "
                  f"{row['vy']:.10g} {row['y_b']:.17g} {row['v_b']:.10g} {what}"
                  f"{' stuck' if row['stuck'] else ''}")
            prev = row
    found = res.checks["first_kind"]
    if found:
        print(f"  replayed: {found} at event {int(res.checks['first_event'])} (value "
              f"{res.checks['first_value']}): {'reproduced' if again else 'a different failure'}")
        return 1
    print(f"  replayed to the member's end (event {int(res.checks['events'])}): no violation "
          "(fixed)")
    return 0
