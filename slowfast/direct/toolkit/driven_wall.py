"""Numerics of a driven wall (a template: bound per motion, never imported as itself).

:func:`slowfast.direct.toolkit.driven.wall_module` binds ``import wallfn  # slowfast:
bind`` to a generated module of the motion ``y(t)``
(:func:`slowfast.direct.toolkit.driven.motion_functions`): ``rebase(tau, mp)``, the
Taylor coefficients ``y^(k)(tau)/k!``, ``k <= N_TAYLOR``, and ``poly``/``poly_y``, that
polynomial and its first two derivatives. ``mp`` is the motion's constants as a tuple;
``tau`` the *phase time*, reduced modulo the motion's period (:func:`phase`), so the wall
is evaluated to ``ulp(P)``, not ``ulp(t)``.

**The wall cache.** A member carries ``wc = (tau_b, c_0, ..., c_N)``, the wall's Taylor
polynomial about ``tau_b``: within ``run.wr`` of ``tau_b`` it gives ``y`` and ``y'`` exact
to round-off (``y''`` within ``run.weA``, which the root finder adds to its bounds) for a
few multiply-adds; farther away :func:`at` evaluates the motion and moves the cache.

Contracts (those of :mod:`slowfast.direct.toolkit.numerics`, for a prescribed wall):

* :func:`first_root` finds the FIRST root of ``f(s) = alpha + beta s + gamma y(tau0 + s)``
  by conservative advancement, from ``|f''| <= |gamma| M2`` and ``|f'''| <= |gamma| M3``
  (:meth:`slowfast.driven.motion.Motion.derivative_bound`): no collision is missed.
* :func:`hit`: the wall does not recoil; ``v -> 2 V - v`` if approaching, the work
  ``2 V (V - v)`` computed apart from the new velocity (so that bookkeeping tests the
  velocities). A particle resting on a wall that accelerates into it *sticks* and rides
  it until the wall's acceleration towards it vanishes (:func:`separation`), it leaves
  the span, or a fixed wall turns it (:func:`stick_event`); the ride's work is booked.

**The bar-facing names** (:mod:`.wall_harmonic`): ``ws = (tau, t_free, wc)`` (the phase
time, the time before which no search is needed after a separation, the cache), and at a
hit ``hx = (y'', eA)``.
"""

import math

import wallfn  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct.toolkit.numerics import (
    AT_ROOT,
    INF,
    MAX_ITER,
    NEAR,
    NO_ROOT,
    TOL,
    exit_time,
    particle_energy,
    ride_search,
    search_step,
)
from slowfast.direct.toolkit.records import EV_BAR, EV_SEG, EV_SEP, DrivenMember, DrivenRun, Motion

_jit = jit(fastmath={"contract"}, error_model="numpy")
#: for a kernel's hot call site (see :func:`first_root_inline`)
_inline = jit(fastmath={"contract"}, error_model="numpy", inline="always")

#: the degree-3 Taylor step replaces an evaluation when its error is below this times vmax
TAYLOR = 2.0 ** -53


@_jit
def start(tau, run):
    """A fresh wall cache at phase time ``tau``."""
    return wallfn.rebase(tau, run.mp)


@_inline
def at(wc, tau, run):
    """``(wc, y, y', y'', eA)`` at phase time ``tau``: from the cache ``wc`` when
    ``tau`` is within its radius ``run.wr`` (``y''`` then known to ``eA = run.weA``), else
    from the motion itself, which also moves the cache to ``tau``."""
    h = tau - wc[0]
    if abs(h) <= run.wr:
        Y, V, A2 = wallfn.poly(wc, h, run.wk, run.wa)
        return wc, Y, V, A2, run.weA
    wc = wallfn.rebase(tau, run.mp)
    return wc, wc[1], wc[2], 2.0 * wc[3], 0.0


@_inline
def at_offset(wc, hb, tau, run):
    """:func:`at` with the offset ``hb = tau - wc[0]`` carried by the caller: ``(wc, hb,
    y, y', y'', eA)``, ``hb`` 0 once the cache has moved to ``tau``."""
    if abs(hb) <= run.wr:
        Y, V, A2 = wallfn.poly(wc, hb, run.wk, run.wa)
        return wc, hb, Y, V, A2, run.weA
    wc = wallfn.rebase(tau, run.mp)
    return wc, 0.0, wc[1], wc[2], 2.0 * wc[3], 0.0


@_jit
def hop(wc, tau, Y, V, run):
    """The cache moved to ``tau``, where the wall is at ``(Y, V)``: for a harmonic motion
    only (exact from any state; re-anchored every ``MAX_HOPS`` moves), else unchanged."""
    return wallfn.hop(wc, tau, Y, V, run.mp)


@_jit
def exact(tau, run):
    """``(y, y', y'', y''')`` at phase time ``tau`` from the motion itself (no cache)."""
    c = wallfn.rebase(tau, run.mp)
    return c[1], c[2], 2.0 * c[3], 6.0 * c[4]


@_inline
def y_at(wc, tau, run):
    """``(wc, y)`` at phase time ``tau`` (see :func:`at`)."""
    h = tau - wc[0]
    if abs(h) <= run.wr:
        return wc, wallfn.poly_y(wc, h, run.wk, run.wa)
    wc = wallfn.rebase(tau, run.mp)
    return wc, wc[1]


@_jit
def phase(tau, dt, period):
    """The phase time ``dt`` after ``tau`` (reduced modulo ``period``; 0: aperiodic)."""
    tau += dt
    if period > 0.0 and tau >= period:
        tau -= period
        if tau >= period:
            tau -= period * math.floor(tau / period)
    return tau


@_jit
def first_root(alpha, beta, gamma, tau0, s0, s1, have, Y, V, A2, eA, wc, run):
    """First root in ``[s0, s1)`` of ``f(s) = alpha + beta s + gamma y(tau0 + s)``.

    ``have``: ``(Y, V, A2)`` are ``y, y', y''`` at ``tau0 + s0`` already (``A2`` known to
    ``eA``). Returns ``(s, Y, V, A2, eA, iterations, wc)`` at the root (``s = inf`` if
    none); ``f >= 0`` at ``s0`` is assumed. The steps are
    :func:`slowfast.direct.toolkit.first_root_b`'s with the wall's curvature ``gamma y''``.
    """
    return first_root_inline(alpha, beta, gamma, tau0, s0, s1, have, Y, V, A2, eA, wc, run)


@_inline
def first_root_inline(alpha, beta, gamma, tau0, s0, s1, have, Y, V, A2, eA, wc, run):
    """:func:`first_root` inlined into a kernel's hot call site."""
    ag = abs(gamma)
    Mg = ag * run.M2
    M3g = ag * run.M3
    s = s0
    # the offset from the cache's base, advanced by the steps (two adds less per step)
    hb = (tau0 + s) - wc[0]
    if not have:
        wc, hb, Y, V, A2, eA = at_offset(wc, hb, tau0 + s, run)
    fresh = not have  # evaluated in this search, so Taylor may extend them
    # a harmonic wall is advanced from an anchor, as the springy search
    Ya = Y
    Va = V
    dh = 0.0
    it = 0
    ia = 0.0
    while it < MAX_ITER:
        it += 1
        f2 = gamma * A2
        found, s, step, accept, ia = search_step(alpha, beta, gamma, s, Y, V, s1, ia, Mg, M3g,
                                                 -f2, ag * eA, f2 - ag * eA)
        if found == AT_ROOT:
            return s, Y, V, A2, eA, it, wc
        if found == NO_ROOT:
            return INF, Y, V, A2, eA, it, wc
        hb += step
        dh += step
        h = step
        if accept and fresh and run.M3 * h * h <= 2.0 * TAYLOR * run.vmax \
                and h * eA <= TAYLOR * run.vmax:
            # degree-2 Taylor from the last evaluation: y to M3 h^3/6, y' to M3 h^2/2
            Y = Y + h * (V + 0.5 * h * A2)
            V = V + h * A2
            eA = eA + run.M3 * h
            return s, Y, V, A2, eA, it, wc
        anchored = False
        if wallfn.HARMONIC and abs(hb) <= run.wr:
            Y, V, A2 = wallfn.poly(wc[:1] + (Ya, Va) + wc[3:], dh, run.wk, run.wa)
            eA = run.weA
            anchored = True
        if not anchored:
            wc, hb, Y, V, A2, eA = at_offset(wc, hb, tau0 + s, run)
            dh = 0.0
        # moved on only after ~1e-6 of the reach: step-by-step increments round one way
        if run.wk * dh * dh > 1e-12 or not anchored:
            Ya = Y
            Va = V
            dh = 0.0
        fresh = True
        if accept:
            return s, Y, V, A2, eA, it, wc
    return s, Y, V, A2, eA, it, wc


@_jit
def hit(vy, V, A2, side, stick_dt):
    """The particle meets the wall (velocity ``V``, acceleration ``A2``) from side ``side``.

    Returns ``(vy, work, collided, stuck)``: ``vy -> 2 V - vy`` if approaching, work ``2 V
    (V - vy)``; a stuck particle (next bounce within ``stick_dt``) takes the wall's velocity.
    """
    work = 0.0
    collided = False
    if side * (vy - V) < 0.0:
        collided = True
        work = 2.0 * V * (V - vy)
        vy = 2.0 * V - vy
    a_push = side * A2
    if a_push > 0.0 and 2.0 * side * (vy - V) <= a_push * stick_dt:
        work += 0.5 * (V * V - vy * vy)
        return V, work, collided, True
    return vy, work, collided, False


@_jit
def free_time(J3, M4):
    """The time after separation before which no bar search is needed: ``2 |y'''|/M4``
    (the gap is at least ``|y'''| s^3/6 - M4 s^4/24``)."""
    return 2.0 * abs(J3) / M4 if M4 > 0.0 else INF


@_jit
def separation(side, tau0, s1, run):
    """First ``s`` in ``(0, s1)`` where ``side y''`` reaches 0 (a stuck particle separates),
    by conservative advancement with ``|g''| <= M4``: ``(s, Y, V, A2, J3, iterations)``."""
    M4 = run.M4
    s = 0.0
    c = wallfn.rebase(tau0, run.mp)
    Y, V, A2, J3 = c[1], c[2], 2.0 * c[3], 6.0 * c[4]
    tol = TOL * max(run.M2, 1e-300)
    it = 0
    while it < MAX_ITER:
        it += 1
        g = side * A2
        gp = side * J3
        if g <= tol and (gp <= 0.0 or g <= 0.0):
            return s, Y, V, A2, J3, it
        if g < 0.0:
            g = 0.0
        if M4 == 0.0:
            step = g / -gp if gp < 0.0 else INF
        elif gp >= 0.0:
            step = (gp + math.sqrt(gp * gp + 2.0 * M4 * g)) / M4
        else:
            step = 2.0 * g / (-gp + math.sqrt(gp * gp + 2.0 * M4 * g))
        if s + step == s:
            return s, Y, V, A2, J3, it
        s += step
        if s >= s1:
            return INF, Y, V, A2, J3, it
        c = wallfn.rebase(tau0 + s, run.mp)
        Y, V, A2, J3 = c[1], c[2], 2.0 * c[3], 6.0 * c[4]
    return s, Y, V, A2, J3, it


@_inline
def ride_root(alpha, beta, gamma, t1, finder, rs):
    """:func:`~slowfast.direct.toolkit.numerics.ride_search`'s root on this wall, ``rs =
    (tau, wc, run)``."""
    tau, wc, run = rs
    t, _, _, _, _, it, wc = finder(alpha, beta, gamma, tau, 0.0, t1, False, 0.0, 0.0, 0.0, 0.0,
                                   wc, run)
    return t, it, (tau, wc, run)


@_jit
def stick_event(segs, x, vx, tau, rest, xmin, xmax, side, wc, run):
    """Next event of a particle riding the wall: ``(s, EV_SEP | EV_EXIT | EV_SEG, segment,
    iterations, wc)`` (:func:`~slowfast.direct.toolkit.numerics.ride_search`)."""
    te = exit_time(x, vx, xmin, xmax)
    t_sep, _, _, _, _, n_iter = separation(side, tau, te, run)
    t, ev, idx, n_iter, rs = ride_search(segs, x, vx, rest, t_sep, te, n_iter, True, ride_root,
                                         first_root, (tau, wc, run))
    return t, ev, idx, n_iter, rs[1]


@_jit
def ride_end(segs, ev, idx, vx, V):
    """Apply a ride's event with the wall's velocity ``V`` there: ``(still stuck, skip the
    bar next, vx, vy)`` (never skip: :func:`free_time` says when a search may start).

    A segment that only flips ``vx`` keeps the particle on the wall; one that changes
    ``vy``, separation and leaving the span end the ride.
    """
    if ev == EV_SEG:
        s = segs[idx]
        f = (s.nx * vx + s.ny * V) * s.two_nn
        vx2 = vx - f * s.nx
        vy2 = V - f * s.ny
        if abs(vy2 - V) > 0.0:
            return False, False, vx2, vy2
        return True, False, vx2, V
    return False, False, vx, V


@_jit
def stuck_energy(d, vx, vy, tau, run):
    """``(E_p, pending work)`` of a particle riding the wall at phase time ``tau`` (``vy``:
    its velocity at the ride's last event)."""
    c = wallfn.rebase(tau, run.mp)
    V = c[2]
    e = 0.5 * V * V
    if d == 2:
        e += 0.5 * vx * vx
    return e, 0.5 * (V * V - vy * vy)


# ---------------------------------------------------------------------- bar-facing names
#: the wall's extra at a hit (its acceleration there and that value's error bound)
NO_HIT = (0.0, 0.0)


@_inline
def own(run):
    """``ws`` at the start: phase time 0, a search may start at once, a fresh cache."""
    return (0.0, -INF, start(0.0, run))


@_inline
def tick(ws, dt, run):
    """Time moved on by ``dt``: the phase time."""
    return (phase(ws[0], dt, run.period), ws[1], ws[2])


@_inline
def y_after(ws, Y, V, t_ref, t, dt, run):
    """``(ws, y)`` ``dt`` after now (:func:`y_at`)."""
    tau, t_free, wc = ws
    wc, Yi = y_at(wc, phase(tau, dt, run.period), run)
    return (tau, t_free, wc), Yi


@_inline
def search(ws, Y, V, t_ref, t, alpha, beta, gamma, z0, w, t_in, t_out, mem, run):
    """The first root in ``[t_in, t_out)`` of ``alpha + beta s + gamma y(tau + s)``, from
    where the path (``z0``, moving at ``w``) enters ``|y| <= A``, not before ``t_free``:
    ``(s, Yb, Vb, (y'', eA), iterations, ws, Y, V, t_ref)``."""
    tau, t_free, wc = ws
    A = mem.A
    tb, Yb, Vb, Ab, eA, it = INF, 0.0, 0.0, 0.0, 0.0, 0
    s0 = t_in
    if z0 > A and w < 0.0:
        s0 = t_in + (z0 - A) / (-w)  # where the path enters the band
    if t_free - t > s0:
        s0 = t_free - t
    if s0 < t_out:
        tb, Yb, Vb, Ab, eA, it, wc = first_root_inline(alpha, beta, gamma, tau, s0, t_out,
                                                       False, 0.0, 0.0, 0.0, 0.0, wc, run)
    return tb, Yb, Vb, (Ab, eA), it, (tau, t_free, wc), Y, V, t_ref


@_inline
def collide(ws, t, ev, vy, side, run, tally):
    """At a collision event: :func:`hit`, its work booked; ``(Y, V, t_ref, vy, collided,
    stuck, ws)``."""
    tau, t_free, wc = ws
    vy, work, collided, stick = hit(vy, ev.Vb, ev.hx[0], side, run.stick_dt)
    tally.work += work
    return ev.Yb, ev.Vb, tau, vy, collided, stick, (tau, t_free, hop(wc, tau, ev.Yb, ev.Vb, run))


@_inline
def ride_event(ws, segs, x, vx, Y, V, side, tab, mem, run):
    """A ride's next event (:func:`stick_event`): ``(s, kind, segment, iterations, ws)``."""
    tau, t_free, wc = ws
    s, kind, idx, it, wc = stick_event(segs, x, vx, tau, tab.rest, tab.xmin, tab.xmax, side,
                                       wc, run)
    return s, kind, idx, it, (tau, t_free, wc)


@_inline
def ride_at(ws, Y, V, t_ref, t, kind, vy, mem, run, tally):
    """``(Y, V, t_ref, ws)`` at a ride's event: the ride's work booked, and after a
    separation :func:`free_time`."""
    tau, t_free, wc = ws
    Y, V, A2, J3 = exact(tau, run)
    tally.work += 0.5 * (V * V - vy * vy)
    if kind == EV_SEP:
        t_free = t + free_time(J3, mem.M4)
    return Y, V, tau, (tau, t_free, wc)


@_inline
def bar_now(ws, kind, side, h, Y, V, t_ref, t, mem, run):
    """``(known, Y, V, t_ref, ws)``: the wall now, where the particle at height ``h`` may be
    behind it by round-off (not at a collision, nor where the gap is bounded)."""
    tau, t_free, wc = ws
    if kind == EV_BAR or (tau >= t_ref and side * (h - Y) > mem.vmax * (tau - t_ref) + NEAR):
        return False, Y, V, t_ref, ws
    wc, Y, V, _, _ = at(wc, tau, run)
    return True, Y, V, tau, (tau, t_free, wc)


@_inline
def after(ws, kind, vy, vy_in):
    """:func:`free_time` holds only for the velocity the particle left the wall with."""
    if kind != EV_SEP and vy != vy_in:
        return (ws[0], -INF, ws[2])
    return ws


@_inline
def ride_energy(ws, d, P, t_s, run):
    """``(E_p, pending work)`` at time ``t_s`` of a particle riding the wall."""
    return stuck_energy(d, P.vx, P.vy, phase(ws[0], t_s - P.t, run.period), run)


# ---------------------------------------------------------------------- loop-facing names
#: hooks beyond the loop's four: ``energy_at(tab, run, mem, P, S, t) -> (E_p, pending
#: work)`` of a particle riding the wall
HOOKS = ("energy_at",)


@_inline
def run_constants(opt, consts, k):
    """The :class:`~.records.DrivenRun` ``opt`` with the motion's constants ``consts`` (an
    array) back in as a tuple."""
    return DrivenRun(opt.period, wallfn.pack(consts), opt.max_events, opt.stop_ratio,
                     opt.stick_dt, opt.Y0, opt.V0, opt.M2, opt.M3, opt.M4, opt.A, opt.vmax,
                     opt.ylo, opt.yhi, opt.wr, opt.weA, opt.wk, opt.wa)


@_inline
def member_start(i, state0, run, d):
    """Member ``i``'s :class:`~.records.Motion` (``state0[i] = (x, y, v_x, v_y)``, the wall
    where the motion puts it at ``t = 0``) and :class:`~.records.DrivenMember`."""
    vx0 = state0[i, 2]
    vy0 = state0[i, 3]
    E0 = particle_energy(vx0, vy0, d)
    stopE = run.stop_ratio * E0 if run.stop_ratio > 0.0 else math.inf
    mem = DrivenMember(E0, run.vmax * run.vmax * (1.0 + 1e-9), run.M2, run.M3, run.A, run.M4,
                       run.vmax, stopE)
    return Motion(0.0, 0.0, run.Y0, run.V0, state0[i, 0], state0[i, 1], vx0, vy0, False,
                  False), mem


@_inline
def book_start(mem):
    """The loop's bookkeeping: ``E_p``, the largest ``E_p`` so far, the largest error."""
    return mem.E0, mem.E0, 0.0


@_inline
def record_samples(i, t_grid, ig, t_until, tab, run, mem, P, S, B, out, tally, energy_at):
    """``out[0|1, i, ig...] = E_p, W`` up to ``t_until`` (``W``: the walls' work so far;
    the largest relative ``E_p - E_p(0) - W`` is kept): ``(ig, B)``."""
    Ep, Emax, book = B
    n_t = t_grid.shape[0]
    while ig < n_t and t_grid[ig] <= t_until:
        if P.stuck:
            e, dw = energy_at(tab, run, mem, P, S, t_grid[ig])
        else:
            e, dw = Ep, 0.0
        w = tally.work + dw
        out[0, i, ig] = e
        out[1, i, ig] = w
        b = abs(e - mem.E0 - w) / max(e, Emax)
        if b > book:
            book = b
        ig += 1
    return ig, (Ep, Emax, book)


@_inline
def book_event(tab, run, mem, P, B, tally):
    """``(B, stop)`` after an event: ``E_p``, its largest value, and whether ``E_p >=
    stop_ratio E_p(0)`` stops the member (``tally.stop``, ``tally.t_stop``)."""
    _, Emax, book = B
    Ep = particle_energy(P.vx, P.vy, tab.d)
    if Ep > Emax:
        Emax = Ep
    stop = Ep >= mem.stopE
    if stop:
        tally.stop = 1
        tally.t_stop = P.t
    return (Ep, Emax, book), stop


@_inline
def book_end(B, tally):
    tally.E_end = B[0]
    tally.max_book = B[2]
