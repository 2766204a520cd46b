"""The checks both check-hook templates make (springy :mod:`.hooks`, driven
:mod:`.driven_hooks`), over plain arrays and scalars.

The two templates differ only in where the bar is (advanced from the kernel's state, or
the prescribed ``y(t)``); everything else is here, inlined into each, so that the two
cannot drift apart. The gap's opening is passed in as an argument. A driven harmonic bar
``y'' = -k (y - a)`` is passed to :func:`check_flight` as a springy bar about ``rest + a``.
"""

from __future__ import annotations

import math

from ...cache import jit
from . import numerics as cn
from .records import (
    EPS,
    I_AMBIGUOUS,
    I_DRIFT_END,
    I_EVENTS,
    I_FIRST_EVENT,
    I_FIRST_KIND,
    I_FIRST_VALUE,
    I_REFLECTIONS,
    I_SCAN_ITERS,
    I_TRACE_NEXT,
    I_UNRESOLVED,
    I_WORST_BAR,
    I_WORST_DRIFT,
    I_WORST_OUTSIDE,
    I_WORST_POS,
    I_WORST_RATIO,
    I_WORST_THROAT,
    I_ZERO_DT,
    I_ZERO_RUN,
    NF,
    STALL,
    TW,
    V_BAR,
    V_ENERGY,
    V_NAN,
    V_OUTSIDE,
    V_SHADOW,
    V_STALL,
    V_THROAT,
    V_TIME,
)

_jit = jit(fastmath={"contract"}, error_model="numpy")
_inl = jit(fastmath={"contract"}, error_model="numpy", inline="always")

#: most reflections one flight may fold (a ROB leg at m = 1e-9 folds a few thousand)
MAX_REFL = 10_000_000
#: most evaluations of one bar scan
MAX_SCAN = 20_000
#: an event's position is known to a few roundings of the flight's length (``v dt`` and
#: ``dt`` itself, each to an ulp): a fast driven particle can fly 1e6 table lengths in one
#: event
FLIGHT_ULPS = 8.0
#: a particle on the bar moving at the bar's speed to this relative round-off has no
#: side yet: it leaves a prescribed wall at its top speed, which the kernel's wall and
#: the motion evaluated here can round apart by a few ulps
SAME_SPEED = 1e-12


# inlined (as ``worst``): every call passes its kind as a literal, and a called function
# would be compiled once per literal (8 kinds)
@_inl
def violate(buf, kind, nev, value):
    """Count a violation of ``kind`` at event ``nev``; the first one is kept in full."""
    buf[kind] += 1.0
    if buf[I_FIRST_EVENT] < 0.0:
        buf[I_FIRST_EVENT] = nev
        buf[I_FIRST_KIND] = kind
        buf[I_FIRST_VALUE] = value


@_inl
def worst(buf, i, value):
    if value > buf[i]:
        buf[i] = value


@_jit
def finite(a, b, c, d, e, f, g):
    return (math.isfinite(a) and math.isfinite(b) and math.isfinite(c) and math.isfinite(d)
            and math.isfinite(e) and math.isfinite(f) and math.isfinite(g))


@_inl
def initial_side(buf, segs, arcs, disks, tab, x, y, Yt):
    """``(side, side_ok)`` of the initial state, which must be inside the walls."""
    side = 1.0
    side_ok = True
    if tab.two:
        g = y - tab.rest - Yt
        side = 1.0 if g >= 0.0 else -1.0
        side_ok = abs(g) > tab.tol
    dep = cn.outside_depth(segs, arcs, disks, x, y)
    worst(buf, I_WORST_OUTSIDE, dep)
    if dep > tab.tol:
        violate(buf, V_OUTSIDE, 0.0, dep)
    return side, side_ok


@_inl
def check_flight(buf, segs, arcs, disks, tab, nev, x0, y0, vx0, vy0, stuck, d1, T, Yt, Vt,
                 k, M2, A, rest, side, side_ok):
    """The flight of duration ``T`` from ``(x0, y0)``, propagated independently through the
    fixed walls with the bar (at ``rest + Yt``, ``y_b'' = -k U'(y_b)``, ``U'`` from
    ``tab.ucoef`` as :func:`.numerics.bar_at` takes it, ``|y_b''| <= M2``, ``|y_b| <= A``)
    scanned along it. A stuck particle's flight is its horizontal motion
    only (d = 1: for the shadow's ``x``). Returns ``(px, py, pvx, pvy, side, side_ok,
    t_gap, x_gap, y_b_gap)``: the predicted state at the event and the first crossing of
    the gap's line (``t_gap < 0``: none; ``y_b_gap`` relative to ``rest``)."""
    px, py, pvx, pvy = x0, y0, vx0, vy0
    tg, xg, ybg = -1.0, 0.0, 0.0
    if stuck and not d1:
        return px, py, pvx, pvy, side, side_ok, tg, xg, ybg
    # riding the bar (d = 1): only the horizontal motion, for the shadow's x, unchecked
    (fx, fy, fvx, fvy, side, side_ok, nr, fmin, its, un, amb, tg, xg, ybg,
     capped) = cn.flight(segs, arcs, disks, tab.xmin, tab.xmax, rest, tab.two, tab.has_gap,
                         tab.gh, tab.gc, tab.gx, x0, y0, vx0, 0.0 if stuck else vy0, Yt, Vt,
                         k, M2, A, side, side_ok, T, tab.tol, tab.tol_x, not stuck, MAX_REFL,
                         MAX_SCAN, nev > 1.0, tab.ucoef)
    buf[I_REFLECTIONS] += nr
    px, pvx = fx, fvx
    if not stuck:
        py, pvy = fy, fvy
        buf[I_SCAN_ITERS] += its
        buf[I_UNRESOLVED] += un
        buf[I_AMBIGUOUS] += amb
        if fmin < 0.0:
            worst(buf, I_WORST_BAR, -fmin)
            if -fmin > tab.tol:
                violate(buf, V_BAR, nev, -fmin)
        if capped:
            violate(buf, V_SHADOW, nev, float(nr))
    return px, py, pvx, pvy, side, side_ok, tg, xg, ybg


@_inl
def check_throat(buf, tab, nev, x_gap, half_width):
    """The path crossed the gap's line at ``x_gap`` where the opening was ``half_width``."""
    margin = abs(x_gap - tab.gc) - half_width
    if margin > -tab.tol_x:
        worst(buf, I_WORST_THROAT, margin + tab.tol_x)
    if margin > tab.tol_x:
        violate(buf, V_THROAT, nev, margin)


@_inl
def check_event(buf, segs, arcs, disks, tab, nev, dt, t, t_prev, x, y, vx, vy, stuck, Yt, Vt,
                half_width, side, side_ok, predicted, px, py, pvx, pvy, d1):
    """Time, NaN, the position against the prediction, inside the walls, the particle's
    side of the bar (at ``rest + Yt``), and that a velocity change happened at a wall, the
    bar or a closed gap (``half_width``: its opening now). Returns ``(side, side_ok)``."""
    # ------------------------------------------------ time
    if not (dt >= 0.0) or t < t_prev:
        violate(buf, V_TIME, nev, dt)
    if dt == 0.0:
        buf[I_ZERO_DT] += 1.0
        buf[I_ZERO_RUN] += 1.0
        if buf[I_ZERO_RUN] == STALL + 1:
            violate(buf, V_STALL, nev, buf[I_ZERO_RUN])
    else:
        buf[I_ZERO_RUN] = 0.0
    # ------------------------------------------------ NaN
    if not finite(t, Yt, Vt, y, vy, x, vx):
        violate(buf, V_NAN, nev, 0.0)
    # ------------------------------------------------ the independent propagation
    if predicted:
        err = abs(y - py)
        dist = abs(pvy) * dt
        if not d1:
            err = max(err, abs(x - px))
            dist = math.hypot(pvx, pvy) * dt
        worst(buf, I_WORST_POS, err)
        if not (err <= tab.tol_pos + FLIGHT_ULPS * EPS * dist):
            violate(buf, V_SHADOW, nev, err)
    # ------------------------------------------------ inside the walls
    dep = cn.outside_depth(segs, arcs, disks, x, y)
    worst(buf, I_WORST_OUTSIDE, dep)
    if not (dep <= tab.tol):
        violate(buf, V_OUTSIDE, nev, dep)
    # ------------------------------------------------ the bar
    if tab.xmin + tab.tol_x <= x <= tab.xmax - tab.tol_x and not stuck:
        g = y - tab.rest - Yt
        if tab.two and not side_ok:
            if abs(g) > tab.tol:
                side = 1.0 if g > 0.0 else -1.0
                side_ok = True
            elif abs(vy - Vt) > SAME_SPEED * max(abs(vy), abs(Vt)):
                # on the bar: the side it moves away to
                side = 1.0 if vy > Vt else -1.0
                side_ok = True
        if side_ok or not tab.two:
            gs = side * g if tab.two else g
            if gs < 0.0:
                worst(buf, I_WORST_BAR, -gs)
                if -gs > tab.tol:
                    violate(buf, V_BAR, nev, -gs)
    # ------------------------------------------------ a velocity change needs a wall
    if predicted and not stuck:
        changed = vy != pvy or ((not d1) and vx != pvx)
        at_bar = (tab.xmin - tab.tol_x <= x <= tab.xmax + tab.tol_x
                  and abs(y - tab.rest - Yt) <= tab.tol)
        if changed and not at_bar:
            at_gap = tab.has_gap and abs(y - tab.gh) <= tab.tol and \
                abs(x - tab.gc) >= half_width - tab.tol_x
            if not at_gap:
                wd = cn.wall_distance(segs, arcs, disks, x, y)
                if not (wd <= tab.tol_pos):
                    violate(buf, V_SHADOW, nev, wd)
    return side, side_ok


@_inl
def flight_to_event(buf, segs, arcs, disks, tab, P, S, dt, Yt, Vt, k, M2, A, rest):
    """The flight from ``P`` to the kernel's next event ``dt`` later, checked (the bar at
    ``rest + Yt`` now, as :func:`check_flight` takes it); ``S`` the check hooks' shadow.
    Returns ``(px, py, pvx, pvy, side, side_ok, ok, t_gap, x_gap, y_b_gap)``: the
    prediction at the event (``ok``: one was made) and the gap crossing."""
    d1 = tab.d == 1
    x0 = S.sx if d1 else P.x
    vx0 = S.svx if d1 else P.vx
    side = S.side
    side_ok = S.side_ok
    px, py, pvx, pvy = x0, P.y, vx0, P.vy
    tg, xg, ybg = -1.0, 0.0, 0.0
    ok = False
    if dt >= 0.0:
        T = max(min(dt, tab.t_end - P.t), 0.0)
        px, py, pvx, pvy, side, side_ok, tg, xg, ybg = check_flight(
            buf, segs, arcs, disks, tab, S.nev + 1.0, x0, P.y, vx0, P.vy, P.stuck, d1, T, Yt,
            Vt, k, M2, A, rest, side, side_ok)
        ok = dt == T and not P.stuck
    return px, py, pvx, pvy, side, side_ok, ok, tg, xg, ybg


@_inl
def at_event(buf, segs, arcs, disks, tab, P2, S, dt, Yt, Vt, half_width, tally):
    """The checks at the event the kernel just applied (:func:`check_event`) and the
    trace; the bar at ``rest + Yt``. Returns ``(nev, x, vx, side, side_ok)``: the event's
    index and the particle's horizontal state (the shadow's for d = 1)."""
    nev = S.nev + 1.0
    d1 = tab.d == 1
    x = S.px if d1 else P2.x
    vx = S.pvx if d1 else P2.vx
    side, side_ok = check_event(buf, segs, arcs, disks, tab, nev, dt, P2.t, S.t_prev, x, P2.y,
                                vx, P2.vy, P2.stuck, Yt, Vt, half_width, S.side, S.side_ok,
                                S.ok, S.px, S.py, S.pvx, S.pvy, d1)
    trace(buf, tab, nev, P2.t, x, P2.y, vx, P2.vy, Yt, Vt, tally, P2.stuck)
    return nev, x, vx, side, side_ok


@_inl
def check_energy(buf, tab, nev, err):
    """``err``: the energy's relative error after ``nev`` events (signed), against the
    bound ``e0 + e1 sqrt(nev)``."""
    rel = abs(err)
    ratio = rel / (tab.e0 + tab.e1 * math.sqrt(nev))
    worst(buf, I_WORST_DRIFT, rel)
    worst(buf, I_WORST_RATIO, ratio)
    if not (ratio <= 1.0):
        violate(buf, V_ENERGY, nev, rel)
    buf[I_DRIFT_END] = err
    buf[I_EVENTS] = nev


@_inl
def trace(buf, tab, nev, t, x, y, vx, vy, Yt, Vt, tally, stuck):
    """The event into the member's trace ring."""
    if tab.trace > 0:
        j = int(buf[I_TRACE_NEXT])
        b = NF + TW * (j % tab.trace)
        row = (nev, t, x, y, vx, vy, Yt, Vt, float(tally.bar), float(tally.wall),
               float(tally.arc), float(tally.disk), float(tally.gap), float(tally.stick),
               1.0 if stuck else 0.0)  # records.TRACE_FIELDS
        for i, v in enumerate(row):
            buf[b + i] = v
        buf[I_TRACE_NEXT] = j + 1


__all__ = ["MAX_REFL", "MAX_SCAN", "at_event", "check_energy", "check_event", "check_flight",
           "check_throat", "finite", "flight_to_event", "initial_side", "trace", "violate",
           "worst"]
