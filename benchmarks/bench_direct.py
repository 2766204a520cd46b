"""Direct simulation speed: events per second per core, m-scaling, plain-Python loop.

Run: ``PYTHONPATH=.:plugins python benchmarks/bench_direct.py`` (one thread; the
figures are per core). Bar collisions and the other boundary events (walls, arcs,
throat) are counted separately. The cost of a run of fixed length grows like
``m^-1/2`` (the particle's speed), which the m sweep shows.
"""

from __future__ import annotations

import sys
import time

import numba
import numpy as np
from slowfast_mushroom.table import build_table as mushroom
from slowfast_rob.table import build_table as rob
from slowfast_stadium.table import build_table as stadium

sys.path.insert(0, ".")
from slowfast.direct import initial_states, run_ensemble  # noqa: E402
from tests.direct import naive  # noqa: E402


def measure(table, m, members, t_max, seed=1):
    run_ensemble(table, m, 1.0, 0.9, 1, 1e-3, 2, np.random.default_rng(0))  # compile
    t0 = time.perf_counter()
    s = run_ensemble(table, m, 1.0, 0.9, members, t_max, 11, np.random.default_rng(seed))
    dt = time.perf_counter() - t0
    c = s.counters
    other = c["wall_events"] + c["arc_events"] + c["gap_events"]
    return dt, c["bar_collisions"], other, float(np.abs(s.diagnostics["energy_drift"]).max())


def main() -> None:
    numba.set_num_threads(1)
    tables = {"rob": rob({}), "stadium": stadium({}), "mushroom": mushroom({})}
    print("== events per second per core (m = 1e-7, E_b(0) = 0.9, 8 members)")
    for name, table in tables.items():
        dt, nb, no, drift = measure(table, 1e-7, 8, 150.0)
        print(f"{name:9s} {dt:6.2f} s  bar {nb / dt:9.3g}/s  other boundary {no / dt:9.3g}/s  "
              f"all {(nb + no) / dt:9.3g}/s  |drift| max {drift:.1e}")
    print("== cost of a run of fixed length (t = 20, 4 members) against m")
    for name, table in tables.items():
        rows = []
        for m in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7):
            dt, nb, no, _ = measure(table, m, 4, 20.0)
            rows.append((m, dt, nb + no))
        ms = np.array([r[0] for r in rows])
        ev = np.array([r[2] for r in rows], float)
        ts = np.array([r[1] for r in rows])
        slope_ev = np.polyfit(np.log(ms), np.log(ev), 1)[0]
        slope_t = np.polyfit(np.log(ms[1:]), np.log(ts[1:]), 1)[0]
        print(f"{name:9s} events ~ m^{slope_ev:.3f}, time ~ m^{slope_t:.3f}  " + "  ".join(
            f"m={m:.0e}: {t * 1e3:.1f} ms/{e:.2g} ev" for m, t, e in rows))
    print("== plain Python event loop (tests/direct/naive.py, brute-force bar root), m = 1e-3")
    for name in ("rob", "stadium"):
        table = tables[name]
        st = initial_states(table, 1e-3, 1.0, 0.9, 1, np.random.default_rng(2))
        state = tuple(float(a[0]) for a in st)
        t0 = time.perf_counter()
        naive.run(table, 1e-3, state, 5.0, h=1e-4)
        dt_py = time.perf_counter() - t0
        dt, nb, no, _ = measure(table, 1e-3, 1, 5.0, seed=2)
        print(f"{name:9s} python {dt_py:.3f} s vs compiled {dt * 1e3:.3f} ms for {nb + no} "
              f"events ({dt_py / dt:.0f}x)")
    print(f"(threads: {numba.get_num_threads()}; expected slope -0.5 = m^-1/2)")


if __name__ == "__main__":
    main()
