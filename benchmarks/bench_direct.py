"""Direct simulation speed: events per second per core, old beside new, m-scaling, records.

Run: ``PYTHONPATH=.:plugins python benchmarks/bench_direct.py`` (one thread; the
figures are per core: process CPU time, which stays honest on a shared machine
where wall time does not; wall time is printed too). Bar collisions and the other
boundary events (walls, arcs and disks, throat) are counted separately. Every table
runs twice: with the generic kernel and with its specialised one (``rob`` for the
ROB, ``stem-cap`` for the stadium and the mushroom). The cost of a run of fixed
length grows like ``m^-1/2`` (the particle's speed), which the m sweep shows.

``--baseline REV`` compares kernels across revisions in one run: it exports ``REV``
(``git archive``) to a temporary folder and times the same rows with that tree and
with the current one, alternately, each in a fresh process (``--rounds`` times,
``--repeats`` timed runs per row and process), and prints the medians side by side
with their ratio. Only the public API is used
(``run_ensemble(..., kernel=...)`` and the plugins' tables), so any revision runs.

``--walls`` times the generic kernel on the ROB with each slow wall: the harmonic
spring, the general wall on the same ``U = k y^2/2``, and two anharmonic potentials.

``--records`` times the record layouts the toolkit chose between on the shortest
dependency chain (a disk-bounce chain): loose scalars, named tuples through hook
functions, and a numba record (structured-array element) in memory.

``--full-rob [FRACTION]`` times the ROB m = 1e-7 rows of the paper's table (both ensembles
E_b(0) = 0.9 E and 0.1 E, 10 runs x 6000 members, t = 60, 601 samples) on
``--threads`` threads (default 2); with ``FRACTION < 1`` it runs that fraction of
the members and prints the extrapolation, marked as such.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import statistics
import subprocess
import sys
import tempfile
import time
from collections import namedtuple
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: (table, kernel, t_max at m = 1e-7): about 1 s of CPU each, so timer noise stays below 1 %
ROWS = [("rob", "generic", 600.0), ("rob", "rob", 3000.0), ("stadium", "generic", 1200.0),
        ("stadium", "stem-cap", 1500.0), ("mushroom", "generic", 1200.0),
        ("mushroom", "stem-cap", 1500.0), ("sinai", "generic", 1200.0),
        ("sinai", "box-disk", 1500.0)]
#: ``--versus``: each table's specialised kernel (the example sinai plugin's too)
SPECIALISED = {"rob": "rob", "stadium": "stem-cap", "mushroom": "stem-cap", "sinai": "box-disk"}


def described_table(name: str, potential=None):
    """The paper table ``name`` with its bar in the description's potential (or in
    ``potential``, a sympy expression in ``y``), at the default parameters. (A revision
    from before the walls came from the description builds the plugin's own table.)"""
    import dataclasses

    from slowfast.plugins import registry

    s = registry().get(name)
    if potential is not None:
        s = dataclasses.replace(s, potential=potential)
    p = s.resolve({})
    try:
        from slowfast.direct.engine import system_table
    except ImportError:
        return s.table(p)
    return system_table(s, p)


def tables() -> dict:
    from slowfast.plugins import registry

    names = [n for n in ("rob", "stadium", "mushroom", "sinai") if n in registry().systems]
    return {n: described_table(n) for n in names}


def measure(table, m, members, t_max, seed=1, kernel=None, lanes=None):
    """``(cpu_s, wall_s, bar collisions, other boundary events, max |drift|)``."""
    from slowfast.direct import run_ensemble

    kw = {"kernel": kernel} if kernel else {}
    if lanes:
        kw["lanes"] = lanes
    run_ensemble(table, m, 1.0, 0.9, 1, 1e-3, 2, np.random.default_rng(0), **kw)  # compile
    w0, c0 = time.perf_counter(), time.process_time()
    s = run_ensemble(table, m, 1.0, 0.9, members, t_max, 11, np.random.default_rng(seed), **kw)
    cpu, wall = time.process_time() - c0, time.perf_counter() - w0
    c = s.counters
    other = c["wall_events"] + c["arc_events"] + c.get("disk_events", 0) + c["gap_events"]
    drift = float(np.abs(s.diagnostics["max_energy_drift"]).max())
    return cpu, wall, c["bar_collisions"], other, drift


# ---------------------------------------------------------------------- old beside new
def worker(rows: list[tuple[str, str, float]], scale: float, repeats: int) -> None:
    """One fresh process: time ``rows`` (``repeats`` times each) with whatever slowfast is
    on the path; JSON out."""
    numba.set_num_threads(1)
    tabs = tables()
    res = {}
    for name, kernel, t_max in rows:
        res[f"{name}/{kernel}"] = runs = []
        for _ in range(repeats):
            cpu, wall, nb, no, drift = measure(tabs[name], 1e-7, 8, t_max * scale,
                                               kernel=kernel)
            runs.append({"cpu": cpu, "wall": wall, "bar": nb, "other": no, "drift": drift})
    print(json.dumps(res))


def _run_worker(tree: Path, rows: str, scale: float, repeats: int) -> dict:
    env = dict(os.environ)
    env["PYTHONPATH"] = os.pathsep.join(
        str(p) for p in (tree, tree / "plugins", tree / "examples" / "slowfast-sinai"))
    # outside plugins built for the current tree may not load on an old one
    env["SLOWFAST_PLUGINS"] = "rob,stadium,mushroom,sinai"
    cmd = [sys.executable, str(Path(__file__).resolve()), "--worker", rows, "--scale",
           str(scale), "--repeats", str(repeats)]
    out = subprocess.run(cmd, env=env, capture_output=True, text=True, check=False)
    if out.returncode != 0:
        raise SystemExit(f"worker on {tree} failed:\n{out.stderr[-3000:]}")
    return json.loads(out.stdout.strip().splitlines()[-1])


def baseline(rev: str, rounds: int, rows_arg: str, scale: float, as_json: bool,
             old_tree: str | None = None, repeats: int = 2) -> None:
    """Old (``rev``, or the folder ``old_tree``) and new (this tree) kernels, alternately,
    each in a fresh process."""
    rows = [r for r in ROWS if f"{r[0]}/{r[1]}" in rows_arg.split(",")]
    rows_s = ",".join(f"{n}/{k}" for n, k, _ in rows)
    with tempfile.TemporaryDirectory(prefix="slowfast-baseline-") as tmp:
        if old_tree:
            old = Path(old_tree).resolve()
        else:
            old = Path(tmp)
            arch = subprocess.run(["git", "-C", str(ROOT), "archive", rev],
                                  capture_output=True, check=True).stdout
            subprocess.run(["tar", "-x", "-C", str(old)], input=arch, check=True)
        runs: dict[str, list[dict]] = {"old": [], "new": []}
        for r in range(rounds):
            for label, tree in (("old", old), ("new", ROOT)) if r % 2 == 0 else (
                    ("new", ROOT), ("old", old)):
                runs[label].append(_run_worker(tree, rows_s, scale, repeats))
                print(f"round {r + 1}/{rounds}: {label} done", file=sys.stderr, flush=True)
    table = {}
    for name, kernel, _ in rows:
        key = f"{name}/{kernel}"
        entry = {}
        for label in ("old", "new"):
            one = [r for d in runs[label] for r in d[key]]
            bar = [r["bar"] / r["cpu"] for r in one]
            allev = [(r["bar"] + r["other"]) / r["cpu"] for r in one]
            entry[label] = {"bar_per_s": statistics.median(bar),
                            "events_per_s": statistics.median(allev),
                            "bar_per_s_all": bar, "events_per_s_all": allev}
        entry["ratio_bar"] = entry["new"]["bar_per_s"] / entry["old"]["bar_per_s"]
        entry["ratio_events"] = entry["new"]["events_per_s"] / entry["old"]["events_per_s"]
        table[key] = entry
    if as_json:
        print(json.dumps({"baseline": rev, "rounds": rounds, "repeats": repeats, "rows": table}))
        return
    print(f"== old ({rev}) beside new (this tree): m = 1e-7, E_b(0) = 0.9, 8 members, one "
          f"thread, CPU time; medians of {rounds} fresh processes x {repeats} runs each, "
          "old and new processes alternating")
    print(f"{'table/kernel':18s} {'bar/s old':>10s} {'bar/s new':>10s} {'ratio':>6s}   "
          f"{'events/s old':>12s} {'events/s new':>12s} {'ratio':>6s}")
    for key, e in table.items():
        print(f"{key:18s} {e['old']['bar_per_s']:10.3g} {e['new']['bar_per_s']:10.3g} "
              f"{e['ratio_bar']:6.3f}   {e['old']['events_per_s']:12.3g} "
              f"{e['new']['events_per_s']:12.3g} {e['ratio_events']:6.3f}")


def versus(names: list[str], rounds: int, scale: float, lanes: int | None = None) -> None:
    """Each table's specialised kernel beside the generic one in one process, one thread:
    the two alternate ``rounds`` times (under the same load on a shared host), and the
    ratio of each round's pair of rates is reported (median and range); with ``lanes``,
    the specialised kernel's lanes version (``K = lanes``) too, where it has one."""
    from slowfast.direct import kernels as kn

    numba.set_num_threads(1)
    tabs = tables()
    t_gen = {n: t for n, k, t in ROWS if k == "generic"}
    t_spec = {n: t for n, k, t in ROWS if k != "generic"}
    res = {}
    for name in names:
        if name not in tabs:
            raise SystemExit(f"--versus: unknown table {name!r} (known: {sorted(tabs)})")
        spec = SPECIALISED[name]
        K = lanes if lanes and spec in kn.with_lanes() else None
        pairs, lane_pairs = [], []
        for _ in range(rounds):
            g = measure(tabs[name], 1e-7, 8, t_gen.get(name, 1200.0) * scale, kernel="generic")
            s = measure(tabs[name], 1e-7, 8, t_spec.get(name, 1500.0) * scale, kernel=spec)
            pairs.append(((s[2] + s[3]) / s[0]) / ((g[2] + g[3]) / g[0]))
            if K:
                # 8 members would leave most lanes of a K-wide block empty: 8 K members
                q = measure(tabs[name], 1e-7, 8 * K, t_spec.get(name, 1500.0) * scale / K,
                            kernel=spec, lanes=K)
                lane_pairs.append(((q[2] + q[3]) / q[0]) / ((g[2] + g[3]) / g[0]))
        res[name] = {"kernel": spec, "ratio_events": statistics.median(pairs),
                     "low": min(pairs), "high": max(pairs), "rounds": pairs}
        if lane_pairs:
            res[name]["lanes"] = {"K": K, "ratio_events": statistics.median(lane_pairs),
                                  "low": min(lane_pairs), "high": max(lane_pairs),
                                  "rounds": lane_pairs}
    print(json.dumps(res))


# ---------------------------------------------------------------------- records
_St = namedtuple("_St", "t x y vx vy n_arc n_wall")
_Ev = namedtuple("_Ev", "dt kind")
_REC = np.dtype([("t", "f8"), ("x", "f8"), ("y", "f8"), ("vx", "f8"), ("vy", "f8"),
                 ("n_arc", "i8"), ("n_wall", "i8")])
_fm = numba.njit(fastmath={"contract"}, error_model="numpy")


@_fm
def _chain_scalars(n, x, y, vx, vy, out):
    t = 0.0
    na = 0
    for i in range(n):
        a = vx * vx + vy * vy
        b = x * vx + y * vy
        c = x * x + y * y - 1.0
        sq = math.sqrt(max(b * b - a * c, 0.0))
        dt = (sq - b) / a if b <= 0.0 else -c / (b + sq)
        t += dt
        x += vx * dt
        y += vy * dt
        f = 2.0 * (x * vx + y * vy) / (x * x + y * y)
        vx -= f * x
        vy -= f * y
        na += 1
        out[i & 7] = t
    return x + y + t + na


@_fm
def _next_nt(s):
    a = s.vx * s.vx + s.vy * s.vy
    b = s.x * s.vx + s.y * s.vy
    c = s.x * s.x + s.y * s.y - 1.0
    sq = math.sqrt(max(b * b - a * c, 0.0))
    return _Ev((sq - b) / a if b <= 0.0 else -c / (b + sq), 1)


@_fm
def _apply_nt(s, e):
    t, x, y, vx, vy, na, nw = s
    t += e.dt
    x += vx * e.dt
    y += vy * e.dt
    f = 2.0 * (x * vx + y * vy) / (x * x + y * y)
    vx -= f * x
    vy -= f * y
    if e.kind == 1:
        na += 1
    else:
        nw += 1
    return _St(t, x, y, vx, vy, na, nw)


@_fm
def _chain_namedtuple(n, x, y, vx, vy, out):
    s = _St(0.0, x, y, vx, vy, 0, 0)
    for i in range(n):
        s = _apply_nt(s, _next_nt(s))
        out[i & 7] = s.t
    return s.x + s.y + s.t + s.n_arc


@_fm
def _apply_tally(s, e, tally):
    t, x, y, vx, vy, na, nw = s
    t += e.dt
    x += vx * e.dt
    y += vy * e.dt
    f = 2.0 * (x * vx + y * vy) / (x * x + y * y)
    vx -= f * x
    vy -= f * y
    if e.kind == 1:
        tally.n_arc += 1
    else:
        tally.n_wall += 1
    return _St(t, x, y, vx, vy, na, nw)


@_fm
def _chain_namedtuple_tally(n, x, y, vx, vy, out, buf):
    s = _St(0.0, x, y, vx, vy, 0, 0)
    tally = buf[0]
    for i in range(n):
        s = _apply_tally(s, _next_nt(s), tally)
        out[i & 7] = s.t
    return s.x + s.y + s.t + tally.n_arc


@_fm
def _next_rec(s):
    a = s.vx * s.vx + s.vy * s.vy
    b = s.x * s.vx + s.y * s.vy
    c = s.x * s.x + s.y * s.y - 1.0
    sq = math.sqrt(max(b * b - a * c, 0.0))
    return (sq - b) / a if b <= 0.0 else -c / (b + sq)


@_fm
def _apply_rec(s, dt):
    s.t += dt
    s.x += s.vx * dt
    s.y += s.vy * dt
    f = 2.0 * (s.x * s.vx + s.y * s.vy) / (s.x * s.x + s.y * s.y)
    s.vx -= f * s.x
    s.vy -= f * s.y
    s.n_arc += 1


@_fm
def _chain_record(n, x, y, vx, vy, out, buf):
    s = buf[0]
    s.t = 0.0
    s.x = x
    s.y = y
    s.vx = vx
    s.vy = vy
    s.n_arc = 0
    for i in range(n):
        _apply_rec(s, _next_rec(s))
        out[i & 7] = s.t
    return s.x + s.y + s.t + s.n_arc


def records(rounds: int) -> None:
    """ns per event of one disk-bounce chain with its state in each layout (same arithmetic)."""
    n = 20_000_000
    out = np.zeros(8)
    buf = np.zeros(1, _REC)
    fns = {
        "scalars": lambda k: _chain_scalars(k, .1, .2, .3, .7, out),
        "named tuple (hooks)": lambda k: _chain_namedtuple(k, .1, .2, .3, .7, out),
        "named tuple + tally record": lambda k: _chain_namedtuple_tally(k, .1, .2, .3, .7, out,
                                                                        buf),
        "record in memory": lambda k: _chain_record(k, .1, .2, .3, .7, out, buf),
    }
    for f in fns.values():
        f(10)
    res = {k: [] for k in fns}
    for _ in range(rounds):
        for k, f in fns.items():
            c0 = time.process_time()
            f(n)
            res[k].append((time.process_time() - c0) / n * 1e9)
    print(f"== records: one disk-bounce chain, state in each layout, medians of {rounds} "
          "(ns per event, CPU time)")
    for k, v in res.items():
        print(f"{k:28s} {statistics.median(v):6.2f} ns   ({', '.join(f'{x:.2f}' for x in v)})")


# ---------------------------------------------------------------------- the rest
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
    from slowfast.direct import run_ensemble

    numba.set_num_threads(threads)
    table = tables()["rob"]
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


def overview() -> None:
    sys.path.insert(0, str(ROOT))
    from slowfast.direct import initial_states
    from tests.direct import naive

    numba.set_num_threads(1)
    tabs = tables()
    print("== events per second per core (m = 1e-7, E_b(0) = 0.9, 8 members, CPU time)")
    for name, kernel, t_max in ROWS:
        cpu, wall, nb, no, drift = measure(tabs[name], 1e-7, 8, t_max, kernel=kernel)
        label = f"{name}/{kernel}"
        print(f"{label:17s} {cpu:6.2f} s CPU ({wall:5.2f} wall)  bar {nb / cpu:9.3g}/s  "
              f"other boundary {no / cpu:9.3g}/s  all {(nb + no) / cpu:9.3g}/s  "
              f"|drift| max {drift:.1e}")
    print("== cost of a run of fixed length (t = 200, 8 members) against m "
          "(time slope fitted for m <= 1e-5, where the fixed cost per call is small)")
    for name, kernel, _ in ROWS:
        if kernel == "generic" and name != "rob":
            continue
        rows = []
        for m in (1e-3, 1e-4, 1e-5, 1e-6, 1e-7):
            cpu, _, nb, no, _ = measure(tabs[name], m, 8, 200.0, kernel=kernel)
            rows.append((m, cpu, nb + no))
        ms = np.array([r[0] for r in rows])
        ev = np.array([r[2] for r in rows], float)
        ts = np.array([r[1] for r in rows])
        slope_ev = np.polyfit(np.log(ms), np.log(ev), 1)[0]
        slope_t = np.polyfit(np.log(ms[2:]), np.log(ts[2:]), 1)[0]
        label = f"{name}/{kernel}"
        print(f"{label:17s} events ~ m^{slope_ev:.3f}, time ~ m^{slope_t:.3f}  " + "  ".join(
            f"m={m:.0e}: {t * 1e3:.1f} ms/{e:.2g} ev" for m, t, e in rows))
    print("== plain Python event loop (tests/direct/naive.py, brute-force bar root), m = 1e-3, "
          "t = 20")
    for name in ("rob", "stadium"):
        table = tabs[name]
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


def walls(rounds: int, scale: float) -> None:
    """``--walls``: the generic kernel on the ROB with each slow wall, interleaved
    (``rounds`` runs each, medians): the harmonic wall, the general wall on the same
    ``U = k y^2/2``, the quartic ``U = k^2 y^4/4`` and ``k y^2/2 + 100 y^4``."""
    import sympy as sp

    from slowfast.direct.walls import Smooth
    from slowfast.spec import y

    numba.set_num_threads(1)
    k = sp.Symbol("k", real=True)
    harm = described_table("rob")
    rows = {"harmonic wall": harm,
            "general wall, k y^2/2": harm.with_wall(
                Smooth((0.0, 0.0, 0.5 * harm.k), 1.0, "k y**2/2")),
            "general wall, k^2 y^4/4": described_table("rob", k**2 * y**4 / 4),
            "general wall, k y^2/2 + 100 y^4": described_table("rob", k * y**2 / 2 + 100 * y**4)}
    rates: dict[str, list[float]] = {n: [] for n in rows}
    drifts: dict[str, float] = {}
    for _ in range(rounds):
        for name, table in rows.items():
            cpu, _, nb, no, drift = measure(table, 1e-7, 8, 200.0 * scale, kernel="generic")
            rates[name].append(nb / cpu)
            drifts[name] = max(drifts.get(name, 0.0), drift)
    ref = statistics.median(rates["harmonic wall"])
    print(f"== ROB, generic kernel, m = 1e-7, E_b(0) = 0.9, 8 members, {rounds} rounds (CPU)")
    for name, r in rates.items():
        med = statistics.median(r)
        print(f"{name:33s} bar {med:9.3g}/s  {med / ref:5.2f}x the harmonic wall  "
              f"|drift| max {drifts[name]:.1e}")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--full-rob", nargs="?", type=float, const=1.0, default=None,
                    metavar="FRACTION", help="time the ROB m=1e-7 table (or a fraction)")
    ap.add_argument("--threads", type=int, default=2)
    ap.add_argument("--baseline", metavar="REV",
                    help="time the kernels of git revision REV beside this tree's")
    ap.add_argument("--old-tree", metavar="DIR",
                    help="--baseline: use this source folder as the old tree instead of git")
    ap.add_argument("--rounds", type=int, default=3,
                    help="fresh processes per tree for --baseline (default 3)")
    ap.add_argument("--repeats", type=int, default=2,
                    help="--baseline: timed runs per row in each process (default 2)")
    ap.add_argument("--rows", default=",".join(f"{n}/{k}" for n, k, _ in ROWS),
                    help="table/kernel rows for --baseline (comma-separated)")
    ap.add_argument("--scale", type=float, default=1.0,
                    help="scale the run lengths of --baseline rows (default 1: ~1 s CPU each)")
    ap.add_argument("--json", action="store_true", help="--baseline: one JSON object")
    ap.add_argument("--records", action="store_true", help="time the record layouts")
    ap.add_argument("--walls", action="store_true",
                    help="the generic kernel on the ROB with each slow wall")
    ap.add_argument("--versus", metavar="TABLES",
                    help="each table's specialised kernel beside the generic one in one "
                    "process (comma-separated tables, e.g. rob,stadium,mushroom,sinai; "
                    "--rounds pairs, --scale run lengths): the ratio of their events per "
                    "CPU-second as JSON")
    ap.add_argument("--lanes", type=int, metavar="K",
                    help="--versus: the specialised kernels' lanes versions (K lanes) too")
    ap.add_argument("--worker", metavar="ROWS", help=argparse.SUPPRESS)
    args = ap.parse_args()
    if args.worker is not None:
        want = args.worker.split(",")
        worker([r for r in ROWS if f"{r[0]}/{r[1]}" in want], args.scale, args.repeats)
    elif args.baseline:
        baseline(args.baseline, args.rounds, args.rows, args.scale, args.json, args.old_tree,
                 args.repeats)
    elif args.versus:
        versus(args.versus.split(","), args.rounds, args.scale, args.lanes)
    elif args.walls:
        walls(args.rounds, args.scale)
    elif args.records:
        numba.set_num_threads(1)
        records(args.rounds + 2)
    elif args.full_rob is not None:
        full_rob(args.full_rob, args.threads)
    else:
        overview()


if __name__ == "__main__":
    main()
