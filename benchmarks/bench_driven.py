"""Driven-wall direct simulation speed beside the springy kernels on the same tables.

Run: ``PYTHONPATH=.:plugins python benchmarks/bench_driven.py [--repeats N] [--json]``
(``--scan``: the ROB kernels against the particle's speed, :func:`speed_scan`).
One thread (``numba.set_num_threads(1)``); figures per core from process CPU time,
which stays honest on a shared machine (wall time printed too). Each table runs with

* the springy kernels (``slowfast.direct.run_ensemble``, m = 1e-7, E_b(0) = 0.9 E: a
  particle about 1000 times faster than the bar), generic and specialised;
* the driven kernels (:func:`slowfast.direct.kernels.simulate_driven`, the
  plugin's motion at epsilon = 1e-3: the same speed ratio), generic and specialised
  (``rob:driven`` for the ROB; the stadium and the mushroom run the generic one);
* ``matched``, both kernels of every table: the wall moved as the springy bar moves
  freely with E_b = 0.9 E (``sqrt(1.8/k) sin(sqrt(k) t)``, :func:`matched_motion`) and
  the particle as fast as the springy one (epsilon = the wall's top speed over
  ``sqrt(0.2/m)``), so both regimes have the same bar and particle speeds. In the
  ``driven`` rows the particle is slower (the ROB's at epsilon = 1e-3 with ``A = 0.1``: 1.6
  times), and both kernels' collisions cost more the slower the particle is (``--scan``,
  ``docs/performance.md``).

Bar collisions and all boundary events (bar, walls, arcs, throat) are counted
separately; rows are interleaved ``--repeats`` times and the medians reported (single
runs on the shared 2-core machine scatter by 5-20 %), with each driven row's ratio to
the springy row of the same table and kind (bar collisions and all events per second):
the median, and range, over the rounds of the ratio within a round.
A driven run's energy grows, so its rows use many members over a short time rather than
few over a long one.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import numba
import numpy as np

#: (table, "springy" | "driven", kernel, members, t_max): about 1 s of CPU each
ROWS = [
    ("rob", "springy", "generic", 8, 600.0), ("rob", "springy", "rob", 8, 3000.0),
    ("rob", "driven", "generic", 400, 40.0), ("rob", "driven", "rob", 2000, 40.0),
    ("rob", "matched", "generic", 100, 40.0), ("rob", "matched", "rob", 500, 40.0),
    # the stem-cap kernel is springy only (its driven hooks beat the generic driven kernel by
    # 1.13-1.14x, below the 1.15x a specialised kernel must: benchmarks/results)
    ("stadium", "springy", "generic", 8, 1200.0), ("stadium", "springy", "stem-cap", 8, 1500.0),
    ("stadium", "driven", "generic", 64, 250.0), ("stadium", "matched", "generic", 64, 250.0),
    ("mushroom", "springy", "generic", 8, 1200.0),
    ("mushroom", "springy", "stem-cap", 8, 1500.0),
    ("mushroom", "driven", "generic", 64, 250.0), ("mushroom", "matched", "generic", 64, 250.0),
]
MOTIONS = {"rob": "0.1*sin(9*t)", "stadium": "sin(t)", "mushroom": "sin(t)"}
M_SPRINGY = 1e-7
EPSILON = 1e-3
#: the ROB's ``matched`` motion: the springy bar's free motion at E_b = 0.9 E (k = 81)
A_MATCHED = (2 * 0.9 / 81.0) ** 0.5


def matched_motion(table) -> tuple[str, float]:
    """The ``matched`` rows' motion and epsilon on ``table``: the wall moves as the springy
    bar (mass 1, spring ``table.k``) moves freely with E_b = 0.9 E, ``sqrt(1.8/k) sin(sqrt(k)
    t)``, and the particle is as fast as the springy one at m = M_SPRINGY (E_p = 0.1 E =
    m v^2 / 2), so epsilon = the wall's top speed sqrt(1.8) over sqrt(0.2/m)."""
    k = float(table.k)
    return f"{(1.8 / k) ** 0.5!r}*sin({k ** 0.5!r}*t)", 1.8**0.5 / (0.2 / M_SPRINGY) ** 0.5


def _tables() -> dict:
    from slowfast.api.systems import system

    return {name: system(name).table() for name in MOTIONS}


def springy(table, kernel: str, members: int, t_max: float) -> tuple[float, float, int, int]:
    """``(cpu_s, wall_s, bar collisions, all boundary events)`` of a springy run."""
    from slowfast.direct import run_ensemble

    run_ensemble(table, M_SPRINGY, 1.0, 0.9, 1, 1e-3, 2, np.random.default_rng(0),
                 kernel=kernel)  # compile
    w0, c0 = time.perf_counter(), time.process_time()
    s = run_ensemble(table, M_SPRINGY, 1.0, 0.9, members, t_max, 11,
                     np.random.default_rng(1), kernel=kernel)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    c = s.counters
    return cpu, wall, c["bar_collisions"], (c["bar_collisions"] + c["wall_events"]
                                            + c["arc_events"] + c.get("disk_events", 0)
                                            + c["gap_events"])


def driven(table, name: str, kernel: str, members: int, t_max: float, same_bar: bool = False
           ) -> tuple[float, float, int, int]:
    """The same for a driven run (the plugin's motion, epsilon = :data:`EPSILON`; or, with
    ``same_bar``, the springy bar's motion and particle speed, :func:`matched_motion`)."""
    from slowfast.direct.kernels import simulate_driven
    from slowfast.driven.direct import initial_states
    from slowfast.driven.motion import motion

    text, eps = matched_motion(table) if same_bar else (MOTIONS[name], EPSILON)
    mot = motion(text)
    k = "generic" if kernel == "generic" else None
    st = initial_states(table, mot, eps, 1, np.random.default_rng(0))
    simulate_driven(table, mot, st, np.array([0.0, 1e-3]), kernel=k)  # compile
    st = initial_states(table, mot, eps, members, np.random.default_rng(1))
    t = np.linspace(0.0, t_max, 11)
    w0, c0 = time.perf_counter(), time.process_time()
    _, _, c, diag, used = simulate_driven(table, mot, st, t, kernel=k)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    if kernel != "generic" and used == "generic":
        raise SystemExit(f"{name}: no specialised driven kernel is registered")
    return cpu, wall, c["bar_collisions"], (c["bar_collisions"] + c["wall_events"]
                                            + c["arc_events"] + c.get("disk_events", 0)
                                            + c["gap_events"])


def speed_scan(repeats: int) -> None:
    """``--scan``: the ROB kernels' bar collisions per CPU-second against the particle's
    speed, in matched pairs: springy at m = 1e-5 .. 1e-8 (E_b(0) = 0.9 E) beside the driven
    wall that moves as that springy bar moves freely, with the springy particle's speed
    (``A_MATCHED sin(9 t)``, epsilon = 9 A / sqrt(0.2/m)). Both run many members over
    t = 20 (members in proportion to sqrt(m), about 1e7 bar collisions a row), so the
    driven particles' Fermi growth and the per-member start cost weigh alike; pairs are
    interleaved ``repeats`` times and the medians printed with boundary events and root
    iterations per bar collision."""
    from slowfast.direct import run_ensemble
    from slowfast.direct.kernels import simulate_driven
    from slowfast.driven.direct import initial_states
    from slowfast.driven.motion import motion

    table = _tables()["rob"]
    mot = motion(f"{A_MATCHED!r}*sin(9*t)")
    t_max = 20.0
    t = np.linspace(0.0, t_max, 11)
    run_ensemble(table, 1e-7, 1.0, 0.9, 1, 1e-3, 2, np.random.default_rng(0), kernel="rob")
    simulate_driven(table, mot, initial_states(table, mot, 1e-3, 2, np.random.default_rng(0)),
                    np.array([0.0, 1e-3]))  # compile both
    masses = (1e-5, 1e-6, 1e-7, 1e-8)
    res: dict[tuple, list] = {}
    for _ in range(repeats):
        for m in masses:
            members = max(8, int(750 * (m / 1e-7) ** 0.5))
            c0 = time.process_time()
            s = run_ensemble(table, m, 1.0, 0.9, members, t_max, 11,
                             np.random.default_rng(1), kernel="rob")
            cpu = time.process_time() - c0
            c = s.counters
            res.setdefault(("rob", m), []).append((cpu, c))
            eps = 9.0 * A_MATCHED / (0.2 / m) ** 0.5
            st = initial_states(table, mot, eps, members, np.random.default_rng(1))
            c0 = time.process_time()
            _, _, c, _, _ = simulate_driven(table, mot, st, t)
            cpu = time.process_time() - c0
            res.setdefault(("rob:driven", m), []).append((cpu, c))
    print(f"one thread, process CPU time, medians of {repeats} interleaved pairs; "
          "columns: kernel, springy m (driven: the matched epsilon), bar coll./s, "
          "walls and root iterations per bar collision, driven/springy")
    for m in masses:
        rate = {}
        for kern in ("rob", "rob:driven"):
            runs = res[(kern, m)]
            rate[kern] = statistics.median(c["bar_collisions"] / cpu for cpu, c in runs)
            c = runs[0][1]
            nb = c["bar_collisions"]
            eps = 9.0 * A_MATCHED / (0.2 / m) ** 0.5
            label = f"m {m:7.1e}" if kern == "rob" else f"e {eps:7.1e}"
            ratio = f"{rate[kern] / rate['rob']:8.3f}x" if kern != "rob" else ""
            print(f"{kern:10s} {label} {rate[kern]:10.3g} {c['wall_events'] / nb:6.3f} "
                  f"{c['root_iterations'] / nb:6.3f} {ratio}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--repeats", type=int, default=3, help="interleaved timed runs per row")
    ap.add_argument("--tables", default="rob,stadium,mushroom")
    ap.add_argument("--json", action="store_true")
    ap.add_argument("--motion", action="append", default=[], metavar="TABLE=Y(t)",
                    help="the driven rows' motion of TABLE instead of its default (e.g. "
                    "rob='0.1*sin(9*t)+0.02*sin(27*t)': a wall that is not one harmonic, "
                    "so the ROB's Taylor-cache hooks run instead of its harmonic ones)")
    ap.add_argument("--scan", action="store_true",
                    help="the ROB kernels' speed against the particle's speed instead")
    args = ap.parse_args()
    numba.set_num_threads(1)
    for item in args.motion:
        name, sep, text = item.partition("=")
        if not sep or name not in MOTIONS:
            ap.error(f"--motion must be TABLE=Y(t) with TABLE one of {sorted(MOTIONS)}")
        MOTIONS[name] = text
    if args.scan:
        speed_scan(args.repeats)
        return
    tabs = _tables()
    want = set(args.tables.split(","))
    rows = [r for r in ROWS if r[0] in want]
    runs: dict[tuple, list] = {r: [] for r in rows}
    for _ in range(args.repeats):
        for r in rows:
            name, regime, kernel, members, t_max = r
            fn = springy if regime == "springy" else driven
            a = (tabs[name], kernel, members, t_max) if regime == "springy" else (
                tabs[name], name, kernel, members, t_max, regime == "matched")
            runs[r].append(fn(*a))
    out = []
    for r, res in runs.items():
        name, regime, kernel, members, t_max = r
        cpu = [x[0] for x in res]
        out.append({"table": name, "regime": regime, "kernel": kernel, "members": members,
                    "t_max": t_max, "cpu_s": statistics.median(cpu),
                    "wall_s": statistics.median(x[1] for x in res),
                    "bar_per_s": statistics.median(x[2] / x[0] for x in res),
                    "events_per_s": statistics.median(x[3] / x[0] for x in res),
                    "bar_collisions": res[0][2], "events": res[0][3]})
    # each driven row against the springy row of the same table and kind (generic with
    # generic, the table's specialised kernel with its driven counterpart)
    springy_of = {(o["table"], o["kernel"] == "generic"): o for o in out
                  if o["regime"] == "springy"}
    # the ratio of each round's pair (run one after the other, so under the same load on a
    # shared host: the rates scatter by 10-15 % between rounds, their ratios less), median
    # and range over the rounds
    row_of = {r[:3]: r for r in runs}
    for o in out:
        s = springy_of.get((o["table"], o["kernel"] == "generic"))
        if o["regime"] != "springy" and s is not None:
            mine = runs[row_of[(o["table"], o["regime"], o["kernel"])]]
            ref = runs[row_of[(s["table"], "springy", s["kernel"])]]
            bar = [(x[2] / x[0]) / (y[2] / y[0]) for x, y in zip(mine, ref, strict=True)]
            ev = [(x[3] / x[0]) / (y[3] / y[0]) for x, y in zip(mine, ref, strict=True)]
            o["ratio_bar"] = statistics.median(bar)
            o["ratio_bar_range"] = [min(bar), max(bar)]
            o["ratio_events"] = statistics.median(ev)
    # each specialised row against the generic row of the same table and regime, paired
    # within each round (what decides whether a specialised kernel is worth keeping)
    for o in out:
        if o["kernel"] == "generic":
            continue
        mine = runs[row_of[(o["table"], o["regime"], o["kernel"])]]
        ref = runs[row_of[(o["table"], o["regime"], "generic")]]
        ev = [(x[3] / x[0]) / (y[3] / y[0]) for x, y in zip(mine, ref, strict=True)]
        o["vs_generic_events"] = statistics.median(ev)
        o["vs_generic_events_range"] = [min(ev), max(ev)]
    if args.json:
        json.dump({"rows": out, "repeats": args.repeats, "threads": 1,
                   "m_springy": M_SPRINGY, "epsilon": EPSILON}, sys.stdout, indent=1)
        print()
        return
    print(f"one thread, process CPU time, medians of {args.repeats} interleaved runs; springy "
          f"m = {M_SPRINGY:g}, E_b(0) = 0.9 E; driven epsilon = {EPSILON:g}")
    print(f"{'table':9s} {'regime':8s} {'kernel':9s} {'bar coll./s':>12s} {'events/s':>10s} "
          f"{'cpu s':>6s}  driven/springy: bar (range), events; per-round pairs; "
          "events against the generic kernel's")
    for o in out:
        ratio = (f"{o['ratio_bar']:8.3f}x ({o['ratio_bar_range'][0]:.3f}-"
                 f"{o['ratio_bar_range'][1]:.3f}) {o['ratio_events']:7.3f}x"
                 if "ratio_bar" in o else "")
        print(f"{o['table']:9s} {o['regime']:8s} {o['kernel']:9s} {o['bar_per_s']:12.3g} "
              f"{o['events_per_s']:10.3g} {o['cpu_s']:6.2f} {ratio}"
              + (f"  {o['vs_generic_events']:.3f}x vs generic" if "vs_generic_events" in o
                 else ""))


if __name__ == "__main__":
    main()
