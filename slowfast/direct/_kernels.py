"""Compiled event loop of the springy billiard: plain arrays and scalars only.

Why this shape: every table reduces to the arrays of :meth:`Table.pack`, so one
compiled loop runs the ROB, the stadium and the mushroom; each ensemble member is
independent, so members run in parallel (``numba.prange``).

Contracts
---------
* Every collision-time routine returns the first strictly positive time or
  ``inf``. Only the engine (:func:`_relocate`) repairs floating-point drift: after
  an event that leaves the particle within ``1e-13`` of a second wall (a corner;
  :func:`_near_wall` tests that without branches) it pushes a particle that
  round-off left outside a wall back onto it, and reflects it there if it is still
  moving out (a simultaneous corner hit). The wall just reflected from needs no
  repair: the particle moves inward from it. The single exception is the bar
  routine, which returns ``0`` when the particle already touches the bar and moves
  into it (the engine then collides at once).
* The bar ``y_b`` is harmonic, ``y_b'' = -k y_b``, advanced exactly (rotation by
  ``cos``/``sin(omega dt)/omega``; Taylor polynomials of degree 2 to 14 by the size
  of ``omega dt`` below 0.3, exact to round-off and much cheaper than libm, see
  :func:`rot`). The generic loop advances it only when an event needs it.
* Bar collision times: :func:`first_root_b` finds the FIRST root of
  ``f(t) = alpha + beta t + gamma y_b(t)`` (``f >= 0`` now) by conservative
  advancement. With ``M`` a bound of ``|f''|`` (``|gamma| k A``, ``A`` a bound of the
  bar's amplitude), ``f(s + t) >= f(s) + f'(s) t - M t^2/2``; the first positive root
  of that quadratic is a lower bound of the first root of ``f``, so stepping to it
  can never jump over a root: no collision is missed, for slow particles, grazing
  hits and corners alike, with no fixed time step. With ``|f'''| <= |gamma| k
  sqrt(k y^2 + v^2)`` a local curvature bound on the step's own interval is tighter
  (approaching particles), and when ``f'(s) >= 0`` and the bar's curvature separates
  (``f''(s) > 0``) the cubic bound gives a longer safe step. Near a simple root the
  steps converge quadratically; the root is accepted when ``f <= TOL`` and the
  particle approaches. The kernels take the bounds once per member from its
  conserved total energy (``v_b^2 + k y_b^2 <= 2 E``), valid whatever the bar's
  share; :func:`first_root` takes them from the bar's own energy.
* Collision law (SPEC 5) as an impulse on the relative velocity ``u = v_p - v_b``:
  ``u -> -u`` to one unbiased rounding (see :func:`collide`), so the energy
  ``(1+m) V^2/2 + m u^2/(2(1+m))`` (``V`` the centre-of-mass velocity) only takes
  unbiased round-off per collision: a random walk, not a trend (tests, benchmark).
  Fixed-wall reflections use ``v - 2 (v.n)/(n.n) n`` so a normal that is not
  exactly unit does not bias ``|v|``.

Sticking (chattering)
---------------------
A particle on a bar that accelerates into it, with relative speed ``u`` so small
that the next bounce would come within ``STICK_DT`` bar periods, would make
unboundedly many collisions in finite time. The engine then starts a *sticking
episode*: particle and bar move together as one body of mass ``1 + m`` on the
spring (``omega^2 = k/(1+m)``); the common vertical velocity is chosen so the
vertical energy ``v_b^2/2 + m v_p^2/2`` is kept exactly (the neglected ``m u^2``
is below ``1e-17``). The episode ends when the contact force vanishes (``y_b``
crosses 0: the bar starts to decelerate, and from then on ``f(t) = v t - y_b(t)``
is positive for all ``t > 0``, so no bar search is needed until another event),
when the particle's horizontal motion takes it off the bar, or at a fixed wall
whose reflection changes ``v_y`` (a wall that only flips ``v_x`` keeps it stuck).
During an episode fixed segments are found with the same conservative root
finder (the particle's height follows the bar); arcs and gaps are assumed out of
the bar's reach (true for the ROB, stadium and mushroom). Episodes are counted
in ``counts[:, C_STICK]``.

Array layouts: ``segs``, ``arcs`` and ``par`` see :meth:`Table.pack`;
``opt = (m, frozen, max_events, check)``; ``state0[i] = (y_b, v_b, x, y, v_x, v_y)``;
``out[0|1|2, i, j]`` = ``y_b, v_b, E_p`` at ``t_grid[j]``; ``counts`` and ``diag``
indexed by the ``C_*`` and ``D_*`` constants below.
"""

from __future__ import annotations

import math

import numba
import numpy as np

# par layout
P_K, P_D, P_XMIN, P_XMAX, P_REST, P_TWO, P_HASGAP, P_GH, P_GC, P_GX = range(10)
N_PAR = 10
# counters
C_BAR, C_WALL, C_ARC, C_GAP, C_STICK, C_ABORT, C_ITER = range(7)
N_CNT = 7
COUNTER_NAMES = ("bar_collisions", "wall_events", "arc_events", "gap_events",
                 "sticking_episodes", "aborted_members", "root_iterations")
# diagnostics
D_DRIFT, D_MAXDRIFT, D_MINPY, D_VIOL = range(4)
N_DIAG = 4
DIAG_NAMES = ("energy_drift", "max_energy_drift", "min_particle_height", "max_violation")

TOL = 1e-12  # accept a bar root when the gap is below this (table lengths are O(1))
STICK_DT = 1e-9  # sticking when the next bounce would come within this many bar periods
MAX_ITER = 10_000

INF = math.inf
_jit = numba.njit(cache=False, fastmath={"contract"}, error_model="numpy")

EV_NONE, EV_SEG, EV_ARC, EV_GAP, EV_BAR, EV_SEP, EV_EXIT = range(7)


@_jit
def member_constants(opt, k):
    """Per-run constants from ``opt = (m, frozen, max_events, ...)`` and the spring ``k``.

    Returns ``(m, frozen, max_events, cm, k, ks, stick_dt)``: the collision-law
    coefficient ``cm = 2 m / (1 + m)`` (0 with the bar frozen, which then has no
    spring), the stiffness of particle and bar moving as one body ``k / (1 + m)``,
    and the time scale below which bounces count as sticking.
    """
    m = opt[0]
    frozen = opt[1] > 0.5
    m_law = 0.0 if frozen else m
    cm = 2.0 * m_law / (1.0 + m_law)
    if frozen:
        k = 0.0
    ks = k / (1.0 + m)
    stick_dt = STICK_DT * 2.0 * math.pi / math.sqrt(k) if k > 0.0 else 0.0
    return m, frozen, opt[2], cm, k, ks, stick_dt


@_jit
def no_gap(y):
    """Half-width placeholder for tables without a gap (never called)."""
    return 0.0


# Taylor coefficients of cos(w t) and sin(w t)/(w t) in x2 = k t^2 (Horner form, no divisions)
_C1, _C2, _C3, _C4 = -1.0 / 2.0, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0
_C5, _C6, _C7 = -1.0 / 3628800.0, 1.0 / 479001600.0, -1.0 / 87178291200.0
_S1, _S2, _S3, _S4 = -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0
_S5, _S6, _S7 = -1.0 / 39916800.0, 1.0 / 6227020800.0, -1.0 / 1307674368000.0


@_jit
def rot(k, dt):
    """``(cos(omega dt), sin(omega dt)/omega)`` for ``omega = sqrt(k)``, exact to round-off.

    ``x2 = k dt^2``: Taylor polynomials in Horner form whose degree follows ``x2`` (the
    first omitted term is below ``1e-19`` relative in every branch, except
    ``x2 < 1e-17`` where ``(1, dt)`` is ``(cos, sin/omega)`` rounded: ``x2^3/6!`` for
    ``x2 < 1e-8``, ``x2^5/10!`` for ``x2 < 5e-3``, ``x2^8/16!`` for ``x2 < 0.09``), libm
    beyond. Most calls are short steps between collisions, so the short branches pay.
    """
    x2 = k * dt * dt
    if x2 < 1e-8:
        if x2 < 1e-17:
            return 1.0, dt  # the omitted x2/2 is below half an ulp of 1
        return 1.0 + x2 * (_C1 + x2 * _C2), dt * (1.0 + x2 * (_S1 + x2 * _S2))
    if x2 < 5e-3:
        c = 1.0 + x2 * (_C1 + x2 * (_C2 + x2 * (_C3 + x2 * _C4)))
        s = dt * (1.0 + x2 * (_S1 + x2 * (_S2 + x2 * (_S3 + x2 * _S4))))
        return c, s
    if x2 < 0.09:
        c = 1.0 + x2 * (_C1 + x2 * (_C2 + x2 * (_C3 + x2 * (_C4 + x2 * (
            _C5 + x2 * (_C6 + x2 * _C7))))))
        s = dt * (1.0 + x2 * (_S1 + x2 * (_S2 + x2 * (_S3 + x2 * (_S4 + x2 * (
            _S5 + x2 * (_S6 + x2 * _S7)))))))
        return c, s
    w = math.sqrt(k)
    return math.cos(w * dt), math.sin(w * dt) / w


@_jit
def advance_bar(Y, V, k, dt):
    """Exact harmonic motion ``Y'' = -k Y`` over ``dt``."""
    c, s = rot(k, dt)
    return Y * c + V * s, V * c - k * Y * s


@_jit
def collide(vp, vb, m):
    """SPEC 5 collision law; returns ``(v_p', v_b')``.

    Written as an impulse on the relative velocity ``u = v_p - v_b``:
    ``v_b' = v_b + 2 m u/(1+m)``, ``v_p' = v_b' - u``. Then ``u' = -u`` holds up to one
    unbiased rounding whatever the rounding of ``2m/(1+m)``; that constant's error
    only perturbs the momentum, by a relative ``1e-16`` of the impulse. The textbook
    form (or one dividing by ``1 + m`` twice) scales ``|u|`` by
    ``(1+m) fl(1/(1+m))`` at every collision: a systematic energy trend.
    """
    return collide_c(vp, vb, 2.0 * m / (1.0 + m))


@_jit
def collide_c(vp, vb, c):
    """:func:`collide` with the constant ``c = 2 m/(1+m)`` computed once per member."""
    u = vp - vb
    vb2 = vb + c * u
    return vb2 - u, vb2


@_jit
def bar_hit(vy, V, Y, side, k, m, cm, stick_dt, frozen):
    """The particle meets the bar: collide if approaching, then test for sticking.

    Returns ``(vy, V, collided, stuck)``. Sticking (the bar accelerates into a
    particle whose next bounce would come within ``stick_dt``) starts an episode in
    which particle and bar move as one body of mass ``1 + m`` with the vertical
    energy kept exactly.
    """
    collided = False
    if side * (vy - V) < 0.0:
        collided = True
        vy, V = collide_c(vy, V, cm)
    u = vy - V
    a_push = -side * k * Y
    if (not frozen) and a_push > 0.0 and 2.0 * side * u <= a_push * stick_dt:
        ev_vert = 0.5 * V * V + 0.5 * m * vy * vy
        vc = (V + m * vy) / (1.0 + m)
        vc = math.copysign(math.sqrt(2.0 * ev_vert / (1.0 + m)), vc)
        return vc, vc, collided, True
    return vy, V, collided, False


@_jit
def bar_bounds(k, E2):
    """``(M2, M3)``: bounds of ``|y_b''|`` and ``|y_b'''|`` when ``v_b^2 + k y_b^2 <= E2``."""
    return math.sqrt(k * E2), k * math.sqrt(E2)


@_jit
def first_root(alpha, beta, gamma, Y, V, k, t0, t1):
    """First root in ``[t0, t1)`` of ``f(t) = alpha + beta t + gamma y_b(t)``.

    ``y_b`` starts at ``(Y, V)`` at time 0. Returns ``(t, y_b(t), v_b(t), iterations)``
    with ``t = inf`` if ``f`` stays positive on ``[t0, t1)``. The bounds come from the
    bar's own energy; see :func:`first_root_b`.
    """
    M2, M3 = bar_bounds(k, k * Y * Y + V * V)
    return first_root_b(alpha, beta, gamma, Y, V, k, M2, M3, t0, t1)


@_jit
def first_root_b(alpha, beta, gamma, Y, V, k, M2, M3, t0, t1):
    """:func:`first_root` given bounds ``M2 >= |y_b''|``, ``M3 >= |y_b'''|`` (any valid ones).

    Conservative advancement (module docstring): from ``s`` with ``f, f' = fp,
    f'' = f2`` known, every step is a proven lower bound of the distance to the first
    root. Approaching (``fp < 0``): on ``[0, T]``, ``T = 2 f/|fp|``, Taylor with the
    cubic remainder gives ``f(s + t) >= f + fp t - Mq t^2/2`` with
    ``Mq = min(|gamma| M2, max(0, |gamma| M3 T/3 - f2))``; that quadratic's first root
    is below ``f/|fp| < T``, so stepping to it (or, when it costs no accuracy, to
    ``(f/|fp|)(1 - e)`` with ``e = Mq f/(2 fp^2)``, below that root because
    ``sqrt(1 + 4e) <= 1 + 2e`` and ``1/(1 + e) >= 1 - e``: one division, no square
    root) cannot jump over a root. The local ``Mq`` makes the first step land within
    about ``M3 T^3`` of a fast particle's root, so a collision costs about two bar
    evaluations. Receding
    (``fp >= 0``): the global quadratic bound, or the cubic one when the bar's
    curvature separates. The bar state is carried from step to step by rotation
    increments. When Taylor bounds at the new point prove the acceptance test
    (``f <= TOL`` and approaching) the search returns without evaluating there, so a
    fast particle's collision costs two iterations, not three.
    """
    ag = abs(gamma)
    Mg = ag * M2
    M3g = ag * M3
    s = t0
    if s > 0.0:
        Ys, Vs = advance_bar(Y, V, k, s)
    else:
        Ys, Vs = Y, V
    it = 0
    ia = 0.0
    while it < MAX_ITER:
        it += 1
        f = alpha + beta * s + gamma * Ys
        fp = beta + gamma * Vs
        if f < 0.0:
            f = 0.0  # round-off: the particle touches the bar
        accept = False
        if fp < 0.0:
            if f <= TOL:
                return s, Ys, Vs, it
            a = -fp
            r = a * ia
            if abs(1.0 - r) < 1e-4:
                # one Newton step for 1/a from the last step's: x (2 - a x) <= 1/a
                ia *= 2.0 - r
            else:
                ia = 1.0 / a
            lin = f * ia
            if Mg == 0.0:
                step = lin
            else:
                Mq = M3g * (2.0 / 3.0) * lin + gamma * k * Ys
                if Mq > Mg:
                    Mq = Mg
                elif Mq < 0.0:
                    Mq = 0.0
                e = 0.5 * Mq * lin * ia
                if e < 1e-4:
                    # 2 f/(a + sqrt(a^2 + 4 e a^2)) >= (f/a)/(1 + e) >= (f/a)(1 - e)
                    step = lin * (1.0 - e)
                else:  # (e may have overflowed when the approach is very slow)
                    step = 2.0 * f / (a + math.sqrt(a * a + 2.0 * Mq * f))
            # at s + step, f <= f - a step + Mg step^2/2 and f' <= -a + Mg step: when
            # these prove the acceptance test, the next evaluation is not needed
            accept = f - a * step + 0.5 * Mg * step * step <= TOL and a > Mg * step
        else:
            if Mg == 0.0:
                return INF, Ys, Vs, it
            step = (fp + math.sqrt(fp * fp + 2.0 * Mg * f)) / Mg
            f2 = -gamma * k * Ys
            if f2 > 0.0 and M3g > 0.0:
                step = max(step, 3.0 * f2 / M3g)
        if s + step == s:
            # no representable progress: exact contact (f = f' = 0) with the bar
            # accelerating into the particle; report a touch, the engine decides
            return s, Ys, Vs, it
        s += step
        if s >= t1:
            return INF, Ys, Vs, it
        Ys, Vs = advance_bar(Ys, Vs, k, step)
        if accept:
            return s, Ys, Vs, it
    return s, Ys, Vs, it


@_jit
def seg_time(segs, i, x, y, vx, vy):
    """First strictly positive hitting time of segment ``i`` (approach from inside) or inf."""
    nx = segs[i, 4]
    ny = segs[i, 5]
    vn = nx * vx + ny * vy
    if vn >= 0.0:
        return INF
    ax = segs[i, 0]
    ay = segs[i, 1]
    t = (nx * (x - ax) + ny * (y - ay)) / (-vn)
    if not t > 0.0:
        return INF
    hx = x + vx * t - ax
    hy = y + vy * t - ay
    p = (hx * (segs[i, 2] - ax) + hy * (segs[i, 3] - ay)) * segs[i, 7]
    if p < 0.0 or p > 1.0:
        return INF
    return t


@_jit
def on_arc(arcs, j, qx, qy):
    """Is the direction ``q`` (from the centre) within arc ``j``'s angular range?"""
    c0 = arcs[j, 3] * qy - arcs[j, 4] * qx >= 0.0  # cross(a0, q)
    c1 = qx * arcs[j, 6] - qy * arcs[j, 5] >= 0.0  # cross(q, a1)
    big = arcs[j, 7] > 0.5
    return (big & (c0 | c1)) | ((not big) & c0 & c1)


@_jit
def arc_time(arcs, j, x, y, vx, vy):
    """First strictly positive time the particle reaches arc ``j`` from inside, or inf."""
    qx = x - arcs[j, 0]
    qy = y - arcs[j, 1]
    r = arcs[j, 2]
    a = vx * vx + vy * vy
    if a == 0.0:
        return INF
    b = qx * vx + qy * vy
    c = qx * qx + qy * qy - r * r
    disc = b * b - a * c
    if disc < 0.0:
        return INF
    sq = math.sqrt(disc)
    if b <= 0.0:
        t = (sq - b) / a
    elif c < 0.0:
        t = -c / (b + sq)
    else:
        return INF
    if not t > 0.0:
        return INF
    if not on_arc(arcs, j, qx + vx * t, qy + vy * t):
        return INF
    return t


@_jit
def reflect_seg(segs, i, vx, vy):
    f = (segs[i, 4] * vx + segs[i, 5] * vy) * segs[i, 6]
    return vx - f * segs[i, 4], vy - f * segs[i, 5]


@_jit
def reflect_arc(arcs, j, x, y, vx, vy):
    qx = x - arcs[j, 0]
    qy = y - arcs[j, 1]
    f = 2.0 * (qx * vx + qy * vy) / (qx * qx + qy * qy)
    return vx - f * qx, vy - f * qy


@_jit
def _near_wall(segs, arcs, x, y, skip_seg, skip_arc):
    """Could :func:`_relocate` have anything to do? Branch-free, so cheap after every event.

    The wall or arc just reflected from (``skip_seg``/``skip_arc``, ``-1`` for none) is
    left out: the particle sits on it but moves inward, so its next hitting time is
    found correctly even if round-off left it a few ulps outside; only a *second*
    wall within ``1e-13`` (a corner hit) needs the repair.
    """
    near = False
    for i in range(segs.shape[0]):
        dist = segs[i, 4] * (x - segs[i, 0]) + segs[i, 5] * (y - segs[i, 1])
        near = near | ((dist < 1e-13) & (i != skip_seg))
    for j in range(arcs.shape[0]):
        qx = x - arcs[j, 0]
        qy = y - arcs[j, 1]
        r_in = arcs[j, 2] * (1.0 - 1e-13)
        out = qx * qx + qy * qy > r_in * r_in
        near = near | (out & (j != skip_arc) & on_arc(arcs, j, qx, qy))
    return near


@_jit
def _relocate(segs, arcs, x, y, vx, vy):
    """Repair round-off: push the particle back inside fixed walls; reflect if moving out.

    Returns ``(x, y, vx, vy, violation, extra_wall_events, extra_arc_events)``. The
    cheap distance test comes first, so a particle away from every wall (nearly all
    calls) costs one dot product per segment and one squared radius per arc.
    """
    viol = 0.0
    nw = 0
    na = 0
    for i in range(segs.shape[0]):
        ax = segs[i, 0]
        ay = segs[i, 1]
        nx = segs[i, 4]
        ny = segs[i, 5]
        dist = nx * (x - ax) + ny * (y - ay)
        if dist >= 1e-13:
            continue
        p = ((x - ax) * (segs[i, 2] - ax) + (y - ay) * (segs[i, 3] - ay)) * segs[i, 7]
        if p < 0.0 or p > 1.0:
            continue
        if dist < 0.0:
            viol = max(viol, -dist)
            x -= dist * nx
            y -= dist * ny
        if nx * vx + ny * vy < 0.0:
            vx, vy = reflect_seg(segs, i, vx, vy)
            nw += 1
    for j in range(arcs.shape[0]):
        qx = x - arcs[j, 0]
        qy = y - arcs[j, 1]
        r = arcs[j, 2]
        q2 = qx * qx + qy * qy
        r_in = r * (1.0 - 1e-13)
        if q2 <= r_in * r_in:
            continue
        if not on_arc(arcs, j, qx, qy):
            continue
        rr = math.sqrt(q2)
        if rr > r_in:
            if rr > r:
                viol = max(viol, rr - r)
                x = arcs[j, 0] + qx * (r / rr)
                y = arcs[j, 1] + qy * (r / rr)
            if qx * vx + qy * vy > 0.0:
                vx, vy = reflect_arc(arcs, j, x, y, vx, vy)
                na += 1
    return x, y, vx, vy, viol, nw, na


@_jit
def _bar_range(x, vx, xmin, xmax, window):
    """Interval ``[t_in, t_out)`` within ``[0, window)`` in which ``xmin <= x(t) <= xmax``."""
    if vx > 0.0:
        ta = (xmin - x) / vx
        tb = (xmax - x) / vx
    elif vx < 0.0:
        ta = (xmax - x) / vx
        tb = (xmin - x) / vx
    else:
        if xmin <= x <= xmax:
            return 0.0, window
        return INF, INF
    return max(ta, 0.0), min(tb, window)


@_jit
def energy(Y, V, vx, vy, k, m, d):
    ep = 0.5 * m * vy * vy
    if d == 2:
        ep += 0.5 * m * vx * vx
    return 0.5 * V * V + 0.5 * k * Y * Y + ep, ep


@_jit
def sticking_event(segs, x, vx, Y, V, ks, rest, xmin, xmax, M2, M3):
    """Next event of a sticking episode: ``(t, EV_SEP | EV_EXIT | EV_SEG, segment, iterations)``.

    Particle and bar move as one body at ``y_p = rest + y_b`` (bar state ``(Y, V)``
    now, stiffness ``ks``): separation when ``y_b`` next crosses 0, leaving the bar's
    ``[xmin, xmax]``, or reaching a fixed segment (found by :func:`first_root_b`).
    """
    R = math.sqrt(Y * Y + V * V / ks)
    phi = math.atan2(Y, V / math.sqrt(ks))
    n_ = math.floor(phi / math.pi) + 1.0
    t_ev = (n_ * math.pi - phi) / math.sqrt(ks) if R > 0.0 else INF
    ev = EV_SEP
    idx = -1
    n_iter = 0
    if vx > 0.0:
        te = (xmax - x) / vx
    elif vx < 0.0:
        te = (xmin - x) / vx
    else:
        te = INF
    if te < t_ev:
        t_ev = te
        ev = EV_EXIT
    for s_i in range(segs.shape[0]):
        nx = segs[s_i, 4]
        ny = segs[s_i, 5]
        al = nx * (x - segs[s_i, 0]) + ny * (rest - segs[s_i, 1])
        be = nx * vx
        if ny == 0.0:
            ts = al / (-be) if be < 0.0 else INF
            if not ts > 0.0:
                ts = INF
        else:
            ts, _, _, it = first_root_b(al, be, ny, Y, V, ks, M2, M3, 0.0, t_ev)
            n_iter += it
        if ts < t_ev:
            t_ev = ts
            ev = EV_SEG
            idx = s_i
    return t_ev, ev, idx, n_iter


@_jit
def sticking_end(segs, ev, idx, vx, V):
    """Apply a sticking episode's event: ``(still stuck, skip the bar next, v_x, v_y)``.

    A segment that only flips ``v_x`` keeps the particle on the bar; one that changes
    ``v_y`` ends the episode. Separation and leaving the bar end it with
    ``v_p = v_b = V``, which keeps ``(1 + m) V^2/2`` exactly.
    """
    if ev == EV_SEG:
        vx2, vy2 = reflect_seg(segs, idx, vx, V)
        if abs(vy2 - V) > 0.0:
            return False, False, vx2, vy2
        return True, False, vx2, V
    return False, ev == EV_SEP, vx, V


@_jit
def record_samples(i, t_grid, ig, t_until, Y, V, t_ref, kk, stuck, vx, vy, k, m, d, E0,
                   maxdrift, out, diag):
    """Write ``out[:, i, ig...]`` for every grid time up to ``t_until``: ``(ig, maxdrift)``.

    The bar moves freely from ``(Y, V)`` at ``t_ref`` (stiffness ``kk``); the particle's
    velocity is ``(vx, vy)``, or the bar's while ``stuck``. The relative energy error
    of each sample updates ``maxdrift``; the last grid time's signed error is kept.
    """
    n_t = t_grid.shape[0]
    while ig < n_t and t_grid[ig] <= t_until:
        Yg, Vg = advance_bar(Y, V, kk, t_grid[ig] - t_ref)
        vyg = Vg if stuck else vy
        Eg, epg = energy(Yg, Vg, vx, vyg, k, m, d)
        out[0, i, ig] = Yg
        out[1, i, ig] = Vg
        out[2, i, ig] = epg
        dr = abs(Eg - E0) / E0
        if dr > maxdrift:
            maxdrift = dr
        if ig == n_t - 1:
            diag[i, D_DRIFT] = (Eg - E0) / E0
        ig += 1
    return ig, maxdrift


@_jit
def abort_samples(i, ig, out, diag):
    """A member that exceeded ``max_events``: NaN from grid index ``ig`` on."""
    for jg in range(ig, out.shape[2]):
        out[0, i, jg] = np.nan
        out[1, i, jg] = np.nan
        out[2, i, jg] = np.nan
    diag[i, D_DRIFT] = np.nan


@_jit
def member_start(i, state0, frozen, k, m, d):
    """Member ``i``'s initial state and its conserved-energy bounds.

    Returns ``(Y, V, x, y_p, v_x, v_y, E0, E2max, M2, M3, A)``: the bar (at rest if
    frozen), the particle, the total energy, ``2 E`` with a 1e-9 margin for
    round-off, the bounds of the bar's second and third derivatives and its reach
    ``A`` (``|y_b| <= A``), all valid whatever share of the energy the bar holds.
    """
    Y = state0[i, 0]
    V = 0.0 if frozen else state0[i, 1]
    vx = state0[i, 4]
    vy = state0[i, 5]
    E0, _ = energy(Y, V, vx, vy, k, m, d)
    E2max = 2.0 * E0 * (1.0 + 1e-9)
    M2, M3 = bar_bounds(k, E2max)
    A = math.sqrt(E2max / k) * (1.0 + 1e-12) if k > 0.0 else abs(Y)
    return Y, V, state0[i, 2], state0[i, 3], vx, vy, E0, E2max, M2, M3, A


@_jit
def member_store(i, counts, diag, n_bar, n_wall, n_arc, n_gap, n_stick, n_abort, n_iter,
                 maxdrift, minpy, viol):
    """Write member ``i``'s counters and diagnostics (the ``C_*`` and ``D_*`` layouts)."""
    counts[i, C_BAR] = n_bar
    counts[i, C_WALL] = n_wall
    counts[i, C_ARC] = n_arc
    counts[i, C_GAP] = n_gap
    counts[i, C_STICK] = n_stick
    counts[i, C_ABORT] = n_abort
    counts[i, C_ITER] = n_iter
    diag[i, D_MAXDRIFT] = maxdrift
    diag[i, D_MINPY] = minpy
    diag[i, D_VIOL] = viol


@_jit
def simulate_member(i, segs, arcs, par, hw, opt, state0, t_grid, out, counts, diag):
    """Event loop of member ``i``; writes ``out[:, i, :]``, ``counts[i]``, ``diag[i]``.

    Speed without weaker guarantees: the bar state ``(Y, V)`` is kept at time
    ``t_ref`` and advanced (one rotation) only when an event needs it; the bounds of
    ``y_b''``, ``y_b'''`` and the bar's reach ``A`` (``|y_b| <= A``) come once from the
    member's conserved total energy (``v_b^2 + k y_b^2 <= 2 E``, 1e-9 margin for
    round-off); a particle whose straight path stays farther than ``A`` from the
    bar's rest line cannot meet the bar, and one on its side of the bar that moves
    away from it faster than the bar's top speed ``sqrt(v_b^2 + k y_b^2)`` cannot be
    caught, so neither the bar state nor a root search is needed then.
    """
    k = par[P_K]
    d = int(par[P_D])
    xmin = par[P_XMIN]
    xmax = par[P_XMAX]
    rest = par[P_REST]
    two = par[P_TWO] > 0.5
    has_gap = par[P_HASGAP] > 0.5
    gh = par[P_GH]
    gc = par[P_GC]
    gx = par[P_GX]
    m, frozen, max_events, cm, k, ks, stick_dt = member_constants(opt, k)
    nseg = segs.shape[0]
    narc = arcs.shape[0]
    n_t = t_grid.shape[0]

    Y, V, x, yp, vx, vy, E0, E2max, M2, M3, A = member_start(i, state0, frozen, k, m, d)
    side = -1.0 if two and yp < rest + Y else 1.0
    maxdrift, minpy, viol = 0.0, yp, 0.0
    stuck = skip_bar = False
    t = t_ref = 0.0  # the bar state (Y, V) is kept at time t_ref <= t
    ig, nev = 0, 0.0
    n_bar = n_wall = n_arc = n_gap = n_stick = n_abort = n_iter = 0
    while ig < n_t:
        kk = ks if stuck else k
        # ------------------------------------------------ next event
        ev, idx, t_ev, Yb, Vb = EV_NONE, -1, INF, 0.0, 0.0
        side_new = side
        t_in = INF
        if not stuck:
            for s_i in range(nseg):
                ts = seg_time(segs, s_i, x, yp, vx, vy)
                if ts < t_ev:
                    t_ev = ts
                    ev = EV_SEG
                    idx = s_i
            for a_j in range(narc):
                ta = arc_time(arcs, a_j, x, yp, vx, vy)
                if ta < t_ev:
                    t_ev = ta
                    ev = EV_ARC
                    idx = a_j
            # the bar matters only if the path enters the band |y - rest| <= A, and then
            # only while the particle does not recede faster than the bar can move
            hb0 = yp - rest
            hb1 = hb0 + vy * t_ev if vy != 0.0 else hb0
            reach = not ((hb0 > A and hb1 > A) or (hb0 < -A and hb1 < -A))
            if two and not reach:
                side = 1.0 if hb0 > 0.0 else -1.0  # wherever it is, it is on this side
            if reach and not skip_bar:
                t_in, t_out = _bar_range(x, vx, xmin, xmax, t_ev)
                if t_in < t_out:
                    h0 = yp + vy * t_in - rest
                    if t_in > 0.0 and two:
                        if h0 > A:
                            side_new = 1.0
                        elif h0 < -A:
                            side_new = -1.0
                        else:
                            Yi, _ = advance_bar(Y, V, k, t + t_in - t_ref)
                            side_new = 1.0 if h0 - Yi >= 0.0 else -1.0
                    h0 *= side_new
                    h1 = h0 + side_new * vy * (t_out - t_in) if vy != 0.0 else h0
                    if (h0 <= A or h1 <= A) and not (side_new * vy > 0.0 and vy * vy > E2max):
                        if t_ref != t:
                            Y, V = advance_bar(Y, V, k, t - t_ref)
                            t_ref = t
                        tb, Yb, Vb, it = first_root_b(side_new * (yp - rest), side_new * vy,
                                                      -side_new, Y, V, k, M2, M3, t_in, t_out)
                        n_iter += it
                        if tb < t_ev:
                            t_ev = tb
                            ev = EV_BAR
            if has_gap and vy != 0.0:
                tg = (gh - yp) / vy
                if tg > 0.0 and tg < t_ev:
                    dx = abs(x + vx * tg - gc)
                    if dx <= gx:
                        Yg, _ = advance_bar(Y, V, k, t + tg - t_ref)
                        if dx >= hw(Yg):
                            t_ev = tg
                            ev = EV_GAP
        else:
            t_ev, ev, idx, it = sticking_event(segs, x, vx, Y, V, ks, rest, xmin, xmax, M2, M3)
            n_iter += it
        # ------------------------------------------------ samples up to the event
        ig, maxdrift = record_samples(i, t_grid, ig, t + t_ev, Y, V, t_ref, kk, stuck, vx, vy,
                                      k, m, d, E0, maxdrift, out, diag)
        if ig >= n_t:
            break
        nev += 1.0
        if nev > max_events:
            n_abort += 1
            abort_samples(i, ig, out, diag)
            break
        # ------------------------------------------------ advance to the event
        if two and t_in <= t_ev:
            side = side_new
        t += t_ev
        x += vx * t_ev
        if ev == EV_BAR and not stuck:
            Y = Yb
            V = Vb
            t_ref = t
        elif stuck:
            Y, V = advance_bar(Y, V, kk, t - t_ref)
            t_ref = t
        if stuck:
            yp = rest + Y
            vy = V
        else:
            yp += vy * t_ev
        # ------------------------------------------------ apply it
        if stuck:
            if ev == EV_SEG:
                n_wall += 1
            stuck, skip_bar, vx, vy = sticking_end(segs, ev, idx, vx, V)
        elif ev == EV_SEG:
            n_wall += 1
            vx, vy = reflect_seg(segs, idx, vx, vy)
            skip_bar = False
        elif ev == EV_ARC:
            n_arc += 1
            vx, vy = reflect_arc(arcs, idx, x, yp, vx, vy)
            skip_bar = False
        elif ev == EV_GAP:
            n_gap += 1
            yp = gh
            vy = -vy
            skip_bar = False
        elif ev == EV_BAR:
            yp = rest + Y
            vy, V, hit, stick = bar_hit(vy, V, Y, side, k, m, cm, stick_dt, frozen)
            n_bar += hit
            if stick:
                stuck = True
                n_stick += 1
        if not stuck:
            skip_seg = idx if ev == EV_SEG else -1
            skip_arc = idx if ev == EV_ARC else -1
            if _near_wall(segs, arcs, x, yp, skip_seg, skip_arc):
                x, yp, vx, vy, vl, nw, na = _relocate(segs, arcs, x, yp, vx, vy)
                n_wall += nw
                n_arc += na
                if vl > viol:
                    viol = vl
            if xmin <= x <= xmax and side * (yp - rest) <= A:
                if t_ref != t:
                    Y, V = advance_bar(Y, V, k, t - t_ref)
                    t_ref = t
                g = side * (yp - rest - Y)
                if g < 0.0:
                    if -g > viol:
                        viol = -g
                    yp = rest + Y
        if yp < minpy:
            minpy = yp
    member_store(i, counts, diag, n_bar, n_wall, n_arc, n_gap, n_stick, n_abort, n_iter,
                 maxdrift, minpy, viol)


@numba.njit(cache=False, parallel=True)
def run_members(segs, arcs, par, hw, opt, state0, t_grid, out, counts, diag):
    """All members in parallel; see :func:`simulate_member`."""
    for i in numba.prange(state0.shape[0]):
        simulate_member(i, segs, arcs, par, hw, opt, state0, t_grid, out, counts, diag)
