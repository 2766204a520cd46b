"""The bar-facing names of a springy wall (a template: bound to the wall's own numerics).

Both springy walls (:mod:`.wall_harmonic`, :mod:`.wall_smooth`) bind this module with
``spring`` bound to themselves and take these names from it: written once over the
wall's ``advance``, ``first_root``, ``bar_hit`` and ``sticking_event``, they are what the
generic kernel (:mod:`.generic`) calls on a springy bar (``docs/toolkit.md``, "The
bar-facing names"; the prescribed wall's are in :mod:`.driven_wall`). A springy bar keeps
no state of its own (``ws`` is 0.0) and nothing extra at a hit.
"""

import spring  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct.toolkit.numerics import sticking_end

_jit = jit(fastmath={"contract"}, error_model="numpy")
_inline = jit(fastmath={"contract"}, error_model="numpy", inline="always")

#: a ride's event applied: ``(still stuck, skip the bar next, v_x, v_y)``
ride_end = sticking_end
#: the wall's extra at a hit (nothing: the collision law needs only the bar's state)
NO_HIT = 0.0


@_inline
def own(run):
    """The wall's own per-member state (none)."""
    return 0.0


@_inline
def tick(ws, dt, run):
    """Time moved on by ``dt``: nothing to do."""
    return ws


@_inline
def after(ws, kind, vy, vy_in):
    """After an event: nothing to do."""
    return ws


@_inline
def y_after(ws, Y, V, t_ref, t, dt, run):
    """``(ws, y_b)`` at ``t + dt``, the bar at ``(Y, V)`` at ``t_ref``."""
    return ws, spring.advance(Y, V, run.k, t + dt - t_ref)[0]


@_inline
def search(ws, Y, V, t_ref, t, alpha, beta, gamma, z0, w, t_in, t_out, mem, run):
    """The first root in ``[t_in, t_out)`` after ``t`` of ``alpha + beta s + gamma
    y_b(t + s)``: ``(s, Yb, Vb, hx, iterations, ws, Y, V, t_ref)``, the bar moved to ``t``."""
    if t_ref != t:
        Y, V = spring.advance(Y, V, run.k, t - t_ref)
    tb, Yb, Vb, it = spring.first_root(alpha, beta, gamma, Y, V, run.k, mem.M2, mem.M3, t_in,
                                       t_out)
    return tb, Yb, Vb, 0.0, it, ws, Y, V, t


@_inline
def collide(ws, t, ev, vy, side, run, tally):
    """At the collision event ``ev`` (now, ``t``): ``(Y, V, t_ref, vy, collided, stuck, ws)``,
    the bar's state there and the collision law with the sticking test."""
    vy, V, hit, stick = spring.bar_hit(vy, ev.Vb, ev.Yb, side, run.k, run.m, run.cm,
                                       run.stick_dt, run.frozen)
    return ev.Yb, V, t, vy, hit, stick, ws


@_inline
def ride_event(ws, segs, x, vx, Y, V, side, tab, mem, run):
    """A ride's next event: ``(s, kind, segment, iterations, ws)``."""
    s, kind, idx, it = spring.sticking_event(segs, x, vx, Y, V, run.ks, tab.rest, tab.xmin,
                                             tab.xmax, mem.M2, mem.M3)
    return s, kind, idx, it, ws


@_inline
def ride_at(ws, Y, V, t_ref, t, kind, vy, mem, run, tally):
    """``(Y, V, t_ref, ws)``: particle and bar moved on together to ``t``."""
    Y, V = spring.advance(Y, V, run.ks, t - t_ref)
    return Y, V, t, ws


@_inline
def bar_now(ws, kind, side, h, Y, V, t_ref, t, mem, run):
    """``(known, Y, V, t_ref, ws)``: the bar moved to ``t`` (always known)."""
    if t_ref != t:
        Y, V = spring.advance(Y, V, run.k, t - t_ref)
    return True, Y, V, t, ws


# ---------------------------------------------------------------------- samples
@_inline
def record_samples(i, t_grid, ig, t_until, tab, run, mem, P, S, B, out, tally, energy_at):
    """The loop's samples up to ``t_until`` from the member's state (:func:`samples`): ``(ig,
    B)``, ``B`` the largest relative energy drift."""
    kk = run.ks if P.stuck else run.k
    return samples(i, t_grid, ig, t_until, P.Y, P.V, P.t_ref, kk, P.stuck, P.vx, P.vy, run.k,
                   run.m, tab.d, mem.E0, B, out, tally)


@_jit
def samples(i, t_grid, ig, t_until, Y, V, t_ref, kk, stuck, vx, vy, k, m, d, E0, maxdrift,
            out, tally):
    """Write ``out[:, i, ig...] = y_b, v_b, E_p`` for every grid time up to ``t_until``: ``(ig,
    maxdrift)``.

    The bar moves freely from ``(Y, V)`` at ``t_ref`` (``kk``: ``k``, or ``ks`` while a
    particle rides it); the particle's velocity is ``(vx, vy)``, or the bar's while
    ``stuck``. The relative energy error of each sample updates ``maxdrift``; the last
    grid time's signed error goes to ``tally.drift``. Out of line: the loop calls it only
    when a sample is due.
    """
    n_t = t_grid.shape[0]
    while ig < n_t and t_grid[ig] <= t_until:
        Yg, Vg = spring.advance(Y, V, kk, t_grid[ig] - t_ref)
        vyg = Vg if stuck else vy
        Eg, epg = spring.energy(Yg, Vg, vx, vyg, k, m, d)
        out[0, i, ig] = Yg
        out[1, i, ig] = Vg
        out[2, i, ig] = epg
        dr = abs(Eg - E0) / E0
        if dr > maxdrift:
            maxdrift = dr
        if ig == n_t - 1:
            tally.drift = (Eg - E0) / E0
        ig += 1
    return ig, maxdrift
