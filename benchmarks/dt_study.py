"""Does the model's RK4 step move the rates?  (A measurement script, not a test.)

For each ``steps_per_period`` in ``--spp`` (the step is ``bar period / spp``) this runs
the same seeds (so each run starts from the same members) and prints the rate per run,
mean +- standard error, and the paired difference to the reference step ``--ref``.
Use: ``python benchmarks/dt_study.py mushroom --members 2000 --json out.json``.
"""

from __future__ import annotations

import argparse
import json
import time

import numpy as np

from slowfast.model import Conventions, model_for, run_ensemble


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("system")
    ap.add_argument("--spp", default="16,24,40,80")
    ap.add_argument("--ref", type=int, default=40)
    ap.add_argument("--members", type=int, default=2000)
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--t-max", type=float, default=None)
    ap.add_argument("--ensembles", default="0.9,0.1")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    model = model_for(a.system)
    until_fit = a.t_max is None
    t_max = a.t_max or 30000.0
    out = []
    for f in (float(x) for x in a.ensembles.split(",")):
        rates = {}
        for spp in (int(x) for x in a.spp.split(",")):
            t0 = time.perf_counter()
            rs = run_ensemble(model, f, a.members, a.runs, t_max, seed=a.seed,
                              conventions=Conventions(steps_per_period=spp), until_fit=until_fit)
            rates[spp] = np.asarray(rs.rates, float)
            r = rates[spp]
            se = r.std(ddof=1) / np.sqrt(len(r))
            print(f"{a.system} {f}E spp {spp:3d}: {r.mean():.5g} +- {se:.2g} (se)  "
                  f"{time.perf_counter() - t0:.0f} s", flush=True)
            out.append({"system": a.system, "ensemble": f, "steps_per_period": spp,
                        "rates": r.tolist(), "wall_s": time.perf_counter() - t0})
        ref = rates.get(a.ref)
        if ref is not None:
            for spp, r in rates.items():
                d = r - ref
                print(f"  spp {spp:3d} - {a.ref}: {d.mean():+.3g} +- "
                      f"{d.std(ddof=1) / np.sqrt(len(d)):.2g} (paired, se)  "
                      f"= {d.mean() / ref.mean():+.2%} of the rate", flush=True)
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(out, fh, indent=1)


if __name__ == "__main__":
    main()
