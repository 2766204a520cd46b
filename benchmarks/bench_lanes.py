"""Lock-step lanes against the scalar kernels: events per process CPU-second, one thread.

Run: ``PYTHONPATH=.:plugins python benchmarks/bench_lanes.py [--json]``. For the ROB
(``rob`` kernel) the figure is bar collisions, for the mushroom (``stem-cap`` kernel)
all boundary events (bar, walls, arc, throat), per second of process CPU time on one
numba thread, so it stays honest on a shared machine. Every round times the scalar
kernel and its lanes version (``simulate(..., lanes=K)``) from the same initial
states, in alternating order, after a warm-up call that compiles both (compile time is
excluded); the figures are medians over ``--rounds``. The kernels are called as
``simulate`` calls them (``simulate(..., lanes=K)`` runs the same lanes function). The
table says whether both made the same events: over runs this long (some 1e5 events per
member) they need not, in either system, since the scalar hooks compiled in two loops
differ by an ulp here and there and chaos amplifies it; the events are compared on short
windows in ``tests/direct/test_lanes.py``.

The mass ratio is ``--m``, **by default m = 1e-7** (for ``--json`` too), with the
ensemble E_b(0) = 0.9 E, 64 members, lanes K = 8 of 512-bit vectors; the run length is
400 (ROB) and 300 (mushroom) at m = 1e-7, scaled by ``sqrt(m / 1e-7)`` at other masses
so every m has about as many events per run.

``--json`` prints one object ``{"rob": {"scalar": X, "lanes": Y}, "mushroom": {...}}``.
Without it: a block with every round, the ratio, where the lanes' events were done
(the vectorised step, the scalar hooks for a rare event, the driver's scalar loop) and
where the lanes' CPU time went (:func:`breakdown`: the cost of a step round measured
alone, the scalar kernel's cost per event, the scalar hooks' cost per event as the
residual). ``--m 1e-7 1e-6 1e-5 1e-4`` adds a markdown table over the masses.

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
    from slowfast.plugins import registry

    def table(name):
        s = registry().get(name)
        p = s.resolve({})
        try:
            from slowfast.direct.engine import system_table
        except ImportError:  # (a revision from before the walls came from the description)
            return s.table(p)
        return system_table(s, p)

    return {"rob": table("rob"), "mushroom": table("mushroom")}


class _Run:
    """What the benchmark reads of a run: the counters, as ``Samples.counters`` names them."""

    def __init__(self, tally):
        from slowfast.direct.toolkit import COUNTERS

        self.counters = {k: int(tally[f].sum()) for k, f in COUNTERS.items()}


def run_once(table, m, state, t_grid, lanes=None, bits=None):
    """``(cpu seconds, run, lane stats)``: the table's kernel, or its lanes version with
    lane width ``lanes`` and vector width ``bits``, called as ``simulate`` calls it."""
    from slowfast.direct import kernels as kn
    from slowfast.direct import lanes as ln_
    from slowfast.direct.toolkit import Options, new_tally

    kernel = kn.get(table.kernel)
    width = None if lanes is None else ln_.lane_width(kernel, lanes, bits or ln_.DEFAULT_BITS)
    state0 = np.stack([np.asarray(a, float) for a in state], axis=1)
    out = np.empty((3, state0.shape[0], t_grid.size))
    tally = new_tally(state0.shape[0])
    packed = table.pack()
    c0 = time.process_time()
    kn.run_springy(kernel, packed, Options(m, False, 1e15), state0, t_grid, out, tally,
                   lanes=width)
    cpu = time.process_time() - c0
    return cpu, _Run(tally), (ln_.LAST_STATS.copy() if lanes else None)


def count(s, what: str) -> int:
    c = s.counters
    return c["bar_collisions"] if what == "bar" else sum(c[k] for k in BOUNDARY)


def same_events(a, b) -> bool:
    keys = (*BOUNDARY, "sticking_episodes", "aborted_members")
    return all(a.counters[k] == b.counters[k] for k in keys)


def run_length(name: str, m: float, scale: float) -> float:
    """The run length at mass ``m``: ``ROWS``' length at m = 1e-7 times
    ``scale * sqrt(m / 1e-7)`` (events per unit time grow as about m^-1/2, so every m
    gets about as many events per run)."""
    return ROWS[name][0] * scale * (m / 1e-7) ** 0.5


def step_cost(table, m, state, t_grid, K, bits, n=20000) -> float:
    """CPU seconds of one lane step (one round, all ``K`` lanes) of ``table``'s lanes.

    The step is branch-free, so a round costs the same whichever lanes it advances:
    ``n`` rounds of the compiled step alone on a block started with the first ``K``
    members, afresh every 500 rounds (lanes it flags stay as they are until then).
    """
    from slowfast.direct import lanes as ln_
    from slowfast.direct.kernels import lane_parts
    from slowfast.direct.lanes import block as bk
    from slowfast.direct.toolkit import Options, new_tally, run_constants

    hooks, lane_hooks, tab, mod = lane_parts(table.kernel, table.pack())
    loop = ln_.compile_lanes(hooks, lane_hooks, K, mod, bits)
    run = run_constants(Options(m, False, 1e15), tab.k)
    state0 = np.stack([np.asarray(a, float) for a in state], axis=1)[:K]
    B = np.zeros(loop.lanes.NF * K)
    slot = np.full(K, -1, np.int64)
    igs = np.zeros(K, np.int64)
    drift = np.zeros(K)
    tally = new_tally(K)
    for j in range(min(K, state0.shape[0])):
        loop.start(j, j, tab, run, B, slot, igs, drift, state0, t_grid, tally)
        B[bk.F_TG * K + j] = t_grid[1]  # (the driver's first scalar event records t = 0)
    step = loop.lanes.step

    @numba.njit
    def rounds(tab, run, B0, reps, n):
        for _ in range(reps):  # from the started block again every n rounds
            B = B0.copy()
            for _ in range(n):
                step(tab, run, B)

    rounds(tab, run, B, 1, 1)  # compile (excluded)
    best = np.inf
    for _ in range(3):  # least of three (preemption only inflates)
        c0 = time.process_time()
        rounds(tab, run, B, n // 500, 500)
        best = min(best, (time.process_time() - c0) / (n // 500 * 500))
    return best


def compare(names, m, members, scale, rounds, variants, seed=1, quiet=False):
    """Scalar and each lanes ``variant`` (``(K, bits)``) alternately; medians per name."""
    from slowfast.direct import initial_states

    numba.set_num_threads(1)
    tabs = tables()
    res = {}
    for name in names:
        table = tabs[name]
        what = ROWS[name][1]
        state = initial_states(table, m, 1.0, 0.9, members, np.random.default_rng(seed))
        t_grid = np.linspace(0.0, run_length(name, m, scale), 11)
        warm = tuple(a[:1] for a in state)
        for v in [None, *variants]:  # compile (excluded)
            run_once(table, m, warm, np.array([0.0, 1e-3]), *(v or (None, None)))
        rates = {v: [] for v in [None, *variants]}
        cpus = {v: [] for v in [None, *variants]}
        stats = {}
        last = {}
        ref = None
        for r in range(rounds):
            order = [None, *variants] if r % 2 == 0 else [*variants, None]
            for v in order:
                cpu, s, st = run_once(table, m, state, t_grid, *(v or (None, None)))
                rates[v].append(count(s, what) / cpu)
                cpus[v].append(cpu)
                if v is None:
                    ref = s
                else:
                    stats[v] = (st, cpu)
                    last[v] = s
            if not quiet:
                print(f"{name}: round {r + 1}/{rounds} done", file=sys.stderr, flush=True)
        costs = {v: step_cost(table, m, state, t_grid, *v) for v in variants}
        res[name] = {"rates": rates, "cpus": cpus, "stats": stats, "what": what,
                     "costs": costs, "t_max": t_grid[-1],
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


def breakdown(r, v) -> dict:
    """Where the lanes' CPU time went in the last lanes run of result ``r``, variant ``v``.

    ``total = rounds * step + hook events * hook + loop events * loop``: ``step`` is the
    measured cost of one round (:func:`step_cost`), ``loop`` the scalar kernel's cost
    per event (loop iteration) of the same run (the driver's scalar loop is that loop),
    and the hook cost is what remains, per event the scalar hooks did (a lane's event
    that left the step: load, one scalar event, store, and the driver's per-round work).
    Costs in ns; the time shares are of the lanes run's CPU time.
    """
    (rounds, lane, hooks, loop), cpu = r["stats"][v]
    n = lane + hooks + loop
    c_loop = statistics.median(r["cpus"][None]) / n
    c_round = r["costs"][v]
    t_step, t_loop = rounds * c_round, loop * c_loop
    t_hooks = cpu - t_step - t_loop
    return {"step_round": c_round * 1e9, "step_event": t_step / lane * 1e9 if lane else 0.0,
            "hook_event": t_hooks / hooks * 1e9 if hooks else 0.0, "loop_event": c_loop * 1e9,
            "share_step": t_step / cpu, "share_hooks": t_hooks / cpu, "share_loop": t_loop / cpu,
            "events_step": lane / n, "events_hooks": hooks / n, "events_loop": loop / n,
            "busy": lane / (rounds * v[0]) if rounds else 0.0}


def _costs(b, K) -> str:
    return (f"per event: scalar kernel {b['loop_event']:.1f} ns; lanes: a step round "
            f"{b['step_round']:.0f} ns ({b['step_round'] / K:.1f} ns per lane slot, "
            f"{b['step_event']:.1f} ns per event it did), an event in the scalar hooks "
            f"{b['hook_event']:.0f} ns (residual); lanes CPU time in the step "
            f"{b['share_step']:.2f}, scalar hooks {b['share_hooks']:.2f}, scalar loop "
            f"{b['share_loop']:.2f}")


def main_compare(args) -> None:
    from slowfast.direct.lanes import DEFAULT_BITS, DEFAULT_WIDTH

    v = (DEFAULT_WIDTH, DEFAULT_BITS)
    table = []
    for m in args.m:
        res = compare(("rob", "mushroom"), m, args.members, args.scale, args.rounds, [v],
                      quiet=args.json)
        if args.json:
            print(json.dumps({n: {"scalar": statistics.median(r["rates"][None]),
                                  "lanes": statistics.median(r["rates"][v])}
                              for n, r in res.items()}))
            return
        print(f"== scalar kernel vs lanes (K = {v[0]}, {v[1]}-bit vectors): m = {m:g}, "
              f"E_b(0) = 0.9 E, {args.members} members, one thread, process CPU time, "
              f"medians of {args.rounds} alternating rounds (compile excluded)")
        for name, r in res.items():
            sc, ln = (statistics.median(r["rates"][k]) for k in (None, v))
            label = "bar collisions/s" if r["what"] == "bar" else "boundary events/s"
            print(f"{name:9s} t = {r['t_max']:g}, {label}: scalar {sc:.3g}  lanes {ln:.3g}  "
                  f"ratio {ln / sc:.2f}")
            print(f"          scalar rounds {', '.join(f'{x:.3g}' for x in r['rates'][None])}")
            print(f"          lanes  rounds {', '.join(f'{x:.3g}' for x in r['rates'][v])}")
            same = "the same events" if r["same"][v] else (
                f"not the same events (total differs by {r['rel_diff'][v]:.1e} relative: over "
                "a run this long the 1-ulp differences of the scalar hooks compiled in two "
                "loops grow by chaos; equivalence is tested on short windows)")
            print(f"          events {r['events']}; lanes made {same}")
            print(f"          {_occupancy(r['stats'][v][0], v[0])}")
            b = breakdown(r, v)
            print(f"          {_costs(b, v[0])}", flush=True)
            table.append((name, m, r["t_max"], sc, ln, b))
    if len(args.m) > 1:
        print(f"\n| system | m | t | scalar /s | lanes /s | lanes/scalar | events in the step "
              f"/ scalar hooks / scalar loop | lanes busy | ns: scalar event, step round "
              f"(K = {v[0]}), hook event | lanes time in step / hooks / loop |")
        print("|---|---|---|---|---|---|---|---|---|---|")
        for name, m, t, sc, ln, b in table:
            print(f"| {name} | {m:.0e} | {t:.0f} | {sc:.3g} | {ln:.3g} | **{ln / sc:.2f}** | "
                  f"{b['events_step']:.3f} / {b['events_hooks']:.3f} / {b['events_loop']:.3f} | "
                  f"{b['busy']:.2f} | {b['loop_event']:.0f}, {b['step_round']:.0f}, "
                  f"{b['hook_event']:.0f} | {b['share_step']:.2f} / {b['share_hooks']:.2f} / "
                  f"{b['share_loop']:.2f} |")


def main_widths(args) -> None:
    from slowfast.direct.lanes import VECTOR_BITS, WIDTHS

    variants = [(K, b) for K in WIDTHS for b in VECTOR_BITS]
    m = args.m[0]
    res = compare(("rob", "mushroom"), m, args.members, args.scale, args.rounds, variants)
    print(f"== lane and vector widths: m = {m:g}, {args.members} members, one thread, "
          f"CPU time, medians of {args.rounds} alternating rounds (ratio to the scalar kernel)")
    for name, r in res.items():
        sc = statistics.median(r["rates"][None])
        print(f"{name:9s} scalar {sc:.3g}/s")
        for v in variants:
            ln = statistics.median(r["rates"][v])
            print(f"   K = {v[0]:2d}, {v[1]} bits: {ln:.3g}/s  x{ln / sc:.2f}   "
                  f"{_occupancy(r['stats'][v][0], v[0])}")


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
    from slowfast.direct.kernels import lane_parts
    from slowfast.direct.toolkit import Options, run_constants

    table = tables()[name]
    hooks, lane_hooks, tab, mod = lane_parts(table.kernel, table.pack())
    loop = ln_.compile_lanes(hooks, lane_hooks, K, mod, bits)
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
    ap = argparse.ArgumentParser(
        description=__doc__.splitlines()[0].rstrip(".") + " (default: m = 1e-7, E_b(0) = 0.9 E, 64 "
        "members, K = 8 lanes of 512-bit vectors, medians of 5 alternating rounds)",
        epilog="--json and the table without --m measure at m = 1e-7 only (the paper's "
        "smallest ROB mass, where lanes win most); --m 1e-7 1e-6 1e-5 1e-4 gives the table "
        "over m. Set NUMBA_NUM_THREADS=1 on a shared machine; the benchmark uses one thread.")
    ap.add_argument("--json", action="store_true",
                    help='print only {"rob": {"scalar": X, "lanes": Y}, "mushroom": {...}} '
                    "(events per process CPU-second; needs a single --m)")
    ap.add_argument("--rounds", type=int, default=5, help="alternating rounds (medians)")
    ap.add_argument("--members", type=int, default=64, help="members per run")
    ap.add_argument("--m", type=float, nargs="+", default=[1e-7], metavar="M",
                    help="the mass ratio(s); default 1e-7. Several: one block each and a "
                    "markdown table over m")
    ap.add_argument("--scale", type=float, default=1.0,
                    help="scale the run lengths: t = scale * sqrt(m/1e-7) * (400 for the "
                    "ROB, 300 for the mushroom), about the same events at every m")
    ap.add_argument("--widths", action="store_true", help="every lane and vector width")
    ap.add_argument("--asm", action="store_true", help="instruction mix of the lane steps")
    ap.add_argument("--table", type=float, metavar="FRACTION",
                    help="the paper-size mushroom table on FRACTION of its members")
    args = ap.parse_args()
    if args.json and len(args.m) != 1:
        ap.error("--json measures one m: give a single --m")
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
