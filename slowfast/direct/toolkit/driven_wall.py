"""Numerics of a driven wall (a template: bound per motion, never imported as itself).

:func:`slowfast.direct.toolkit.driven.wall_module` copies this module with the line
``import wallfn  # slowfast: bind`` bound to a generated module of the prescribed
motion ``y(t)`` (:func:`slowfast.direct.toolkit.driven.motion_functions`):
``w4(tau, mp) -> (y, y', y'', y''')`` and ``w1(tau, mp) -> y``, with the common
subexpressions shared (``sin(9 t)`` is computed once for ``y`` and ``y''``). Driven
hooks bind the result as ``wall``. ``mp`` is the motion's constants as a tuple (it
stays in registers); ``tau`` is the *phase time*, the absolute time reduced modulo the
motion's period (:func:`phase`), so the wall is evaluated to ``ulp(P)``.

Contracts (those of :mod:`slowfast.direct.toolkit.numerics`, for a prescribed wall):

* :func:`first_root` finds the FIRST root of ``f(s) = alpha + beta s + gamma y(tau0 + s)``
  by conservative advancement: every step is a proven lower bound of the distance to
  the first root, from ``|f''| <= |gamma| M2`` globally and the cubic remainder with
  ``|f'''| <= |gamma| M3`` on the step's own interval (the bounds of the motion,
  :meth:`slowfast.driven.motion.Motion.derivative_bound`). No collision is missed,
  slow particles and grazing hits included. The wall is evaluated at every step; at
  the accepted root, when the last step ``h`` is so short that the Taylor polynomial of
  degree 3 from the last evaluation is exact to round-off (``M4 h^3/6`` below
  ``2^-53 vmax``), it is used instead of a last evaluation (a fast particle's collision
  then costs one or two evaluations of the motion).
* :func:`hit`: the wall does not recoil; ``v -> 2 V - v`` if approaching, and the work
  done is the impulse times the wall's velocity, ``2 V (V - v)``, computed apart from
  the new velocity (so that bookkeeping tests the velocities). A particle left resting
  on a wall that accelerates into it (the next bounce within ``stick_dt``) *sticks*:
  it rides the wall (``v_y = y'(t)``) until the wall's acceleration towards it vanishes
  (:func:`separation`), it leaves the wall's span, or a fixed wall turns it
  (:func:`stick_event`); the ride's work ``(V_end^2 - V_start^2)/2`` is booked.
"""

import math

import wallfn  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct.toolkit.numerics import INF, MAX_ITER, TOL
from slowfast.direct.toolkit.records import EV_EXIT, EV_SEG, EV_SEP

_jit = jit(fastmath={"contract"}, error_model="numpy")

#: the degree-3 Taylor step replaces an evaluation when its error is below this times vmax
TAYLOR = 2.0 ** -53


@_jit
def constants(mparr):
    """The motion's constants as a tuple (from the array ``mparr``)."""
    return wallfn.pack(mparr)


@_jit
def at(tau, mp):
    """``(y, y', y'', y''')`` at phase time ``tau``."""
    return wallfn.w4(tau, mp)


@_jit
def y_at(tau, mp):
    """``y`` at phase time ``tau``."""
    return wallfn.w1(tau, mp)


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
def first_root(alpha, beta, gamma, tau0, s0, s1, have, Y, V, A2, J3, eA, M2, M3, M4, vmax,
               mp):
    """First root in ``[s0, s1)`` of ``f(s) = alpha + beta s + gamma y(tau0 + s)``.

    ``have``: ``(Y, V, A2, J3)`` are ``y .. y'''`` at ``tau0 + s0`` already (``A2`` known to
    ``eA``), else they are evaluated. Returns ``(s, Y, V, A2, J3, eA, iterations)`` at the
    root (``s = inf``, the last values, if ``f`` stays positive on ``[s0, s1)``);
    ``f >= 0`` at ``s0`` is assumed (round-off below 0 counts as touching). See the module
    docstring; the steps are those of :func:`slowfast.direct.toolkit.first_root_b` with
    the wall's own curvature ``gamma y''`` in place of the spring's.
    """
    ag = abs(gamma)
    Mg = ag * M2
    M3g = ag * M3
    s = s0
    if not have:
        Y, V, A2, J3 = wallfn.w4(tau0 + s, mp)
        eA = 0.0
    fresh = not have  # (Y .. J3) evaluated in this search, so Taylor may extend them
    it = 0
    while it < MAX_ITER:
        it += 1
        f = alpha + beta * s + gamma * Y
        fp = beta + gamma * V
        f2 = gamma * A2
        if f < 0.0:
            f = 0.0  # round-off: the particle touches the wall
        accept = False
        if fp < 0.0:
            if f <= TOL:
                return s, Y, V, A2, J3, eA, it
            a = -fp
            lin = f / a
            if Mg == 0.0:
                step = lin
            else:
                # local curvature bound on [s, s + 2 lin]: -f'' + M3 T/3, within [0, Mg]
                Mq = M3g * (2.0 / 3.0) * lin - f2 + ag * eA
                if Mq > Mg:
                    Mq = Mg
                elif Mq < 0.0:
                    Mq = 0.0
                e = 0.5 * Mq * lin / a
                if e < 1e-4:
                    step = lin * (1.0 - e)
                else:
                    step = 2.0 * f / (a + math.sqrt(a * a + 2.0 * Mq * f))
            # at s + step, f <= f - a step + Mg step^2/2 and f' <= -a + Mg step
            accept = f - a * step + 0.5 * Mg * step * step <= TOL and a > Mg * step
        else:
            if Mg == 0.0:
                return INF, Y, V, A2, J3, eA, it
            step = (fp + math.sqrt(fp * fp + 2.0 * Mg * f)) / Mg
            f2s = f2 - ag * eA
            if f2s > 0.0 and M3g > 0.0:
                step = max(step, 3.0 * f2s / M3g)
        if s + step == s:
            # no representable progress: exact contact; report a touch, the kernel decides
            return s, Y, V, A2, J3, eA, it
        s += step
        if s >= s1:
            return INF, Y, V, A2, J3, eA, it
        h = step
        if accept and fresh and M4 * h * h * h <= TAYLOR * vmax:
            # degree-3 Taylor from the last evaluation: y to M4 h^4/24, y' to M4 h^3/6
            Y = Y + h * (V + h * (0.5 * A2 + h * (J3 * (1.0 / 6.0))))
            V = V + h * (A2 + 0.5 * h * J3)
            A2 = A2 + h * J3
            eA = eA + 0.5 * M4 * h * h
            return s, Y, V, A2, J3, eA, it
        Y, V, A2, J3 = wallfn.w4(tau0 + s, mp)
        eA = 0.0
        fresh = True
        if accept:
            return s, Y, V, A2, J3, eA, it
    return s, Y, V, A2, J3, eA, it


@_jit
def hit(vy, V, A2, side, stick_dt):
    """The particle meets the wall (velocity ``V``, acceleration ``A2``) from side ``side``.

    Returns ``(vy, work, collided, stuck)``: ``vy -> 2 V - vy`` if approaching, with the
    work ``2 V (V - vy)`` (impulse times wall velocity); then the sticking test (the wall
    accelerates into a particle whose next bounce would come within ``stick_dt``), in
    which case the particle takes the wall's velocity and that work is booked too.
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
    """After separation (``y''`` crosses 0, relative velocity 0), the gap to the wall is at
    least ``|y'''| s^3/6 - M4 s^4/24``: positive for ``s < 4 |y'''|/M4``. A bar search may
    start at half that time (``2 |y'''|/M4``) without missing a root."""
    return 2.0 * abs(J3) / M4 if M4 > 0.0 else INF


@_jit
def separation(side, tau0, s1, M4, M2, mp):
    """First ``s`` in ``(0, s1)`` where the wall's acceleration towards the particle,
    ``g = side y''``, reaches 0 (a stuck particle separates there), by conservative
    advancement with ``|g''| <= M4``. Returns ``(s, Y, V, A2, J3, iterations)``
    (``s = inf`` if none before ``s1``)."""
    s = 0.0
    Y, V, A2, J3 = wallfn.w4(tau0, mp)
    tol = TOL * max(M2, 1e-300)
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
        Y, V, A2, J3 = wallfn.w4(tau0 + s, mp)
    return s, Y, V, A2, J3, it


@_jit
def stick_event(segs, x, vx, tau, rest, xmin, xmax, side, M2, M3, M4, vmax, mp):
    """Next event of a particle riding the wall (at ``rest + y``, moving with ``vx``):
    ``(s, EV_SEP | EV_EXIT | EV_SEG, segment, iterations)``: separation
    (:func:`separation`), leaving the wall's span ``[xmin, xmax]``, or a fixed segment
    (found by :func:`first_root` on the ridden path)."""
    te = INF
    if vx > 0.0:
        te = (xmax - x) / vx
    elif vx < 0.0:
        te = (xmin - x) / vx
    t_ev, _, _, _, _, n_iter = separation(side, tau, te, M4, M2, mp)
    ev = EV_SEP
    if not t_ev < te:
        t_ev = te
        ev = EV_EXIT
    idx = -1
    for s_i in range(segs.shape[0]):
        nx = segs[s_i].nx
        ny = segs[s_i].ny
        al = nx * (x - segs[s_i].ax) + ny * (rest - segs[s_i].ay)
        be = nx * vx
        if ny == 0.0:
            ts = al / (-be) if be < 0.0 else INF
            if not ts > 0.0:
                ts = INF
        else:
            ts, _, _, _, _, _, it = first_root(al, be, ny, tau, 0.0, t_ev, False, 0.0, 0.0,
                                               0.0, 0.0, 0.0, M2, M3, M4, vmax, mp)
            n_iter += it
        if ts < t_ev:
            t_ev = ts
            ev = EV_SEG
            idx = s_i
    return t_ev, ev, idx, n_iter


@_jit
def stick_end(segs, ev, idx, vx, V):
    """Apply a ride's event with the wall's velocity ``V`` there: ``(still stuck, vx, vy)``.

    A segment that only flips ``vx`` keeps the particle on the wall; one that changes
    ``vy`` ends the ride (specular reflection of ``(vx, V)``); separation and leaving
    the span end it with ``vy = V``.
    """
    if ev == EV_SEG:
        s = segs[idx]
        f = (s.nx * vx + s.ny * V) * s.two_nn
        vx2 = vx - f * s.nx
        vy2 = V - f * s.ny
        if abs(vy2 - V) > 0.0:
            return False, vx2, vy2
        return True, vx2, V
    return False, vx, V


@_jit
def stuck_energy(d, vx, vy, tau, mp):
    """``(E_p, pending work)`` of a particle riding the wall at phase time ``tau`` (``vy``:
    its velocity at the ride's last event, up to which the work is booked)."""
    _, V, _, _ = wallfn.w4(tau, mp)
    e = 0.5 * V * V
    if d == 2:
        e += 0.5 * vx * vx
    return e, 0.5 * (V * V - vy * vy)
