"""Checks of a kernel's lane hooks against its scalar hooks (for tests).

:func:`walk` takes members along the scalar kernel's path one event at a time and runs
the lane step from the same block at every event. Where the step does the event it must
count what the scalar hooks count and leave the same state to round-off (``|lane -
scalar| <= RTOL max(1, |lane|, |scalar|)``); FMA contraction depends on the surrounding
code, so not always bit for bit, and :func:`walk` counts the bit-identical events too. A
wrong branch or formula shows as a difference many orders larger.
"""

from __future__ import annotations

import numpy as np

from ..kernels import lane_parts
from ..toolkit import Options, new_tally, run_constants
from . import DEFAULT_BITS, DEFAULT_WIDTH, compile_lanes
from . import block as bk

#: driver counters and the tally fields they add to
_COUNTED = ((bk.F_BAR, "bar"), (bk.F_WALL, "wall"), (bk.F_ARC, "arc"), (bk.F_GAP, "gap"),
            (bk.F_ITERS, "iters"))
_NOT_STATE = {bk.F_OK, bk.F_LANE_EV, bk.F_VIOL} | {f for f, _ in _COUNTED}
#: agreement required of the state after a lane event (relative to max(1, |value|))
RTOL = 1e-12


def walk(kernel: str, table, m: float, state0: np.ndarray, events: int,
         K: int = DEFAULT_WIDTH, bits: int = DEFAULT_BITS, frozen: bool = False):
    """``(lane events, events, bit-identical lane events, mismatches)`` over ``events``
    events of every member.

    ``state0[i] = (y_b, v_b, x, y, v_x, v_y)`` in the kernel's own frame; members run
    ``K`` at a time (a remainder is left out). ``mismatches`` lists ``(member, event,
    field, lane, scalar)`` for every field beyond :data:`RTOL` and every counter that
    differs.
    """
    hooks, lane_hooks, tab, mod = lane_parts(kernel, table.pack())
    loop = compile_lanes(hooks, lane_hooks, K, mod, bits)
    opt = Options(float(m), bool(frozen), 1e15)
    run = run_constants(opt, tab.k)
    n = state0.shape[0] - state0.shape[0] % K
    t_grid = np.array([np.inf])
    out = np.zeros((3, K, 1))
    names = {v: k for k, v in vars(loop.lanes).items()
             if k.isupper() and isinstance(v, int) and v >= bk.N_DRIVER}
    fields = [f for f in range(loop.lanes.NF) if f not in _NOT_STATE]
    n_lane = n_exact = 0
    bad = []
    for c in range(0, n, K):
        B = np.zeros(loop.lanes.NF * K)
        tally = new_tally(K)
        for j in range(K):
            loop.start(j, c + j, tab, run, B, np.full(K, -1), np.zeros(K, np.int64),
                       np.zeros(K), state0, t_grid, tally)
        for e in range(events):
            tally = new_tally(K)
            before = B.copy()
            ok, after, scalar = loop.check_step(tab, opt, B, t_grid, out, tally)
            n_lane += int(ok.sum())
            for j in np.flatnonzero(ok):
                a, b, b0 = after[j::K], scalar[j::K], before[j::K]
                exact = True
                for f in fields:
                    if a[f] != b[f]:
                        exact = False
                        if abs(a[f] - b[f]) > RTOL * max(1.0, abs(a[f]), abs(b[f])):
                            bad.append((c + j, e, names.get(f, f), a[f], b[f]))
                for f, name in _COUNTED:
                    if a[f] - b0[f] != tally[j][name]:
                        bad.append((c + j, e, name, a[f] - b0[f], tally[j][name]))
                viol = a[bk.F_VIOL] if a[bk.F_VIOL] != b0[bk.F_VIOL] else 0.0
                if abs(viol - tally[j]["max_violation"]) > RTOL:
                    bad.append((c + j, e, "max_violation", viol, tally[j]["max_violation"]))
                n_exact += exact
            B = scalar
    return n_lane, n * events, n_exact, bad


__all__ = ["RTOL", "walk"]
