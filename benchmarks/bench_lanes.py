"""Lock-step lanes against the scalar kernels: events per process CPU-second, one thread.

Run: ``PYTHONPATH=.:plugins python benchmarks/bench_lanes.py [--json]``. For the ROB
(``rob`` kernel) the figure is bar collisions, for the mushroom (``stem-cap`` kernel)
all boundary events (bar, walls, arc, throat), per second of process CPU time on one
numba thread, so it stays honest on a shared machine. Every round times the scalar
kernel and its lanes version (``simulate(..., lanes=K)``) from the same initial
states, in alternating order, after a warm-up call that compiles both (compile time is
excluded); the figures are medians over ``--rounds``. The kernels are called as
``simulate`` calls them (``simulate(..., lanes=K)`` runs the same lanes function). The
table says whether both made the same events (the ROB's do, bit for bit; over runs this
long the mushroom's chaos amplifies round-off, see ``tests/direct/test_lanes.py``).

``--json`` prints one object ``{"rob": {"scalar": X, "lanes": Y}, "mushroom": {...}}``.
Without it: a table with every round, the ratio, and where the lanes' events were done
(the vectorised step, the scalar hooks for a rare event, the scalar tail of a chunk).

``--widths`` times every lane width ``K`` and vector width (256/512 bits) beside the
scalar kernel (the measurement behind the defaults). ``--asm`` prints the instruction
mix of the compiled lane steps (the vectorisation evidence; it compiles them afresh,
with ``SLOWFAST_CACHE=0``, since numba cannot show code loaded from its cache). ``--table FRACTION``
times the mushroom m -> 0 table of the paper (both ensembles, the seven masses of
``slowfast_mushroom.experiments``, t = 3000, its sample grid) on a FRACTION of its
10 x 10000 members per mass and ensemble, scalar and lanes alternately per cell, and
prints the extrapolation to the full table, marked as such.
"""

from __future__ import annotations

import argparse
import json
import os
import re
import statistics
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numba
import numpy as np

ROOT = Path(__file__).resolve().parents[1]
#: name -> (t_max at m = 1e-7 for about 0.5 s of scalar CPU with 64 members, what counts)
ROWS = {"rob": (400.0, "bar"), "mushroom": (300.0, "all")}
BOUNDARY = ("bar_collisions", "wall_events", "arc_events", "gap_events")


def tables() -> dict:
    from slowfast_mushroom.table import build_table as mushroom
    from slowfast_rob.table import build_table as rob

    return {"rob": rob({}), "mushroom": mushroom({})}


class _Run:
    """What the benchmark reads of a run: the counters, as ``Samples.counters`` names them."""

    def __init__(self, tally):
        from slowfast.direct.toolkit import COUNTERS

        self.counters = {k: int(tally[f].sum()) for k, f in COUNTERS.items()}


def run_once(table, m, state, t_grid, lanes=None, bits=None):
    """``(cpu seconds, run, lane stats)``: the table's kernel, or its lanes version with
    lane width ``lanes`` and vector width ``bits``, called as ``simulate`` calls it."""
    from slowfast.direct import lanes as ln_
    from slowfast.direct.engine import get_kernel
    from slowfast.direct.toolkit import Options, new_tally

    fn = get_kernel(table.kernel) if lanes is None else ln_.lanes_kernel(table.kernel, lanes,
                                                                       bits)
    state0 = np.stack([np.asarray(a, float) for a in state], axis=1)
    out = np.empty((3, state0.shape[0], t_grid.size))
    tally = new_tally(state0.shape[0])
    packed = table.pack()
    c0 = time.process_time()
    fn(packed, Options(m, False, 1e15), state0, t_grid, out, tally)
    cpu = time.process_time() - c0
    return cpu, _Run(tally), (ln_.LAST_STATS.copy() if lanes else None)


def count(s, what: str) -> int:
    c = s.counters
    return c["bar_collisions"] if what == "bar" else sum(c[k] for k in BOUNDARY)


def same_events(a, b) -> bool:
    keys = (*BOUNDARY, "sticking_episodes", "aborted_members")
    return all(a.counters[k] == b.counters[k] for k in keys)


def compare(names, m, members, scale, rounds, variants, seed=1, quiet=False):
    """Scalar and each lanes ``variant`` (``(K, bits)``) alternately; medians per name."""
    from slowfast.direct import initial_states

    numba.set_num_threads(1)
    tabs = tables()
    res = {}
    for name in names:
        table = tabs[name]
        t_max, what = ROWS[name]
        state = initial_states(table, m, 1.0, 0.9, members, np.random.default_rng(seed))
        t_grid = np.linspace(0.0, t_max * scale, 11)
        warm = tuple(a[:1] for a in state)
        for v in [None, *variants]:  # compile (excluded)
            run_once(table, m, warm, np.array([0.0, 1e-3]), *(v or (None, None)))
        rates = {v: [] for v in [None, *variants]}
        stats = {}
        last = {}
        ref = None
        for r in range(rounds):
            order = [None, *variants] if r % 2 == 0 else [*variants, None]
            for v in order:
                cpu, s, st = run_once(table, m, state, t_grid, *(v or (None, None)))
                rates[v].append(count(s, what) / cpu)
                if v is None:
                    ref = s
                else:
                    stats[v] = st
                    last[v] = s
            if not quiet:
                print(f"{name}: round {r + 1}/{rounds} done", file=sys.stderr, flush=True)
        res[name] = {"rates": rates, "stats": stats, "what": what,
                     "events": {k: ref.counters[k] for k in BOUNDARY},
                     "same": {v: same_events(ref, b) for v, b in last.items()},
                     "rel_diff": {v: abs(count(b, "all") / count(ref, "all") - 1.0)
                                  for v, b in last.items()}}
    return res


def _occupancy(st, K):
    """Where the events were done: the vectorised step, the scalar hooks one event at a
    time (a lane's rare event), the driver's scalar loop (where it timed the lanes
    slower, and the chunks' last members); and the lanes' occupancy in the step."""
    rounds, lane, scalar, loop = st
    total = lane + scalar + loop
    busy = lane / (rounds * K) if rounds else 0.0
    return (f"step {lane / total:.3f}, scalar hooks {scalar / total:.4f}, scalar loop "
            f"{loop / total:.4f} of events; lanes busy in {busy:.3f} of the step's slots")


def main_compare(args) -> None:
    from slowfast.direct.lanes import DEFAULT_BITS, DEFAULT_WIDTH

    v = (DEFAULT_WIDTH, DEFAULT_BITS)
    res = compare(("rob", "mushroom"), args.m, args.members, args.scale, args.rounds, [v],
                  quiet=args.json)
    if args.json:
        print(json.dumps({n: {"scalar": statistics.median(r["rates"][None]),
                              "lanes": statistics.median(r["rates"][v])}
                          for n, r in res.items()}))
        return
    print(f"== scalar kernel vs lanes (K = {v[0]}, {v[1]}-bit vectors): m = {args.m:g}, "
          f"E_b(0) = 0.9 E, {args.members} members, one thread, process CPU time, "
          f"medians of {args.rounds} alternating rounds (compile excluded)")
    for name, r in res.items():
        sc, ln = (statistics.median(r["rates"][k]) for k in (None, v))
        label = "bar collisions/s" if r["what"] == "bar" else "boundary events/s"
        print(f"{name:9s} {label}: scalar {sc:.3g}  lanes {ln:.3g}  ratio {ln / sc:.2f}")
        print(f"          scalar rounds {', '.join(f'{x:.3g}' for x in r['rates'][None])}")
        print(f"          lanes  rounds {', '.join(f'{x:.3g}' for x in r['rates'][v])}")
        same = "the same events" if r["same"][v] else (
            f"not the same events (total differs by {r['rel_diff'][v]:.1e} relative: over a "
            "run this long the 1-ulp differences of the scalar hooks compiled in two loops "
            "grow by chaos; equivalence is tested on short windows)")
        print(f"          events {r['events']}; lanes made {same}")
        print(f"          {_occupancy(r['stats'][v], v[0])}")


def main_widths(args) -> None:
    from slowfast.direct.lanes import VECTOR_BITS, WIDTHS

    variants = [(K, b) for K in WIDTHS for b in VECTOR_BITS]
    res = compare(("rob", "mushroom"), args.m, args.members, args.scale, args.rounds,
                  variants)
    print(f"== lane and vector widths: m = {args.m:g}, {args.members} members, one thread, "
          f"CPU time, medians of {args.rounds} alternating rounds (ratio to the scalar kernel)")
    for name, r in res.items():
        sc = statistics.median(r["rates"][None])
        print(f"{name:9s} scalar {sc:.3g}/s")
        for v in variants:
            ln = statistics.median(r["rates"][v])
            print(f"   K = {v[0]:2d}, {v[1]} bits: {ln:.3g}/s  x{ln / sc:.2f}   "
                  f"{_occupancy(r['stats'][v], v[0])}")


# ---------------------------------------------------------------------- the evidence
_FP = re.compile(r"^v(add|sub|mul|div|sqrt|min|max|fn?m(add|sub)\d{3})(p|s)d$")


def instruction_mix(asm: str) -> tuple[int, Counter]:
    """``(instructions, Counter of (mnemonic, register class))`` of the first function."""
    body, on = [], False
    for line in asm.splitlines():
        if not on and re.match(r"^_ZN\S*:\s*$", line):
            on = True
            continue
        if on and line.startswith(".Lfunc_end"):
            break
        if on:
            body.append(line.strip())
    ops: Counter = Counter()
    for s in body:
        if not s or s.startswith((".", "#")) or s.endswith(":"):
            continue
        op = s.split()[0]
        reg = next((r for r in ("zmm", "ymm", "xmm") if r in s), "")
        ops[(op, reg)] += 1
    return sum(ops.values()), ops


def step_asm(name: str, K: int, bits: int) -> tuple[str, str]:
    """(assembly, LLVM IR) of the compiled lane step of ``name`` (compiled fresh here)."""
    from slowfast.direct import lanes as ln_
    from slowfast.direct.toolkit import Options, run_constants, table_module

    table = tables()[name]
    packed = table.pack()
    if name == "rob":
        from slowfast_rob.kernel import HOOKS, rob_table

        tab, _ = rob_table(packed)
        loop = ln_.compile_lanes(HOOKS, "slowfast.direct.lanes.rob", K, None, bits)
    else:
        from slowfast_stadium.kernel import HOOKS, stem_cap_table

        tab = stem_cap_table(packed)
        loop = ln_.compile_lanes(HOOKS, "slowfast.direct.lanes.stem_cap", K,
                               table_module(packed), bits)
    step = loop.lanes.step
    run = run_constants(Options(1e-7, False, 1e15), tab.k)
    step(tab, run, np.zeros(loop.lanes.NF * K))
    sig = step.signatures[0]
    return step.inspect_asm(sig), step.inspect_llvm(sig)


def main_asm(args) -> None:
    from slowfast.direct.lanes import DEFAULT_WIDTH

    print("== the compiled lane steps (numba inspect_asm of slowfast.direct.lanes.<kernel>"
          ".step): the loop over the lanes is vectorised; one pass of its body covers 8 lanes "
          "with 512-bit vectors, 4 with 256-bit ones (two passes for K = 8); the few scalar "
          "operations are loop-invariant set-up")
    for name in ("rob", "mushroom"):
        for bits in (512, 256):
            asm, ll = step_asm(name, DEFAULT_WIDTH, bits)
            n, ops = instruction_mix(asm)
            fp = {k: v for k, v in ops.items() if _FP.match(k[0])}
            packed = {r: sum(v for k, v in fp.items() if k[0].endswith("pd") and k[1] == r)
                      for r in ("zmm", "ymm", "xmm")}
            scalar = sum(v for k, v in fp.items() if k[0].endswith("sd"))
            print(f"{name}, K = {DEFAULT_WIDTH}, {bits}-bit: {n} instructions; FP arithmetic "
                  f"packed {packed}, scalar {scalar}; divisions "
                  f"{sum(v for k, v in fp.items() if k[0].startswith('vdiv'))}, square roots "
                  f"{sum(v for k, v in fp.items() if k[0].startswith('vsqrt'))}")
            top = ", ".join(f"{op} {r} {c}" for (op, r), c in
                            sorted(fp.items(), key=lambda kv: -kv[1])[:8])
            print(f"   most frequent FP: {top}")
            if bits == 512:
                vec = [ln.strip() for ln in ll.splitlines() if "<8 x double>" in ln
                       and ("fmul" in ln or "llvm.fma" in ln or "fdiv" in ln)][:4]
                print("   LLVM IR excerpt:")
                for ln in vec:
                    print(f"      {ln[:110]}")


# ---------------------------------------------------------------------- the paper's table
def main_table(args) -> None:
    from slowfast_mushroom.experiments import EXPERIMENT

    from slowfast.direct import initial_states, simulate
    from slowfast.direct import lanes as ln_

    numba.set_num_threads(1)
    table = tables()["mushroom"]
    ex = EXPERIMENT
    t_max = ex.t_max
    t_grid = np.arange(int(t_max / (max(t_max, ex.model_t_max) / 1500)) + 1) * (
        max(t_max, ex.model_t_max) / 1500)
    full = ex.full.members * ex.full.runs
    n = max(1, round(full * args.table))
    scale = full / n
    warm = initial_states(table, 1e-3, 1.0, 0.9, 1, np.random.default_rng(0))
    simulate(table, 1e-3, 1.0, *warm, np.array([0.0, 1e-3]))
    simulate(table, 1e-3, 1.0, *warm, np.array([0.0, 1e-3]), lanes=ln_.DEFAULT_WIDTH)
    print(f"== mushroom m -> 0 table, paper size ({ex.full.runs} x {ex.full.members} members "
          f"per mass and ensemble, t = {t_max:g}, {len(t_grid)} samples): measured on {n} "
          f"members per cell (fraction {n / full:.3g}), one thread, process CPU time; "
          "EXTRAPOLATED to the full table (x%.0f)" % scale, flush=True)
    tot = {"scalar": 0.0, "lanes": 0.0}
    cell = 0
    for m in ex.masses:
        for fr in ex.ensembles:
            st = initial_states(table, m, 1.0, fr, n, np.random.default_rng(7))
            cpu = {}
            cell += 1
            for label in (("scalar", "lanes") if cell % 2 else ("lanes", "scalar")):
                c0 = time.process_time()
                s = simulate(table, m, 1.0, *st, t_grid,
                             **({"lanes": ln_.DEFAULT_WIDTH} if label == "lanes" else {}))
                cpu[label] = time.process_time() - c0
                if label == "lanes":
                    stl = ln_.LAST_STATS.copy()
                ev = count(s, "all")
                tot[label] += cpu[label]
            print(f"m = {m:.0e}, E_b(0) = {fr} E: {ev:.3g} events; scalar {cpu['scalar']:.2f} s "
                  f"({ev / cpu['scalar']:.3g}/s), lanes {cpu['lanes']:.2f} s "
                  f"({ev / cpu['lanes']:.3g}/s, x{cpu['scalar'] / cpu['lanes']:.2f}); "
                  f"{_occupancy(stl, ln_.DEFAULT_WIDTH)}", flush=True)
    for label, c in tot.items():
        print(f"{label}: measured {c:.1f} CPU s; EXTRAPOLATED full table {c * scale:.0f} CPU s "
              f"= {c * scale / 3600:.2f} h on one core, {c * scale / 7200:.2f} h on two "
              "(if the two cores scale perfectly)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--json", action="store_true", help="one JSON object (see docstring)")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--members", type=int, default=64)
    ap.add_argument("--m", type=float, default=1e-7)
    ap.add_argument("--scale", type=float, default=1.0, help="scale the run lengths")
    ap.add_argument("--widths", action="store_true", help="every lane and vector width")
    ap.add_argument("--asm", action="store_true", help="instruction mix of the lane steps")
    ap.add_argument("--table", type=float, metavar="FRACTION",
                    help="the paper-size mushroom table on FRACTION of its members")
    args = ap.parse_args()
    if args.asm and os.environ.get("SLOWFAST_CACHE") != "0":
        # numba cannot show the code of a function loaded from its cache: compile afresh
        env = {**os.environ, "SLOWFAST_CACHE": "0"}
        raise SystemExit(subprocess.run([sys.executable, *sys.argv], env=env).returncode)
    if args.asm:
        main_asm(args)
    elif args.table is not None:
        main_table(args)
    elif args.widths:
        main_widths(args)
    else:
        main_compare(args)


if __name__ == "__main__":
    main()
