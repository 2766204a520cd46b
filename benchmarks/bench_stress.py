"""The cost of the fuzzer's checking build against the production kernels.

Run: ``python benchmarks/bench_stress.py [--m 1e-7] [--members 8] [--seconds 1]`` (one
thread; process CPU time). For every installed table and each of its kernels (its own
and the generic one), the same members (the ensembles' E_b(0) = 0.9 E draw) run to the same
time with the production kernel (``simulate``, all members in one call) and with the
checking build (:func:`slowfast.direct.stress.runner.checked_member`, one member per
call, every invariant checked after every event). Both builds are compiled (or loaded
from the cache) before the timed runs; each row is timed ``--repeats`` times, medians
printed. The boundary events of both runs must agree in number (the checking build
runs the production hooks; only round-off in the samples could differ).
"""

from __future__ import annotations

import argparse
import json
import statistics
import time

import numba
import numpy as np


def rows(registry):
    from slowfast.direct.stress.campaign import fuzzable, kernels_for

    for name in fuzzable(registry):
        s = registry.get(name)
        p = s.resolve({})
        from slowfast.direct.engine import system_table

        table = system_table(s, p)
        for kernel in kernels_for(table):
            yield name, kernel, table, s.total_energy(p)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--m", type=float, default=1e-7)
    ap.add_argument("--members", type=int, default=8)
    ap.add_argument("--seconds", type=float, default=1.0, help="production CPU time per row")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)
    numba.set_num_threads(1)
    from slowfast.direct.engine import initial_states, simulate
    from slowfast.direct.stress.runner import checked_member
    from slowfast.plugins import load

    out = []
    for name, kernel, table, E in rows(load()):
        st = initial_states(table, a.m, E, 0.9, a.members, np.random.default_rng(1))
        packed = table.pack()
        # warm both builds, and size the run to about --seconds of production CPU time
        simulate(table, a.m, E, *st, np.array([0.0, 1e-3]), kernel=kernel)
        for i in range(a.members):
            checked_member(packed, kernel, a.m, [x[i] for x in st], 1e-3, 1e12)
        t0 = time.process_time()
        simulate(table, a.m, E, *st, np.array([0.0, 1.0]), kernel=kernel)
        T = max(1.0, a.seconds / max(time.process_time() - t0, 1e-4))
        prod, chk = [], []
        for _ in range(a.repeats):
            t0 = time.process_time()
            s = simulate(table, a.m, E, *st, np.array([0.0, T]), kernel=kernel)
            prod.append(time.process_time() - t0)
            t0 = time.process_time()
            res = [checked_member(packed, kernel, a.m, [x[i] for x in st], T, 1e12)
                   for i in range(a.members)]
            chk.append(time.process_time() - t0)
        c = s.counters
        ev = (c["bar_collisions"] + c["wall_events"] + c["arc_events"]
              + c.get("disk_events", 0) + c["gap_events"])
        ev_chk = sum(r.events for r in res)
        viol = sum(r.n_violations for r in res)
        tp, tc = statistics.median(prod), statistics.median(chk)
        row = {"table": name, "kernel": kernel, "m": a.m, "T": T, "events": ev,
               "events_checked": ev_chk, "violations": viol,
               "production_events_per_s": ev / tp, "checked_events_per_s": ev_chk / tc,
               "cost": (tc / ev_chk) / (tp / ev)}
        out.append(row)
        if not a.json:
            print(f"{name:9s} {kernel:9s} events {ev:.3e} (checked {ev_chk:.3e}, {viol} "
                  f"violations)  production {ev / tp:.3e}/s  checked {ev_chk / tc:.3e}/s  "
                  f"cost x{row['cost']:.2f}", flush=True)
    if a.json:
        print(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
