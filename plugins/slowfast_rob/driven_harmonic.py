"""Hooks of the ROB's driven kernel for a harmonic wall (a toolkit template).

A prescribed ``y(t)`` with ``y'' = -k (y - a)`` (e.g. ``A sin(Omega t)``,
:func:`slowfast.direct.toolkit.driven.harmonic`) is the springy bar of infinite mass. So
these are the springy ``rob`` kernel's hooks (:mod:`slowfast_rob.kernel`) with ``k ->
Omega^2``, the prescribed wall's collision law (:func:`wall.hit`, which books the work)
and the wall's state ``(Y, V)`` advanced by the springy bar's exact rotation
(:func:`~slowfast.direct.toolkit.advance_bar`). ``Y`` is the wall's height above the
table's rest height; the springy numerics get ``Y - a``.

The rotations' round-off would let the wall's phase random-walk away from ``y(t)``, so
every ``ANCHOR_EVENTS`` events the state is set from the motion itself at the phase time
``tau`` (``t`` modulo the period, known to ``ulp(P)``), moving a particle on the wall
with it (a few ulps). A stuck particle's ride ends where ``Y`` crosses 0
(:func:`~slowfast.direct.toolkit.separation_time`), its work ``(V_end^2 - V_start^2)/2``
booked at each event of the ride.

Bound by :func:`slowfast.direct.toolkit.driven.compile_driven` with ``wall`` (the
motion's numerics); :func:`slowfast_rob.driven.rob_driven_kernel` picks it for a harmonic
motion.
"""

from collections import namedtuple

import wall  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct import toolkit as tk
from slowfast.direct.toolkit import EV_BAR, EV_SEP, Motion
from slowfast_rob.driven import ANCHOR_EVENTS
from slowfast_rob.kernel import (
    H_EXIT,
    RobEvent,
    bar_event,
    count_hit,
    event_time,
    finish,  # noqa: F401  (the hook itself: it reads what these records hold too)
    move,
    schedule,
)
from slowfast_rob.kernel import setup as springy_setup

_hook = jit(fastmath={"contract"}, error_model="numpy", inline="always")


#: Per member: the springy kernel's schedule and chamber (:class:`slowfast_rob.kernel.
#: RobState`), the phase time ``tau`` of ``t`` and the events since the wall was last
#: set from the motion.
RobHState = namedtuple("RobHState", "th hk in_bar side leg_bar leg_free safe tau hits")


@_hook
def setup(tab, run, mem, P):
    """The springy kernel's schedule and side, at phase time 0."""
    h = springy_setup(tab, run, mem, P)
    return RobHState(h.th, h.hk, h.in_bar, h.side, h.leg_bar, h.leg_free, h.safe, 0.0, 0)


@_hook
def energy_at(tab, run, mem, P, S, t_s):
    """``(E_p, pending work)`` at ``t_s`` of a particle riding the wall."""
    _, V = tk.advance_bar(P.Y - run.wa, P.V, run.wk, t_s - P.t)
    return 0.5 * V * V, 0.5 * (V * V - P.vy * P.vy)


@_hook
def next_event(tab, run, mem, P, S, tally):
    """The springy kernel's events (:func:`slowfast_rob.kernel.bar_event`) on the wall's
    spring ``k = Omega^2`` about its centre ``a``."""
    t, _, Y, V, _, yp, _, vy, stuck, skip_bar = P
    a = run.wa
    ev = bar_event(tab, mem, S, S.th - t, Y - a, V, yp, vy, stuck, skip_bar, run.wk, run.wk, a,
                   tally)
    return RobEvent(ev.dt, ev.kind, ev.Yb + a, ev.Vb, ev.t_w, ev.Zw, ev.z, ev.w), P, S


@_hook
def apply(tab, run, mem, P, S, ev, tally):
    """Move to the event (walls folded in) and apply it."""
    t, _, Y, V, x, yp, vx, vy, stuck, skip_bar = P
    th, hk, in_bar, side, leg_bar, leg_free, safe, tau, hits = S
    t_ev = ev.dt
    kind = ev.kind
    # ------------------------------------------------ advance to the event
    tau = wall.phase(tau, t_ev, run.period)
    t = event_time(ev, t, th)
    if kind == EV_BAR:
        Y = ev.Yb
        V = ev.Vb
    else:
        U, V = tk.advance_bar(Y - run.wa, V, run.wk, t_ev)
        Y = U + run.wa
    hits += 1
    if hits >= ANCHOR_EVENTS:
        hits = 0
        Y, V, _, _ = wall.exact(tau, run)
    if stuck:
        tally.work += 0.5 * (V * V - vy * vy)
    yp, vy = move(tab, ev, t_ev, Y, yp, vy, V, stuck, in_bar, side, tally)
    skip_bar = False
    # ------------------------------------------------ apply it
    if kind == EV_BAR:
        vy, work, hit, stick = wall.hit(vy, V, -run.wk * (Y - run.wa), side, run.stick_dt)
        tally.work += work
        stuck = count_hit(hit, stick, stuck, tally)
    elif kind == EV_SEP:
        stuck = False
        skip_bar = True
    else:
        if hk == H_EXIT:
            stuck = False  # a ride ends where the bar does (vy = the wall's, set above)
        hk, th, in_bar, side = schedule(S, t, yp - tab.rest, Y, tally)
    return (Motion(t, tau, Y, V, x, yp, vx, vy, stuck, skip_bar),
            RobHState(th, hk, in_bar, side, leg_bar, leg_free, safe, tau, hits))
