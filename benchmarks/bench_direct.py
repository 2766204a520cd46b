"""Direct simulation speed: events per second per core, m-scaling, plain-Python loop.

Run: ``PYTHONPATH=.:plugins python benchmarks/bench_direct.py`` (one thread; the
figures are per core: process CPU time, which stays honest on a shared machine
where wall time does not; wall time is printed too). Bar collisions and the other
boundary events (walls, arcs, throat) are counted separately. Every table runs
twice: with the generic kernel and with its specialised one (``slowfast_rob.kernel``
for the ROB, ``slowfast_stadium.kernel``'s stem-and-cap kernel for the stadium and
the mushroom).
The cost of a run of fixed length grows like ``m^-1/2`` (the particle's speed),
which the m sweep shows.

``--full-rob [FRACTION]`` instead times the ROB m = 1e-7 table of SPEC 7 (both
ensembles E_b(0) = 0.9 E and 0.1 E, 10 runs x 6000 members, t = 60, 601 samples)
on ``--threads`` threads (default 2); with ``FRACTION < 1`` it runs that fraction
of the members and prints the extrapolation, marked as such.
"""

from __future__ import annotations

import argparse
import math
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


def measure(table, m, members, t_max, seed=1, kernel=None):
    """``(cpu_s, wall_s, bar collisions, other boundary events, max |drift|)``."""
    kw = {"kernel": kernel} if kernel else {}
    run_ensemble(table, m, 1.0, 0.9, 1, 1e-3, 2, np.random.default_rng(0), **kw)  # compile
    w0, c0 = time.perf_counter(), time.process_time()
    s = run_ensemble(table, m, 1.0, 0.9, members, t_max, 11, np.random.default_rng(seed), **kw)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    c = s.counters
    other = c["wall_events"] + c["arc_events"] + c["gap_events"]
    drift = float(np.abs(s.diagnostics["max_energy_drift"]).max())
    return cpu, wall, c["bar_collisions"], other, drift


@numba.njit(fastmath={"contract"})
def _disk_chain(n, x, y, vx, vy):
    """``n`` specular bounces in the unit disk: the least work one arc event can cost."""
    a = vx * vx + vy * vy
    ia = 1.0 / a
    for _ in range(n):
        b = x * vx + y * vy
        c = x * x + y * y - 1.0
        sq = math.sqrt(max(b * b - a * c, 0.0))
        t = (sq - b) * ia if b <= 0.0 else -c / (b + sq)
        x += vx * t
        y += vy * t
        f = 2.0 * (x * vx + y * vy) / (x * x + y * y)
        vx -= f * x
        vy -= f * y
    return x, y


def latency_floor() -> None:
    """Time the bare disk chain: each event needs the last one's result (no overlap)."""
    _disk_chain(10, 0.1, 0.2, 0.3, 0.7)
    n = 20_000_000
    c0 = time.process_time()
    _disk_chain(n, 0.1, 0.2, 0.3, 0.7)
    cpu = time.process_time() - c0
    print(f"== latency floor: bare disk bounce chain (1 sqrt + 1 division per event, no "
          f"branches to mispredict): {cpu / n * 1e9:.1f} ns/event = {n / cpu:.3g} events/s")


def full_rob(fraction: float, threads: int) -> None:
    numba.set_num_threads(threads)
    table = rob({})
    run_ensemble(table, 1e-7, 1.0, 0.9, 2, 1e-3, 2, np.random.default_rng(0))  # compile
    runs, members = 10, 6000
    n = max(1, round(members * fraction)) if fraction < 1 else members
    w0, c0 = time.perf_counter(), time.process_time()
    nb = ne = 0
    for fr in (0.9, 0.1):
        for r in range(runs if fraction >= 1 else 1):
            s = run_ensemble(table, 1e-7, 1.0, fr, n, 60.0, 601, np.random.default_rng(100 + r))
            nb += s.counters["bar_collisions"]
            ne += s.counters["wall_events"]
    wall, cpu = time.perf_counter() - w0, time.process_time() - c0
    done = 2 * n * (runs if fraction >= 1 else 1)
    print(f"== ROB m = 1e-7 table, {threads} threads: {done} members x t = 60 in {wall:.1f} s "
          f"wall ({cpu:.1f} s CPU); {nb:.3g} bar collisions, {ne:.3g} wall events, "
          f"{nb / cpu:.3g} bar/s/core")
    if fraction < 1:
        scale = 2 * runs * members / done
        print(f"   EXTRAPOLATED to the full table (10 runs x 6000 x 2 ensembles, x{scale:.0f}): "
              f"{wall * scale:.0f} s wall, {cpu * scale:.0f} CPU s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full-rob", nargs="?", type=float, const=1.0, default=None,
                    metavar="FRACTION", help="time the ROB m=1e-7 table (or a fraction)")
    ap.add_argument("--threads", type=int, default=2)
    args = ap.parse_args()
    if args.full_rob is not None:
        full_rob(args.full_rob, args.threads)
        return
    numba.set_num_threads(1)
    tables = {"rob": rob({}), "stadium": stadium({}), "mushroom": mushroom({})}
    # (table, kernel, t_max): about 1 s of CPU each, so timer noise stays below 1 %
    runs = [("rob", "generic", 600.0), ("rob", "rob", 3000.0), ("stadium", "generic", 1200.0),
            ("stadium", "stem-cap", 1500.0), ("mushroom", "generic", 1200.0),
            ("mushroom", "stem-cap", 1500.0)]
    print("== events per second per core (m = 1e-7, E_b(0) = 0.9, 8 members, CPU time)")
    for name, kernel, t_max in runs:
        cpu, wall, nb, no, drift = measure(tables[name], 1e-7, 8, t_max, kernel=kernel)
        label = f"{name}/{kernel or 'generic'}"
        print(f"{label:17s} {cpu:6.2f} s CPU ({wall:5.2f} wall)  bar {nb / cpu:9.3g}/s  "
              f"other boundary {no / cpu:9.3g}/s  all {(nb + no) / cpu:9.3g}/s  "
              f"|drift| max {drift:.1e}")
    print("== cost of a run of fixed length (t = 200, 8 members) against m "
          "(time slope fitted for m <= 1e-5, where the fixed cost per call is small)")
    for name, kernel, _ in runs:
        if kernel == "generic" and name != "rob":
            continue
        rows = []
        for m in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7):
            cpu, _, nb, no, _ = measure(tables[name], m, 8, 200.0, kernel=kernel)
            rows.append((m, cpu, nb + no))
        ms = np.array([r[0] for r in rows])
        ev = np.array([r[2] for r in rows], float)
        ts = np.array([r[1] for r in rows])
        slope_ev = np.polyfit(np.log(ms), np.log(ev), 1)[0]
        slope_t = np.polyfit(np.log(ms[2:]), np.log(ts[2:]), 1)[0]
        label = f"{name}/{kernel or 'generic'}"
        print(f"{label:17s} events ~ m^{slope_ev:.3f}, time ~ m^{slope_t:.3f}  " + "  ".join(
            f"m={m:.0e}: {t * 1e3:.1f} ms/{e:.2g} ev" for m, t, e in rows))
    print("== plain Python event loop (tests/direct/naive.py, brute-force bar root), m = 1e-3, "
          "t = 20")
    for name in ("rob", "stadium"):
        table = tables[name]
        st = initial_states(table, 1e-3, 1.0, 0.9, 1, np.random.default_rng(2))
        state = tuple(float(a[0]) for a in st)
        t0 = time.process_time()
        naive.run(table, 1e-3, state, 20.0, h=1e-4)
        dt_py = time.process_time() - t0
        cpu, _, nb, no, _ = measure(table, 1e-3, 1, 20.0, seed=2)
        print(f"{name:9s} python {dt_py:.3f} s vs compiled {cpu * 1e3:.3f} ms for {nb + no} "
              f"events ({dt_py / cpu:.0f}x)")
    latency_floor()
    print(f"(threads: {numba.get_num_threads()}; expected slope -0.5 = m^-1/2)")


if __name__ == "__main__":
    main()
