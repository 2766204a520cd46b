"""Benchmark and measurement script for the model engine (not a test).

Reports member-time-units per second per core and the rates of the paper's
tables, per unit time, for:

* ``rob``: both ensembles, ``--runs`` x ``--members`` (default 10 x 6000) to t = 60;
* ``mushroom``: both ensembles, 10 x 10000, each run until its fit window closes;
* ``stadium``: both ensembles, to ``--t-max`` (the paper's estimator is NaN when the
  threshold is never reached; the OLS slope over the whole window is reported too);
* ``conventions``: ROB rate under each convention change (phase, initial draw,
  fit window, time step);
* ``speed``: the kernel alone, springy and driven (:data:`SPEED_ROWS`), one thread, CPU
  time: member-time-units per CPU-second and the cold compile of each kernel (a fresh
  compile cache per process, the laws compiled first and not counted). With
  ``--baseline DIR`` (a checkout of older code, e.g. a ``git worktree``) the rows run
  alternately in fresh processes with ``PYTHONPATH=DIR:DIR/plugins`` and with this
  tree, ``--repeats`` times, and the medians and new/old ratios are printed (each
  figure the fastest of three runs in its process, a shared machine's least disturbed
  one); each process names the ``slowfast`` it imported, and a checksum of every row's samples
  shows whether the two codes computed the same numbers.

Usage: ``python benchmarks/bench_model.py rob mushroom --json out.json``;
``python benchmarks/bench_model.py speed --baseline /tmp/old --repeats 3``.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numba
import numpy as np

from slowfast.analysis.rates import fit_rate
from slowfast.model import Conventions, model_for, run_ensemble

PAPER = {("rob", 0.9): (0.0296, 0.0026), ("rob", 0.1): (0.0960, 0.0069),
         ("mushroom", 0.9): (0.00089, 0.00002), ("mushroom", 0.1): (0.00170, 0.00007)}


def one(name, fraction, members, runs, t_max, until_fit=False, seed=1, conv=None,
        threshold=1.0, fit_start=0.0, sample_dt=None):
    model = model_for(name)
    t0 = time.perf_counter()
    c0 = time.process_time()
    rs = run_ensemble(model, fraction, members, runs, t_max, seed=seed, conventions=conv,
                      until_fit=until_fit, threshold=threshold, fit_start=fit_start,
                      sample_dt=sample_dt)
    wall = time.perf_counter() - t0
    cpu = time.process_time() - c0
    mtu = rs.attrs["member_time"]
    out = {"system": name, "ensemble": fraction, "members": members, "runs": runs,
           "rates": rs.rates.tolist(), "rate_mean": rs.rate_mean, "rate_std": rs.rate_std,
           "fit_T": rs.fit_T.tolist(), "wall_s": wall, "member_time": mtu,
           "cpu_s": cpu, "mtu_per_s_per_core": mtu / wall / numba.get_num_threads(),
           "mtu_per_cpu_s": mtu / cpu,
           # measured errors of the shared cubic tables the kernel reads (None: closed form)
           "table_max_rel_error": {n: (t.max_rel_error if t is not None else None)
                                   for n, t in zip(model.laws.names, model.laws.tables,
                                                   strict=True)},
           "max_J_drift": rs.attrs["max_J_drift"], "dt": rs.attrs["dt"],
           "conventions": {k: v for k, v in rs.attrs.items() if k.startswith("convention_")},
           "threshold": threshold, "fit_start": fit_start}
    if name == "mushroom":
        bp = model.bar_period
        out["bar_period"] = bp
        out["rate_mean_x_bar_period"] = rs.rate_mean * bp
        out["rate_std_x_bar_period"] = rs.rate_std * bp
    if name == "stadium":
        whole = [fit_rate(rs.t, c, threshold=-math.inf) for c in rs.delta_ke]
        slopes = []
        for c in rs.delta_ke:
            z = np.log(np.abs(c))
            slopes.append(-np.polyfit(rs.t, z, 1)[0])
        out["whole_window_rate"] = slopes
        out["whole_window_rate_mean"] = float(np.mean(slopes))
        out["whole_window_rate_std"] = float(np.std(slopes, ddof=1))
        del whole
    paper = PAPER.get((name, fraction))
    if paper:
        out["paper"] = paper
    print(json.dumps({k: v for k, v in out.items() if k not in ("rates", "fit_T")}), flush=True)
    return out


#: (system, "springy" | "driven", motion, members, t_max, samples): about 1.5 CPU-s each
SPEED_ROWS = [("rob", "springy", None, 2000, 200.0, 400),
              ("mushroom", "springy", None, 2000, 600.0, 400),
              ("rob", "driven", "0.1*sin(9*t)", 5000, 600.0, 400),
              ("mushroom", "driven", "sin(t)", 5000, 1200.0, 400)]


def speed_rows(inner: int = 3) -> list[dict]:
    """Every :data:`SPEED_ROWS` row in this process: cold compile and kernel speed (the
    fastest of ``inner`` runs from the same initial state)."""
    import slowfast
    from slowfast.plugins import registry
    from slowfast.symbolic.numeric import compile_laws

    numba.set_num_threads(1)
    out = []
    for name, regime, text, members, t_max, n_t in SPEED_ROWS:
        system = registry().get(name)
        laws = compile_laws(system, None)
        t_out = np.linspace(0.0, t_max, n_t + 1)
        cpu = math.inf
        c0 = time.process_time()
        if regime == "springy":
            from slowfast.model.engine import Model

            model = Model(system, None, laws)
            model.ensure_compiled()
            compile_s = time.process_time() - c0
            for _ in range(inner):  # the fastest of `inner` runs: the least disturbed
                state = model.initial_state(np.random.default_rng(5), 0.9, members)
                c1 = time.process_time()
                chunk = model.advance(state, t_out)
                cpu = min(cpu, time.process_time() - c1)
            arrays = [chunk.samples.y, chunk.samples.v, chunk.samples.E_p, chunk.components]
            counters = chunk.samples.counters
        else:
            from slowfast.driven.engine import DrivenModel
            from slowfast.driven.motion import motion

            model = DrivenModel(system, motion(text), laws.params, None, laws)
            model.ensure_compiled()
            compile_s = time.process_time() - c0
            for _ in range(inner):
                state = model.initial_state(np.random.default_rng(5), members)
                c1 = time.process_time()
                chunk = model.advance(state, t_out)
                cpu = min(cpu, time.process_time() - c1)
            arrays = [chunk.log_energy, chunk.components]
            counters = chunk.counters
        digest = hashlib.sha256()
        # the samples and counters, not the state arrays (their column layout may change)
        for a in arrays:
            digest.update(np.ascontiguousarray(a).tobytes())
        digest.update(json.dumps(counters, sort_keys=True).encode())
        out.append({"case": f"{name} {regime}", "members": members, "t_max": t_max,
                    "compile_cpu_s": compile_s, "run_cpu_s": cpu,
                    "mtu_per_cpu_s": members * t_max / cpu, "counters": counters,
                    "checksum": digest.hexdigest()[:16], "slowfast": slowfast.__file__})
    return out


def speed_compare(baseline: str | None, repeats: int) -> list[dict]:
    """:func:`speed_rows` in fresh processes, a fresh compile cache each, old and new
    alternating; the medians and the new/old ratios printed."""
    here = Path(__file__).resolve().parents[1]
    sides = [("new", f"{here}:{here / 'plugins'}")]
    if baseline:
        sides.insert(0, ("baseline", f"{baseline}:{Path(baseline) / 'plugins'}"))
    got: dict[str, list[list[dict]]] = {side: [] for side, _ in sides}
    for rep in range(repeats):
        for side, path in sides:
            with tempfile.TemporaryDirectory() as cache:
                env = dict(os.environ, PYTHONPATH=path, SLOWFAST_CACHE_DIR=cache)
                res = subprocess.run([sys.executable, __file__, "speed", "--child"], env=env,
                                     capture_output=True, text=True, check=True)
            rows = json.loads(res.stdout.strip().splitlines()[-1])
            got[side].append(rows)
            print(f"# round {rep + 1} {side}: slowfast from {rows[0]['slowfast']}", flush=True)
    summary = []
    for k, (name, regime, *_rest) in enumerate(SPEED_ROWS):
        row = {"case": f"{name} {regime}"}
        for side, _ in sides:
            reps = [r[k] for r in got[side]]
            row[side] = {q: statistics.median(x[q] for x in reps)
                         for q in ("compile_cpu_s", "run_cpu_s", "mtu_per_cpu_s")}
            row[side]["checksum"] = sorted({x["checksum"] for x in reps})
            row[side]["counters"] = reps[0]["counters"]
        if baseline:
            pairs = [(b[k], n[k]) for b, n in zip(got["baseline"], got["new"], strict=True)]
            speed = [n["mtu_per_cpu_s"] / b["mtu_per_cpu_s"] for b, n in pairs]
            comp = [b["compile_cpu_s"] / n["compile_cpu_s"] for b, n in pairs]
            row["speed_ratio"] = {"median": statistics.median(speed), "low": min(speed),
                                  "high": max(speed)}
            row["compile_ratio"] = {"median": statistics.median(comp), "low": min(comp),
                                    "high": max(comp)}
            row["same_numbers"] = row["baseline"]["checksum"] == row["new"]["checksum"]
        print(json.dumps(row), flush=True)
        summary.append(row)
    return summary


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("which", nargs="+",
                    choices=("rob", "mushroom", "stadium", "conventions", "speed"))
    ap.add_argument("--baseline", default=None, metavar="DIR",
                    help="speed: a checkout of the code to compare with")
    ap.add_argument("--repeats", type=int, default=3, help="speed: alternating rounds")
    ap.add_argument("--child", action="store_true", help=argparse.SUPPRESS)
    ap.add_argument("--members", type=int, default=None)
    ap.add_argument("--runs", type=int, default=10)
    ap.add_argument("--t-max", type=float, default=None)
    ap.add_argument("--json", default=None)
    a = ap.parse_args()
    if a.which == ["speed"]:
        if a.child:
            print(json.dumps(speed_rows()))
            return
        summary = speed_compare(a.baseline, a.repeats)
        if a.json:
            with open(a.json, "w") as fh:
                json.dump(summary, fh, indent=1)
        return
    results = []
    t_all = time.perf_counter()
    for which in a.which:
        t0 = time.perf_counter()
        if which == "rob":
            for f in (0.9, 0.1):
                results.append(one("rob", f, a.members or 6000, a.runs, a.t_max or 60.0))
        elif which == "mushroom":
            for f in (0.9, 0.1):
                results.append(one("mushroom", f, a.members or 10000, a.runs, a.t_max or 30000.0,
                                   until_fit=True))
        elif which == "stadium":
            for f in (0.9, 0.1):
                results.append(one("stadium", f, a.members or 2000, a.runs, a.t_max or 2000.0))
        elif which == "conventions":
            n, r = a.members or 6000, a.runs
            for f in (0.9, 0.1):
                for label, kw in [
                    ("phase random", {"conv": Conventions(phase="random")}),
                    ("phase 0.5 (start in the free stage)", {"conv": Conventions(phase=0.5)}),
                    ("initial equal", {"conv": Conventions(initial="equal")}),
                    ("dt / 2", {"conv": Conventions(steps_per_period=48)}),
                    ("dt x 2", {"conv": Conventions(steps_per_period=12)}),
                    ("threshold 0.5", {"threshold": 0.5}),
                    ("threshold 2", {"threshold": 2.0}),
                    ("fit start 2", {"fit_start": 2.0}),
                    ("sample dt 0.5", {"sample_dt": 0.5}),
                ]:
                    res = one("rob", f, n, r, 60.0, **kw)
                    res["label"] = label
                    results.append(res)
        print(f"# {which}: {time.perf_counter() - t0:.1f} s wall", flush=True)
    print(f"# total {time.perf_counter() - t_all:.1f} s on {numba.get_num_threads()} threads")
    if a.json:
        with open(a.json, "w") as fh:
            json.dump(results, fh, indent=1)


if __name__ == "__main__":
    main()
