"""The lanes driver: K members per thread in lock-step lanes (a template, compiled per kernel).

Never imported as itself: :func:`slowfast.direct.lanes.compile_lanes` binds ``kernel`` to
a toolkit kernel's scalar hooks, ``lanes`` to its lane hooks and ``width`` to a module
holding the lane width ``K`` and the vector width. The lane hooks module defines::

    NF                          # fields of the block (the driver's N_DRIVER first)
    store(tab, run, mem, P, S, B, j)   # a member's scalar state into lane j
    load(tab, run, B, j) -> (mem, P, S)
    step(tab, run, B)           # one event of every lane it can do; sets F_OK per lane

Each round ``lanes.step`` does the common-case event of every lane it can and flags the
others (``F_OK = 0``); each flagged lane then does one iteration of the toolkit's event
loop (:mod:`slowfast.direct.toolkit.loop`) with the scalar hooks and comes back. So every
member makes the scalar kernel's events in the same order, and a member that ends is
replaced by the next at once.

Where most events leave the lanes (large masses) lanes lose to the scalar loop, so the
driver times both with the CPU's cycle counter: windows of :data:`WINDOW` rounds of
lanes, stretches of :data:`STRETCH` events per lane in a scalar loop. It keeps the cycles
per event of each way's last :data:`KEEP` periods, takes the least (preemption only makes
a period look slower), runs the cheaper way and tries the other every :data:`PROBE`
periods: no tuned threshold. When fewer than half the lanes hold members (the chunk's
last ones), they finish in the scalar loop.

Members are split into one chunk per thread (``numba.prange``); ``stats[c]`` gets the
chunk's ``(rounds, events done by the step, by the scalar hooks for one event, in the
scalar loop)``.
"""

import kernel  # slowfast: bind
import lanes  # slowfast: bind
import numba
import numpy as np
import width  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct.lanes import block as bk
from slowfast.direct.toolkit import numerics as nm
from slowfast.direct.toolkit import wall_harmonic as wh

K = width.K
NF = lanes.NF

_jit = jit(fastmath={"contract"}, error_model="numpy")
_inl = jit(fastmath={"contract"}, error_model="numpy", inline="always")


@_inl
def scalar_event(i, tab, run, mem, P, S, t_grid, ig, nev, maxdrift, out, rec):
    """One iteration of the toolkit's loop for member ``i``: ``(P, S, ig, nev, maxdrift, end)``."""
    n_t = t_grid.shape[0]
    ev, P, S = kernel.next_event(tab, run, mem, P, S, rec)
    ig, maxdrift = wh.record_samples(i, t_grid, ig, P.t + ev.dt, tab, run, mem, P, S, maxdrift,
                                     out, rec, None)
    if ig >= n_t:
        kernel.finish(tab, run, mem, P, S, ev, rec, t_grid[n_t - 1])
        return P, S, ig, nev, maxdrift, True
    nev += 1.0
    if nev > run.max_events:
        rec.abort += 1
        nm.abort_samples(i, ig, out, rec)
        return P, S, ig, nev, maxdrift, True
    P, S = kernel.apply(tab, run, mem, P, S, ev, rec)
    if P.y < rec.min_y:
        rec.min_y = P.y
    return P, S, ig, nev, maxdrift, False


@_jit
def serve_many(j, n, tab, run, B, slot, igs, drift, t_grid, out, tally):
    """Up to ``n`` events of lane ``j``'s member in the scalar loop (its state in registers,
    as in the toolkit's loop): ``(events, ended)``. A lane the step flagged takes ``n = 1``:
    the one place the scalar hooks are compiled into the lanes (a second inlined copy cost
    about a fifth of a lanes build's compile)."""
    i = slot[j]
    rec = tally[i]
    mem, P, S = lanes.load(tab, run, B, j)
    rec.min_y = B[bk.F_MINY * K + j]
    ig = igs[j]
    nev = B[bk.F_NEV * K + j]
    md = drift[j]
    done = 0
    end = False
    while done < n:
        P, S, ig, nev, md, end = scalar_event(i, tab, run, mem, P, S, t_grid, ig, nev, md,
                                              out, rec)
        done += 1
        if end:
            break
    lanes.store(tab, run, mem, P, S, B, j)
    igs[j] = ig
    drift[j] = md
    B[bk.F_NEV * K + j] = nev
    B[bk.F_MINY * K + j] = rec.min_y
    if not end:
        B[bk.F_TG * K + j] = t_grid[ig]
    return done, end


@_jit
def start(j, i, tab, run, B, slot, igs, drift, state0, t_grid, tally):
    """Member ``i`` into lane ``j`` (the loop's per-member start)."""
    P, mem = nm.member_start(i, state0, run, tab.d)
    S = kernel.setup(tab, run, mem, P)
    lanes.store(tab, run, mem, P, S, B, j)
    slot[j] = i
    igs[j] = 0
    drift[j] = 0.0
    B[bk.F_LIVE * K + j] = 1.0
    B[bk.F_TG * K + j] = t_grid[0]
    B[bk.F_NEV * K + j] = 0.0
    B[bk.F_MINY * K + j] = P.y
    for f in (bk.F_BAR, bk.F_WALL, bk.F_ARC, bk.F_GAP, bk.F_ITERS, bk.F_VIOL):
        B[f * K + j] = 0.0


@_jit
def end(j, B, slot, drift, tally):
    """Lane ``j``'s member has ended: its counters into its tally; the lane is free."""
    rec = tally[slot[j]]
    rec.bar += int(B[bk.F_BAR * K + j])
    rec.wall += int(B[bk.F_WALL * K + j])
    rec.arc += int(B[bk.F_ARC * K + j])
    rec.gap += int(B[bk.F_GAP * K + j])
    rec.iters += int(B[bk.F_ITERS * K + j])
    rec.min_y = B[bk.F_MINY * K + j]
    if B[bk.F_VIOL * K + j] > rec.max_violation:
        rec.max_violation = B[bk.F_VIOL * K + j]
    rec.max_drift = drift[j]
    slot[j] = -1
    B[bk.F_LIVE * K + j] = 0.0


#: rounds of lanes per timed window
WINDOW = 256
#: events per lane of a timed scalar stretch (about a window's worth)
STRETCH = 256
#: periods between tries of the way that is losing
PROBE = 64
#: periods of each way whose least cost is its estimate
KEEP = 4


@_jit
def finish_lane(j, tab, run, B, slot, igs, drift, t_grid, out, tally):
    """Lane ``j``'s member to its end in the scalar loop; returns its events there."""
    n = 0
    while True:
        done, ended = serve_many(j, np.int64(1 << 30), tab, run, B, slot, igs, drift, t_grid,
                                 out, tally)
        n += done
        if ended:
            end(j, B, slot, drift, tally)
            return n


@_jit
def run_chunk(tab, opt, state0, t_grid, out, tally, lo, hi, stats):
    """Members ``lo .. hi - 1`` through ``K`` lanes (module docstring).

    ``stats`` += (rounds, events done by the step, by the scalar hooks for one event, in
    the scalar loop).
    """
    run = nm.run_constants(opt, tab.k)
    B = np.zeros(NF * K)
    slot = np.full(K, -1, np.int64)
    igs = np.zeros(K, np.int64)
    drift = np.zeros(K)
    nxt = lo
    live = 0
    rounds = 0
    n_scalar = 0
    n_loop = 0
    costs = np.full((2, KEEP), np.inf)  # cycles per event of each way's last periods
    n_costs = np.zeros(2, np.int64)
    use_lanes = True
    period = 0
    for j in range(K):
        if nxt < hi:
            start(j, nxt, tab, run, B, slot, igs, drift, state0, t_grid, tally)
            nxt += 1
            live += 1
    while live > 0:
        if nxt >= hi and 2 * live < K:
            # the chunk's last members: the scalar loop
            for j in range(K):
                if slot[j] >= 0:
                    n_loop += finish_lane(j, tab, run, B, slot, igs, drift, t_grid, out,
                                          tally)
            break
        c0 = bk.cycles()
        n_ev = 0
        if use_lanes:
            w = 0
            while w < WINDOW and live > 0 and not (nxt >= hi and 2 * live < K):
                w += 1
                rounds += 1
                lanes.step(tab, run, B)
                for j in range(K):
                    if slot[j] >= 0:
                        n_ev += 1
                        if B[bk.F_OK * K + j] == 0.0:
                            n_scalar += 1
                            if serve_many(j, np.int64(1), tab, run, B, slot, igs, drift,
                                          t_grid, out, tally)[1]:
                                end(j, B, slot, drift, tally)
                                if nxt < hi:
                                    start(j, nxt, tab, run, B, slot, igs, drift, state0,
                                          t_grid, tally)
                                    nxt += 1
                                else:
                                    live -= 1
        else:
            for j in range(K):
                left = np.int64(STRETCH)  # (a literal would compile serve_many again)
                while slot[j] >= 0 and left > 0:
                    done, ended = serve_many(j, left, tab, run, B, slot, igs, drift,
                                             t_grid, out, tally)
                    n_ev += done
                    n_loop += done
                    left -= done
                    if ended:
                        end(j, B, slot, drift, tally)
                        if nxt < hi:
                            start(j, nxt, tab, run, B, slot, igs, drift, state0, t_grid,
                                  tally)
                            nxt += 1
                        else:
                            live -= 1
        c = float(bk.cycles() - c0)
        way = 0 if use_lanes else 1
        if n_ev > 0 and c > 0.0:
            costs[way, n_costs[way] % KEEP] = c / n_ev
            n_costs[way] += 1
        period += 1
        cost_lanes = costs[0].min()
        cost_loop = costs[1].min()
        if n_costs[0] < 2 or n_costs[1] < 1:
            use_lanes = n_costs[0] < 2  # two lane windows, then one stretch, then compare
        elif period % PROBE == 0:
            use_lanes = cost_lanes > cost_loop  # try the losing way again
        else:
            use_lanes = cost_lanes <= cost_loop
    lane_ev = 0.0
    for j in range(K):
        lane_ev += B[bk.F_LANE_EV * K + j]
    stats[0] += rounds
    stats[1] += lane_ev
    stats[2] += n_scalar
    stats[3] += n_loop


@jit(parallel=True)
def run_members(tab, opt, state0, t_grid, out, tally, stats):
    """One chunk of members per row of ``stats`` (``numba.prange``)."""
    n = state0.shape[0]
    n_chunks = stats.shape[0]
    for c in numba.prange(n_chunks):
        run_chunk(tab, opt, state0, t_grid, out, tally, c * n // n_chunks,
                  (c + 1) * n // n_chunks, stats[c])


@_jit
def check_step(tab, opt, B, t_grid, out, tally):
    """For tests: one ``lanes.step`` of block ``B`` beside the scalar hooks' event.

    Lane ``j`` holds member ``j`` of ``out``/``tally`` (``t_grid`` beyond the events so no
    samples). Returns ``(ok, B after the step, B after one scalar event of every lane)``:
    where ``ok``, the two must hold the same state (the counters differ by design: the
    step counts in the block, the scalar hooks in ``tally``). Continue from the third
    to walk members along the scalar kernel's path.
    """
    run = nm.run_constants(opt, tab.k)
    B2 = B.copy()
    lanes.step(tab, run, B)
    slot = np.arange(K)
    igs = np.zeros(K, np.int64)
    drift = np.zeros(K)
    ok = np.zeros(K, np.bool_)
    for j in range(K):
        ok[j] = B[bk.F_OK * K + j] != 0.0
        serve_many(j, np.int64(1), tab, run, B2, slot, igs, drift, t_grid, out, tally)
        B2[bk.F_OK * K + j] = B[bk.F_OK * K + j]
    return ok, B, B2
