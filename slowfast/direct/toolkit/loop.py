"""The event loop every toolkit kernel runs (a template: compiled once per kernel).

This module is never imported as itself. :func:`slowfast.direct.toolkit.compile_kernel`
copies it with the line ``import kernel  # slowfast: bind`` replaced by an import of
the kernel's hooks module and ``import wall  # slowfast: bind`` by the slow wall's
module (:mod:`.wall_harmonic`, or :mod:`.wall_smooth` bound to a potential;
:func:`slowfast.cache.specialise`), so the hooks are module globals: numba inlines them
into this loop and caches the result per kernel and wall.
The hooks (see :mod:`slowfast.direct.toolkit`)::

    setup(tab, run, mem, P) -> S
    next_event(tab, run, mem, P, S, tally) -> (ev, P, S)      # ev.dt: time to the event
    apply(tab, run, mem, P, S, ev, tally) -> (P, S)           # move there and apply it
    finish(tab, run, mem, P, S, ev, tally, t_end) -> None     # the last, partial stretch

The loop owns what every kernel shares: the per-run and per-member constants, the
samples on the time grid (exact free motion between events, energy drift), the
event limit (abort), the lowest particle height and the parallel loop over members.
"""

import kernel  # slowfast: bind
import numba
import numpy as np
import wall  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct.toolkit import numerics as nm


@jit(fastmath={"contract"}, error_model="numpy")
def member(i, tab, opt, state0, t_grid, out, tally):
    """Event loop of member ``i``; writes ``out[:, i, :]`` and ``tally[i]``."""
    run = wall.run_constants(opt, tab.k)
    P, mem = wall.member_start(i, state0, run, tab.d)
    S = kernel.setup(tab, run, mem, P)
    rec = tally[i]
    rec.min_y = P.y
    n_t = t_grid.shape[0]
    ig = np.int64(0)  # (a literal 0 would compile record_samples twice)
    nev = 0.0
    maxdrift = 0.0
    while ig < n_t:
        kk = run.ks if P.stuck else run.k
        ev, P, S = kernel.next_event(tab, run, mem, P, S, rec)
        if t_grid[ig] <= P.t + ev.dt:  # (most events: no sample due, and no call)
            ig, maxdrift = wall.record_samples(i, t_grid, ig, P.t + ev.dt, P.Y, P.V, P.t_ref,
                                             kk, P.stuck, P.vx, P.vy, run.k, run.m, tab.d,
                                             mem.E0, maxdrift, out, rec)
        if ig >= n_t:
            kernel.finish(tab, run, mem, P, S, ev, rec, t_grid[n_t - 1])
            break
        nev += 1.0
        if nev > run.max_events:
            rec.abort += 1
            nm.abort_samples(i, ig, out, rec)
            break
        P, S = kernel.apply(tab, run, mem, P, S, ev, rec)
        if P.y < rec.min_y:
            rec.min_y = P.y
    rec.max_drift = maxdrift


@jit(parallel=True)
def run_members(tab, opt, state0, t_grid, out, tally):
    """All members in parallel (``numba.prange``); see :func:`member`."""
    for i in numba.prange(state0.shape[0]):
        # one index type: prange's is uint64 inside the parallel loop and int64 when
        # typed first, and each would compile the whole member loop
        member(np.int64(i), tab, opt, state0, t_grid, out, tally)
