"""ROB-specialised direct kernel, written on :mod:`slowfast.direct.toolkit`.

The hooks (``setup``, ``next_event``, ``apply``, ``finish``) bound into the toolkit's
event loop, and the table record (:func:`rob_record`) and frame (:func:`rob_frame`) that
the plugin's :class:`~slowfast.direct.kernels.Kernel` names.

In the ROB the horizontal speed never changes, so the times of reaching the bar's free
end ``x = lam`` and the end walls are known in closed form (four legs per horizontal
period) and the vertical motion is 1D:

* away from the bar (``x > lam``) a leg is one fold of a triangle wave (its wall bounces
  counted, not stepped through);
* beside the bar, in the chamber on side ``s`` (``+1`` above, ``-1`` below), write
  ``z = s (y_p - rest)``: the wall is at ``Z``, the bar at ``s y_b(t)``. A particle moving
  away faster than the bar can ever move (``w^2 > v_b^2 + k y_b^2``) is not caught before
  the wall and comes back along ``z = 2 Z - z_0 - w t``, so the next collision is the
  first root of ``f(t) = (2 Z - z_0) - w t - s y_b(t)``, found by the toolkit's
  conservative advancement (no collision missed). The search starts at the collision
  where the bar can never reach the wall, else at the wall.

The collision law, sticking, samples and counters are the toolkit's (a sticking episode
ends when ``y_b`` crosses 0 or the particle leaves the bar; the end wall ``x = 0`` only
flips ``v_x``); the bar is kept at the current time (``t_ref = t``). Results differ from
the generic kernel's by round-off (it steps ``x`` event by event), amplified by the
dynamics.
"""

from __future__ import annotations

import math
from collections import namedtuple

import numpy as np

from slowfast.cache import jit
from slowfast.direct import toolkit as tk
from slowfast.direct.toolkit import EV_BAR, EV_SEP, EV_USER, INF, Motion
from slowfast.errors import ParameterError

_jit = jit(fastmath={"contract"}, error_model="numpy")
_hook = jit(fastmath={"contract"}, error_model="numpy", inline="always")

#: this module, as the toolkit binds it
HOOKS = "slowfast_rob.kernel"
#: the next horizontal event: the end wall at x0, leaving the bar's span, the far wall,
#: entering the bar's span
H_WALL0, H_EXIT, H_WALL1, H_ENTRY = range(4)
#: a horizontal event comes first
EV_HOR = EV_USER

#: The ROB's table: spring ``k``, ``d = 1``, bar rest height ``rest`` between the walls
#: ``ybot`` and ``ytop``; the end wall at ``x0``, the bar's free end at ``xb``, the far
#: wall at ``x1`` (mirrored so that the bar hangs from ``x0``).
RobTable = namedtuple("RobTable", "k d rest ybot ytop x0 xb x1")
#: Per member: the next horizontal event (time ``th``, kind ``hk``), beside the bar or
#: not, the chamber's side, the legs' durations, and whether the bar can never reach
#: either wall (then a return-leg search may start at the collision).
RobState = namedtuple("RobState", "th hk in_bar side leg_bar leg_free safe")
#: The next event, and the chamber's wall ``Zw`` on the way (reached after ``t_w``) with
#: the mirrored height ``z`` and speed ``w`` it was found from.
RobEvent = namedtuple("RobEvent", "dt kind Yb Vb t_w Zw z w")


@_jit
def fold(yp, vy, dt, ybot, ytop):
    """Free vertical motion between the walls over ``dt``: ``(y, v_y, bounces, hit_bottom)``."""
    hh = ytop - ybot
    zz = (yp - ybot) + vy * dt if vy >= 0.0 else (ytop - yp) - vy * dt
    n = math.floor(zz / hh)
    r = zz - n * hh
    if r < 0.0:
        n -= 1.0
        r += hh
    elif r > hh:
        n += 1.0
        r -= hh
    if n < 0.0:  # round-off at the start
        n = 0.0
        r = 0.0
    odd = (n % 2.0) == 1.0
    if vy >= 0.0:
        y = ytop - r if odd else ybot + r
        bottom = n >= 2.0
    else:
        y = ybot + r if odd else ytop - r
        bottom = n >= 1.0
    if y < ybot:
        y = ybot
    elif y > ytop:
        y = ytop
    return y, -vy if odd else vy, int(n), bottom


# ---------------------------------------------------------------------- shared with the
# driven hooks (slowfast_rob.driven_hooks, .driven_harmonic)
@_hook
def far_wall_first(ev, t_ev, vy, side, ybot, tally):
    """``v_y`` at a bar collision that the chamber's far wall came before (``ev.t_w``),
    the bounce counted."""
    if ev.t_w <= t_ev:
        tally.wall += 1
        vy = -vy
        if side < 0.0 and ybot < tally.min_y:
            tally.min_y = ybot
    return vy


@_hook
def chamber_flight(ev, t_ev, vy, side, ybot, tally):
    """``(z, v_y)`` after a flight in the bar's chamber that met no bar: ``z`` the height
    beyond the rest height on the particle's side, the far wall folded in and ``z`` kept
    inside it (``tally.max_violation``: by how much it was not)."""
    Zw = ev.Zw
    if ev.t_w <= t_ev:
        tally.wall += 1
        vy = -vy
        zn = 2.0 * Zw - ev.z - ev.w * t_ev
        if side < 0.0 and ybot < tally.min_y:
            tally.min_y = ybot
    else:
        zn = ev.z + ev.w * t_ev
    if zn > Zw:
        tally.max_violation = max(tally.max_violation, zn - Zw)
        zn = Zw
    return zn, vy


@_hook
def off_the_bar(zn, side, Y, tally):
    """``z`` kept on the particle's side of the bar at ``Y`` (round-off)."""
    g = zn - side * Y
    if g < 0.0:
        tally.max_violation = max(tally.max_violation, -g)
        zn = side * Y
    return zn


@_hook
def free_flight(yp, vy, t_ev, ybot, ytop, tally):
    """``(y, v_y)`` after a flight beside the bar's span, the walls folded in and counted."""
    yp, vy, nb, bottom = fold(yp, vy, t_ev, ybot, ytop)
    tally.wall += nb
    if bottom and ybot < tally.min_y:
        tally.min_y = ybot
    return yp, vy


@_hook
def next_leg(hk, t, in_bar, leg_bar, leg_free, tally):
    """After the horizontal event ``hk`` at ``t``: ``(hk, th, in_bar)`` of the next one,
    the end walls counted. The caller ends a ride where the span ends (``hk == H_EXIT``
    before) and sets the side where it begins (``H_WALL0`` after)."""
    if hk == H_WALL0:
        tally.wall += 1
        return H_EXIT, t + leg_bar, in_bar
    if hk == H_EXIT:
        return H_WALL1, t + leg_free, False
    if hk == H_WALL1:
        tally.wall += 1
        return H_ENTRY, t + leg_free, in_bar
    return H_WALL0, t + leg_bar, True


@_hook
def chamber(tab, side, yp, vy):
    """``(Zw, z, w, t_w)`` beside the bar, mirrored to the particle's side: the chamber's
    fixed wall, the particle's height and speed (``z = side (y_p - rest)``, ``w = side v_y``),
    and when it reaches the wall (``INF`` moving towards the bar)."""
    Zw = tab.ytop - tab.rest if side > 0.0 else tab.rest - tab.ybot
    z = side * (yp - tab.rest)
    w = side * vy
    return Zw, z, w, (Zw - z) / w if w > 0.0 else INF


@_hook
def return_leg(Zw, z, w, t_w, safe):
    """``(alpha, beta, t0)`` of the search after the wall: the path comes back along
    ``z = alpha + beta t``, searched from the collision itself where the bar can never
    reach the wall (``safe``), else from the wall."""
    return 2.0 * Zw - z, -w, 0.0 if safe else t_w


@_hook
def event_time(ev, t, th):
    """The time at the event: the horizontal one's own ``th`` (the schedule stays exact,
    not summed up from ``dt``)."""
    return th if ev.kind == EV_HOR else t + ev.dt


@_hook
def count_hit(hit, stick, stuck, tally):
    """Whether the particle is stuck after a bar collision, the collision (``hit``: it met
    the bar) and a sticking episode it begins (``stick``) counted."""
    tally.bar += hit
    if stick:
        tally.stick += 1
    return stuck or stick


@_hook
def sooner(t_ev, ev, te):
    """``(t, kind)``: the event ``ev`` after ``t_ev`` if it comes before the horizontal one
    (after ``te``), else that one."""
    if t_ev < te:
        return t_ev, ev
    return te, EV_HOR


@_hook
def setup(tab, run, mem, P):
    """The horizontal schedule from the start and the chamber's side."""
    x0, xb, x1 = tab.x0, tab.xb, tab.x1
    x = P.x
    vx = P.vx
    u_h = abs(vx)
    leg_bar = (xb - x0) / u_h if u_h > 0.0 else INF
    leg_free = (x1 - xb) / u_h if u_h > 0.0 else INF
    in_bar = x <= xb
    if u_h == 0.0:
        th = INF
        hk = H_WALL0
    elif in_bar:
        if vx < 0.0:
            th = (x - x0) / u_h
            hk = H_WALL0
        else:
            th = (xb - x) / u_h
            hk = H_EXIT
    elif vx > 0.0:
        th = (x1 - x) / u_h
        hk = H_WALL1
    else:
        th = (x - xb) / u_h
        hk = H_ENTRY
    side = 1.0 if P.y >= tab.rest + P.Y else -1.0
    safe = tab.ytop - tab.rest > mem.A and tab.rest - tab.ybot > mem.A
    return RobState(th, hk, in_bar, side, leg_bar, leg_free, safe)


@_hook
def bar_event(tab, mem, S, te, Y, V, yp, vy, stuck, skip_bar, k, ks, a, tally):
    """The bar (one root search per collision and wall hit) or the next horizontal event,
    ``te`` from now, on a harmonic bar ``y_b'' = -k (y_b - a)`` at ``(Y + a, V)`` (``ks``
    while a particle rides it): the springy bar (``a = 0``) and a prescribed harmonic
    wall (:mod:`slowfast_rob.driven_harmonic`). ``Yb`` is returned centred, ``y_b - a``."""
    side = S.side
    t_w = INF
    Zw = 0.0
    z = 0.0
    w = 0.0
    Yb = 0.0
    Vb = 0.0
    if stuck:
        t_ev, ev = sooner(tk.separation_time(Y, V, ks), EV_SEP, te)
    elif S.in_bar:
        Zw, z, w, t_w = chamber(tab, side, yp, vy)
        tb = INF
        # one search per event at one (inlined) call site: the return leg after the wall
        # or the approach to the bar
        search = False
        alpha = z
        beta = w
        t0 = 0.0
        if w > 0.0:
            if not skip_bar and w * w <= mem.E2max:
                # slow: the bar may catch the particle before the wall
                tb, Yb, Vb, it = tk.first_root_b(z - side * a, w, -side, Y, V, k, mem.M2,
                                                 mem.M3, 0.0, min(t_w, te))
                tally.iters += it
            if tb == INF and t_w < te:
                search = True
                alpha, beta, t0 = return_leg(Zw, z, w, t_w, S.safe)
        elif not skip_bar:
            search = True
        if search:
            tb, Yb, Vb, it = tk.first_root_inline(alpha - side * a, beta, -side, Y, V, k,
                                                  mem.M2, mem.M3, t0, te)
            tally.iters += it
        t_ev, ev = sooner(tb, EV_BAR, te)
    else:
        ev = EV_HOR
        t_ev = te
    return RobEvent(t_ev, ev, Yb, Vb, t_w, Zw, z, w)


@_hook
def next_event(tab, run, mem, P, S, tally):
    """The bar (one root search per collision and wall hit) or the next horizontal event."""
    t, _, Y, V, _, yp, _, vy, stuck, skip_bar = P
    return (bar_event(tab, mem, S, S.th - t, Y, V, yp, vy, stuck, skip_bar, run.k, run.ks, 0.0,
                      tally), P, S)


@_hook
def finish(tab, run, mem, P, S, ev, tally, t_end):
    """Count the boundary hits of the last stretch that come before ``t_end``."""
    if P.stuck:
        return
    if S.in_bar:
        if P.t + ev.t_w <= t_end:
            tally.wall += 1
    else:
        _, _, nb, _ = fold(P.y, P.vy, t_end - P.t, tab.ybot, tab.ytop)
        tally.wall += nb


@_hook
def move(tab, ev, t_ev, Y, yp, vy, V, stuck, in_bar, side, tally):
    """``(y, v_y)`` at the event, the bar (or wall) there at ``(Y, V)``: on it at a
    collision or riding it, else the flight's walls folded in."""
    if ev.kind == EV_BAR:
        return tab.rest + Y, far_wall_first(ev, t_ev, vy, side, tab.ybot, tally)
    if stuck:
        return tab.rest + Y, V
    if in_bar:
        zn, vy = chamber_flight(ev, t_ev, vy, side, tab.ybot, tally)
        return tab.rest + side * off_the_bar(zn, side, Y, tally), vy
    return free_flight(yp, vy, t_ev, tab.ybot, tab.ytop, tally)


@_hook
def schedule(S, t, h, Y, tally):
    """``(hk, th, in_bar, side)`` after the horizontal event at ``t``: the next one, and
    where the bar's span begins the particle's side (at ``h`` above the rest, the bar at
    ``Y``)."""
    hk, th, in_bar = next_leg(S.hk, t, S.in_bar, S.leg_bar, S.leg_free, tally)
    side = S.side
    if hk == H_WALL0:
        side = 1.0 if h - Y >= 0.0 else -1.0
    return hk, th, in_bar, side


@_hook
def apply(tab, run, mem, P, S, ev, tally):
    """Move to the event (walls folded in) and apply it."""
    t, _, Y, V, x, yp, vx, vy, stuck, skip_bar = P
    th, hk, in_bar, side, leg_bar, leg_free, safe = S
    t_ev = ev.dt
    kind = ev.kind
    # ------------------------------------------------ advance to the event
    t = event_time(ev, t, th)
    if kind == EV_BAR:
        Y = ev.Yb
        V = ev.Vb
    else:
        Y, V = tk.advance_bar(Y, V, run.ks if stuck else run.k, t_ev)
    yp, vy = move(tab, ev, t_ev, Y, yp, vy, V, stuck, in_bar, side, tally)
    skip_bar = False
    # ------------------------------------------------ apply it
    if kind == EV_BAR:
        vy, V, hit, stick = tk.bar_hit(vy, V, Y, side, run.k, run.m, run.cm, run.stick_dt,
                                       run.frozen)
        stuck = count_hit(hit, stick, stuck, tally)
    elif kind == EV_SEP:
        stuck = False
        skip_bar = True
        vy = V
    else:
        if hk == H_EXIT and stuck:
            stuck = False
            vy = V
        hk, th, in_bar, side = schedule(S, t, yp - tab.rest, Y, tally)
    return (Motion(t, t, Y, V, x, yp, vx, vy, stuck, skip_bar),
            RobState(th, hk, in_bar, side, leg_bar, leg_free, safe))


# ---------------------------------------------------------------------- Python side
def rob_record(packed) -> RobTable:
    """The kernel's record of a packed ROB-shaped table, or :class:`ParameterError`.

    ROB-shaped: ``d = 1``, no arcs, disks or gaps, four segments forming an
    axis-aligned rectangle, and a two-sided bar that starts at one end wall and ends
    inside. A bar that hangs from the right wall is mirrored into the record (the kernel
    then runs in ``x -> x_0 + x_1 - x``, :func:`rob_frame`).
    """
    segs, bar = packed.segs, packed.bar
    why = None
    if packed.d != 1:
        why = "d != 1"
    elif packed.arcs.shape[0] or packed.disks.shape[0] or packed.gap is not None:
        why = "it has arcs, disks or a sliding gap"
    elif not bar.two_sided:
        why = "its bar is one-sided"
    elif segs.shape[0] != 4:
        why = "it does not have exactly four walls"
    if why is None:
        xs = np.concatenate([segs["ax"], segs["bx"]])
        ys = np.concatenate([segs["ay"], segs["by"]])
        xa, xz, ya, yz = xs.min(), xs.max(), ys.min(), ys.max()
        sides = set()
        for s in segs:
            if s["ay"] == s["by"] and {s["ax"], s["bx"]} == {xa, xz} and s["ay"] in (ya, yz):
                sides.add(("h", s["ay"]))
            elif s["ax"] == s["bx"] and {s["ay"], s["by"]} == {ya, yz} and s["ax"] in (xa, xz):
                sides.add(("v", s["ax"]))
        bx0, bx1, rest = bar.x_min, bar.x_max, bar.rest_height
        if len(sides) != 4:
            why = "its walls are not an axis-aligned rectangle"
        elif not ya < rest < yz:
            why = "the bar's rest height is outside the rectangle"
        elif bx0 == xa and bx1 < xz:
            return RobTable(float(packed.k), 1, float(rest), float(ya), float(yz), float(xa),
                            float(bx1), float(xz))
        elif bx1 == xz and bx0 > xa:
            return RobTable(float(packed.k), 1, float(rest), float(ya), float(yz), float(xa),
                            float(xa + xz - bx0), float(xz))
        else:
            why = "the bar does not hang from an end wall"
    raise ParameterError(f"the 'rob' direct kernel needs a ROB-shaped table: {why}; "
                         "use kernel='generic'")


def rob_frame(packed, tab: RobTable, x: np.ndarray, vx: np.ndarray):
    """``(x, v_x)`` mirrored where the bar hangs from the right wall (else ``None``)."""
    if packed.bar.x_min == tab.x0:
        return None
    return tab.x0 + tab.x1 - x, -vx


__all__ = ["HOOKS", "RobEvent", "RobState", "RobTable", "bar_event", "chamber",
           "chamber_flight", "count_hit", "event_time", "far_wall_first", "fold",
           "free_flight", "move", "next_leg", "off_the_bar", "return_leg", "rob_frame",
           "rob_record", "schedule"]
