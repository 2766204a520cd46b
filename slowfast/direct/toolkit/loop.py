"""The event loop every toolkit kernel runs, on every slow wall (a template).

Never imported as itself: :func:`slowfast.direct.toolkit.compile_kernel` binds ``import
kernel  # slowfast: bind`` to the kernel's hooks module and ``import wall  # slowfast:
bind`` to the slow wall's module, so numba inlines the hooks (:mod:`slowfast.direct.toolkit`
lists them; plus ``wall.HOOKS``) into this loop, cached per kernel and wall.

The loop owns the event limit (abort), the lowest particle height and the loop over a
range of members; what differs between walls is the wall's *loop contract*
(``run_constants``, ``member_start``, ``record_samples``, ``book_event``, ``book_end``;
``docs/toolkit.md``, "The slow wall"), its bookkeeping ``B`` a tuple kept in registers.
"""

import kernel  # slowfast: bind
import numpy as np
import wall  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct.toolkit.numerics import abort_samples

_jit = jit(fastmath={"contract"}, error_model="numpy")

#: the kernel's energy of a particle riding the wall, for walls that ask for it
#: (handed to ``wall.record_samples`` as a function: only a prescribed wall calls it)
ENERGY_AT = getattr(kernel, "energy_at", None)


@_jit
def member(i, tab, opt, consts, state0, t_grid, out, tally):
    """Event loop of member ``i``; writes ``out[:, i, :]`` and ``tally[i]``.

    ``consts``: the wall's run-time constants as an array (a prescribed motion's, the
    general wall's potential), empty for the harmonic spring.
    """
    run = wall.run_constants(opt, consts, tab.k)
    P, mem = wall.member_start(i, state0, run, tab.d)
    S = kernel.setup(tab, run, mem, P)
    rec = tally[i]
    rec.min_y = P.y
    B = wall.book_start(mem)
    n_t = t_grid.shape[0]
    ig = np.int64(0)  # (a literal 0 would compile record_samples twice)
    nev = 0.0
    while ig < n_t:
        ev, P, S = kernel.next_event(tab, run, mem, P, S, rec)
        if t_grid[ig] <= P.t + ev.dt:  # (most events: no sample due, and no call)
            ig, B = wall.record_samples(i, t_grid, ig, P.t + ev.dt, tab, run, mem, P, S, B,
                                        out, rec, ENERGY_AT)
        if ig >= n_t:
            kernel.finish(tab, run, mem, P, S, ev, rec, t_grid[n_t - 1])
            break
        nev += 1.0
        if nev > run.max_events:
            rec.abort += 1
            abort_samples(i, ig, out, rec)
            break
        P, S = kernel.apply(tab, run, mem, P, S, ev, rec)
        if P.y < rec.min_y:
            rec.min_y = P.y
        B, stop = wall.book_event(tab, run, mem, P, B, rec)
        if stop:
            abort_samples(i, ig, out, rec)
            break
    wall.book_end(B, rec)


@jit(nogil=True)
def run_members(lo, hi, tab, opt, consts, state0, t_grid, out, tally):
    """Members ``lo .. hi - 1`` one after the other (:func:`member`); ranges run on
    threads side by side (:func:`slowfast.threads.run_members`)."""
    for i in range(lo, hi):
        member(i, tab, opt, consts, state0, t_grid, out, tally)
