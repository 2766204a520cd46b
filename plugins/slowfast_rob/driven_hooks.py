"""Hooks of the ROB's driven kernel (a toolkit template; see :mod:`slowfast_rob.driven`).

Bound by :func:`slowfast.direct.toolkit.driven.compile_driven` with ``wall`` (the
prescribed motion's numerics), then into the driven event loop; never imported as itself.
Its table record is the springy kernel's :class:`slowfast_rob.kernel.RobTable`.

The springy ``rob`` kernel's scheme with the bar's motion prescribed: a fixed horizontal
schedule, vertical motion folded between the fixed walls away from the bar, and beside
it one root search per collision after the wall on the way, ``f(s) = (2 Z - z_0) - w s -
side y(tau + s)``, started at the collision with the wall's state there, so a fast
particle's collision and wall hit cost about one evaluation of the motion
(:func:`wall.first_root`). ``P.t_ref`` is the phase time of the cached wall state ``(P.Y,
P.V)``; ``S.have``: it is the wall's state now (right after a collision).
"""

from collections import namedtuple

import wall  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct.toolkit import EV_BAR, EV_SEP, INF, NEAR, Motion
from slowfast_rob.kernel import (
    EV_HOR,
    H_EXIT,
    H_WALL0,
    chamber,
    chamber_flight,
    count_hit,
    event_time,
    far_wall_first,
    finish,  # noqa: F401  (the hook itself: see below)
    free_flight,
    next_leg,
    off_the_bar,
    return_leg,
    sooner,
)
from slowfast_rob.kernel import setup as springy_setup

# ``finish`` is the springy kernel's hook: it reads only ``P.stuck``, ``S.in_bar``,
# ``ev.t_w`` and the free leg, which the driven records hold under the same names.

_hook = jit(fastmath={"contract"}, error_model="numpy", inline="always")

#: Per member: the springy kernel's horizontal schedule and chamber (``th``, ``hk``,
#: ``in_bar``, ``side``, the legs, ``safe``: the wall never reaches the fixed walls), the
#: current phase time ``tau``, the time before which no wall search is needed after a
#: separation, the wall's ``y''``, ``y'''`` now (``Ac`` known to ``eA``) when ``have``, and
#: the wall cache (:mod:`slowfast.direct.toolkit.driven_wall`).
RobDState = namedtuple("RobDState", "th hk in_bar side leg_bar leg_free safe tau t_free have "
                                    "Ac eA wc")
#: The next event and the wall's state there; the chamber's wall ``Zw`` on the way
#: (reached after ``t_w``) with the mirrored height ``z`` and speed ``w`` it was found from.
RobDEvent = namedtuple("RobDEvent", "dt kind Yb Vb Ab eA t_w Zw z w")


@_hook
def setup(tab, run, mem, P):
    """The springy kernel's horizontal schedule from the start and the chamber's side
    (:func:`slowfast_rob.kernel.setup`: it reads the table, ``P`` and ``mem.A`` only), with
    the phase time 0 and the wall cache."""
    h = springy_setup(tab, run, mem, P)
    return RobDState(h.th, h.hk, h.in_bar, h.side, h.leg_bar, h.leg_free, h.safe, 0.0, -INF,
                     False, 0.0, 0.0, wall.start(0.0, run))


@_hook
def energy_at(tab, run, mem, P, S, t_s):
    """``(E_p, pending work)`` at ``t_s`` of a particle riding the bar."""
    return wall.stuck_energy(1, P.vx, P.vy, wall.phase(S.tau, t_s - P.t, run.period), run)


@_hook
def next_event(tab, run, mem, P, S, tally):
    """The bar (one root search per collision and wall hit) or the next horizontal event."""
    t, _, Y, V, _, yp, _, vy, stuck, _ = P
    te = S.th - t
    side = S.side
    tau = S.tau
    wc = S.wc
    t_w = INF
    Zw = 0.0
    z = 0.0
    w = 0.0
    Yb, Vb, Ab, eA = 0.0, 0.0, 0.0, 0.0
    if stuck:
        tsep, _, _, _, _, it = wall.separation(side, tau, te, run)
        tally.iters += it
        t_ev, ev = sooner(tsep, EV_SEP, te)
    elif S.in_bar:
        Zw, z, w, t_w = chamber(tab, side, yp, vy)
        s_free = S.t_free - t
        tb = INF
        # one inlined search per event, as in the springy kernel; a slow particle's
        # catch-up search calls first_root
        search = False
        alpha = z
        beta = w
        s0 = 0.0
        if w > 0.0:
            if w * w <= mem.E2max:
                # slow: the bar may catch the particle before the wall
                s0c = max(0.0, s_free)
                s1 = min(t_w, te)
                if s0c < s1:
                    tb, Yb, Vb, Ab, eA, it, wc = wall.first_root(
                        z, w, -side, tau, s0c, s1, S.have and s0c == 0.0, Y, V, S.Ac,
                        S.eA, wc, run)
                    tally.iters += it
            if tb == INF and t_w < te:
                # after the wall: s_free no longer holds
                alpha, beta, s0 = return_leg(Zw, z, w, t_w, S.safe)
                search = s0 < te
        else:
            s0 = max(0.0, s_free)
            if not (S.have and s0 == 0.0) and z > mem.A:
                s0 = max(s0, (z - mem.A) / (-w)) if w < 0.0 else INF  # where it enters reach
            search = s0 < te
        if search:
            tb, Yb, Vb, Ab, eA, it, wc = wall.first_root_inline(
                alpha, beta, -side, tau, s0, te, S.have and s0 == 0.0, Y, V, S.Ac, S.eA, wc,
                run)
            tally.iters += it
        t_ev, ev = sooner(tb, EV_BAR, te)
    else:
        ev = EV_HOR
        t_ev = te
    return (RobDEvent(t_ev, ev, Yb, Vb, Ab, eA, t_w, Zw, z, w), P,
            RobDState(S.th, S.hk, S.in_bar, side, S.leg_bar, S.leg_free, S.safe, tau, S.t_free,
                      S.have, S.Ac, S.eA, wc))


@_hook
def apply(tab, run, mem, P, S, ev, tally):
    """Move to the event (walls folded in) and apply it."""
    t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar = P
    th, hk, in_bar, side, leg_bar, leg_free, safe, tau, t_free, have, Ac, eA, wc = S
    rest, ybot, ytop = tab.rest, tab.ybot, tab.ytop
    t_ev = ev.dt
    kind = ev.kind
    vy_in = vy
    # ------------------------------------------------ advance to the event (a horizontal
    # event's dt is th - t: the phase moves alike)
    tau = wall.phase(tau, t_ev, run.period)
    t = event_time(ev, t, th)
    have = False
    if kind == EV_BAR:
        Y = ev.Yb
        V = ev.Vb
        t_ref = tau
        yp = rest + Y
        vy = far_wall_first(ev, t_ev, vy, side, ybot, tally)
        vy, work, hit, stick = wall.hit(vy, V, ev.Ab, side, run.stick_dt)
        tally.work += work
        stuck = count_hit(hit, stick, stuck, tally)
        have = True
        Ac = ev.Ab
        eA = ev.eA
        wc = wall.hop(wc, tau, Y, V, run)
    elif stuck:
        Y, V, Ac, J3 = wall.exact(tau, run)
        eA = 0.0
        t_ref = tau
        have = True
        yp = rest + Y
        tally.work += 0.5 * (V * V - vy * vy)
        vy = V
        if kind == EV_SEP:
            stuck = False
            t_free = t + wall.free_time(J3, mem.M4)
    elif in_bar:
        zn, vy = chamber_flight(ev, t_ev, vy, side, ybot, tally)
        # behind the wall by round-off? the cached wall state bounds it unless it may
        # have moved that far
        if not (tau >= t_ref and zn - side * Y > mem.vmax * (tau - t_ref) + NEAR):
            wc, Y, V, Ac, eA = wall.at(wc, tau, run)
            t_ref = tau
            have = True
            zn = off_the_bar(zn, side, Y, tally)
        yp = rest + side * zn
    else:
        yp, vy = free_flight(yp, vy, t_ev, ybot, ytop, tally)
    skip_bar = False
    # ------------------------------------------------ the horizontal schedule
    if kind == EV_HOR:
        if hk == H_EXIT:
            stuck = False  # a ride ends where the bar does (vy = the wall's, set above)
        hk, th, in_bar = next_leg(hk, t, in_bar, leg_bar, leg_free, tally)
        if hk == H_WALL0:
            h = yp - rest
            if not (tau >= t_ref and abs(h - Y) > mem.vmax * (tau - t_ref)):
                wc, Y, V, Ac, eA = wall.at(wc, tau, run)
                t_ref = tau
                have = True
            side = 1.0 if h - Y >= 0.0 else -1.0
    if kind != EV_SEP and vy != vy_in:
        t_free = -INF  # free_time holds for the velocity the particle left the wall with
    return (Motion(t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar),
            RobDState(th, hk, in_bar, side, leg_bar, leg_free, safe, tau, t_free, have, Ac, eA,
                      wc))
