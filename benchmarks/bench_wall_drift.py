"""Energy drift of the general slow wall over long runs: one number per potential.

Run: ``PYTHONPATH=.:plugins python benchmarks/bench_wall_drift.py [--t-max T] [--json]``.
The ROB with its bar in an anharmonic potential (``k^2 y^4/4``, the harmonic ROB's reach at
E = 1, and ``k y^2/2 + 100 y^4``) runs on the generic kernel's general wall at m = 1e-7,
E_b(0) = 0.5 E, two members on one thread; the default ``--t-max 18000`` makes about 1e7
bar collisions per member (the wall's Taylor series re-expanded many times per flight).
Printed per potential: bar collisions per member, the largest relative energy error of any
sample (``max_energy_drift``), each member's final error, and the CPU time.
"""

from __future__ import annotations

import argparse
import json
import time

import numba
import numpy as np
from bench_direct import described_table

POTENTIALS = {"k^2 y^4/4": "81**2 * y**4 / 4", "k y^2/2 + 100 y^4": "81 * y**2 / 2 + 100 * y**4"}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--t-max", type=float, default=18000.0)
    ap.add_argument("--members", type=int, default=2)
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    import sympy as sp

    from slowfast.direct import run_ensemble
    from slowfast.spec import y

    numba.set_num_threads(1)
    out = {}
    for label, text in POTENTIALS.items():
        tab = described_table("rob", sp.sympify(text, locals={"y": y}))
        run_ensemble(tab, 1e-7, 1.0, 0.5, 1, 1e-3, 2, np.random.default_rng(0),
                     kernel="generic")  # compile
        c0 = time.process_time()
        s = run_ensemble(tab, 1e-7, 1.0, 0.5, args.members, args.t_max,
                         int(args.t_max / 10) + 1, np.random.default_rng(7), kernel="generic")
        out[label] = {
            "bar_collisions_per_member": s.counters["bar_collisions"] / args.members,
            "max_energy_drift": float(np.abs(s.diagnostics["max_energy_drift"]).max()),
            "final_energy_drift": [float(x) for x in s.diagnostics["energy_drift"]],
            "cpu_s": time.process_time() - c0}
    if args.json:
        print(json.dumps(out))
        return
    for label, r in out.items():
        print(f"U = {label:18s} {r['bar_collisions_per_member']:.3g} bar collisions/member  "
              f"max |drift| {r['max_energy_drift']:.2g}  final "
              f"{', '.join(f'{x:.2g}' for x in r['final_energy_drift'])}  "
              f"cpu {r['cpu_s']:.1f} s")


if __name__ == "__main__":
    main()
