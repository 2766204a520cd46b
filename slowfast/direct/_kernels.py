"""Compiled event loop of the springy billiard: plain arrays and scalars only.

Why this shape: every table reduces to the arrays of :meth:`Table.pack`, so one
compiled loop runs the ROB, the stadium and the mushroom; each ensemble member is
independent, so members run in parallel (``numba.prange``).

Contracts
---------
* Every collision-time routine returns the first strictly positive time or
  ``inf``. Only the engine (:func:`_relocate`) repairs floating-point drift: after
  each event it pushes a particle that round-off left outside a wall back onto
  it, and reflects it there if it is still moving out (a simultaneous corner hit).
  The single exception is the bar routine, which returns ``0`` when the particle
  already touches the bar and moves into it (the engine then collides at once).
* The bar ``y_b`` is harmonic, ``y_b'' = -k y_b``, advanced exactly (rotation by
  ``cos``/``sin(omega dt)/omega``; a degree-14 Taylor polynomial when
  ``omega dt < 0.3``, which is exact to round-off and much cheaper than libm).
* Bar collision times: :func:`first_root` finds the FIRST root of
  ``f(t) = alpha + beta t + gamma y_b(t)`` (``f >= 0`` now) by conservative
  advancement. With ``M = |gamma| k A`` a bound of ``|f''|`` (``A`` the bar's
  amplitude), ``f(s + t) >= f(s) + f'(s) t - M t^2/2``; the first positive root of
  that quadratic is a lower bound of the first root of ``f``, so stepping to it can
  never jump over a root: no collision is missed, for slow particles, grazing hits
  and corners alike, with no fixed time step. When ``f'(s) >= 0`` and the bar's
  curvature separates (``f''(s) > 0``), the cubic bound with ``|f'''| <= |gamma| k
  sqrt(k y^2 + v^2)`` gives a longer safe step. Near a simple root the steps converge
  quadratically; the root is accepted when ``f <= TOL`` and the particle approaches.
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
_jit = numba.njit(cache=False, fastmath=False, error_model="numpy")

EV_NONE, EV_SEG, EV_ARC, EV_GAP, EV_BAR, EV_SEP, EV_EXIT = range(7)


@_jit
def no_gap(y):
    """Half-width placeholder for tables without a gap (never called)."""
    return 0.0


@_jit
def rot(k, dt):
    """``(cos(omega dt), sin(omega dt)/omega)`` for ``omega = sqrt(k)``, exact to round-off."""
    x2 = k * dt * dt
    if x2 < 0.09:
        c = 1.0 - x2 / 2.0 * (1.0 - x2 / 12.0 * (1.0 - x2 / 30.0 * (1.0 - x2 / 56.0 * (
            1.0 - x2 / 90.0 * (1.0 - x2 / 132.0 * (1.0 - x2 / 182.0))))))
        s = dt * (1.0 - x2 / 6.0 * (1.0 - x2 / 20.0 * (1.0 - x2 / 42.0 * (1.0 - x2 / 72.0 * (
            1.0 - x2 / 110.0 * (1.0 - x2 / 156.0 * (1.0 - x2 / 210.0)))))))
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
    u = vp - vb
    vb2 = vb + (2.0 * m / (1.0 + m)) * u
    return vb2 - u, vb2


@_jit
def first_root(alpha, beta, gamma, Y, V, k, t0, t1):
    """First root in ``[t0, t1)`` of ``f(t) = alpha + beta t + gamma y_b(t)``.

    ``y_b`` starts at ``(Y, V)`` at time 0. Returns ``(t, y_b(t), v_b(t), iterations)``
    with ``t = inf`` if ``f`` stays positive on ``[t0, t1)``. Conservative advancement
    (see module docstring): each step is a proven lower bound of the distance to the
    first root.
    """
    E2 = k * Y * Y + V * V  # (max bar speed)^2 = k A^2
    M = abs(gamma) * math.sqrt(k * E2)  # bound of |f''|
    M3 = abs(gamma) * k * math.sqrt(E2)  # bound of |f'''|
    s = t0
    if s > 0.0:
        Ys, Vs = advance_bar(Y, V, k, s)
    else:
        Ys, Vs = Y, V
    it = 0
    while it < MAX_ITER:
        it += 1
        f = alpha + beta * s + gamma * Ys
        fp = beta + gamma * Vs
        if f < 0.0:
            f = 0.0  # round-off: the particle touches the bar
        if f <= TOL and fp < 0.0:
            return s, Ys, Vs, it
        if M == 0.0:
            if fp >= 0.0:
                return INF, Ys, Vs, it
            step = f / (-fp)
        else:
            disc = math.sqrt(fp * fp + 2.0 * M * f)
            if fp >= 0.0:
                step = (fp + disc) / M
                f2 = -gamma * k * Ys
                if f2 > 0.0 and M3 > 0.0:
                    step = max(step, 3.0 * f2 / M3)
            else:
                step = 2.0 * f / (disc - fp)
        if s + step == s:
            # no representable progress: exact contact (f = f' = 0) with the bar
            # accelerating into the particle; report a touch, the engine decides
            return s, Ys, Vs, it
        s += step
        if s >= t1:
            return INF, Ys, Vs, it
        Ys, Vs = advance_bar(Y, V, k, s)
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
    c0 = arcs[j, 3] * qy - arcs[j, 4] * qx  # cross(a0, q)
    c1 = qx * arcs[j, 6] - qy * arcs[j, 5]  # cross(q, a1)
    if arcs[j, 7] > 0.5:
        return c0 >= 0.0 or c1 >= 0.0
    return c0 >= 0.0 and c1 >= 0.0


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
def _relocate(segs, arcs, x, y, vx, vy):
    """Repair round-off: push the particle back inside fixed walls; reflect if moving out.

    Returns ``(x, y, vx, vy, violation, extra_wall_events, extra_arc_events)``.
    """
    viol = 0.0
    nw = 0
    na = 0
    for i in range(segs.shape[0]):
        ax = segs[i, 0]
        ay = segs[i, 1]
        p = ((x - ax) * (segs[i, 2] - ax) + (y - ay) * (segs[i, 3] - ay)) * segs[i, 7]
        if p < 0.0 or p > 1.0:
            continue
        nx = segs[i, 4]
        ny = segs[i, 5]
        dist = nx * (x - ax) + ny * (y - ay)
        if dist < 1e-13:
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
        if not on_arc(arcs, j, qx, qy):
            continue
        r = arcs[j, 2]
        rr = math.sqrt(qx * qx + qy * qy)
        if rr > r * (1.0 - 1e-13):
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
def simulate_member(i, segs, arcs, par, hw, opt, state0, t_grid, out, counts, diag):
    """Event loop of member ``i``; writes ``out[:, i, :]``, ``counts[i]``, ``diag[i]``."""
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
    m = opt[0]
    frozen = opt[1] > 0.5
    max_events = opt[2]
    m_law = 0.0 if frozen else m
    if frozen:
        k = 0.0
    ks = k / (1.0 + m)
    stick_dt = STICK_DT * 2.0 * math.pi / math.sqrt(k) if k > 0.0 else 0.0
    nseg = segs.shape[0]
    narc = arcs.shape[0]
    n_t = t_grid.shape[0]

    Y = state0[i, 0]
    V = 0.0 if frozen else state0[i, 1]
    x = state0[i, 2]
    yp = state0[i, 3]
    vx = state0[i, 4]
    vy = state0[i, 5]
    side = 1.0
    if two and yp < rest + Y:
        side = -1.0
    E0, _ = energy(Y, V, vx, vy, k, m, d)
    maxdrift = 0.0
    minpy = yp
    viol = 0.0
    stuck = False
    skip_bar = False
    t = 0.0
    ig = 0
    nev = 0.0
    ncnt = np.zeros(N_CNT, dtype=np.int64)
    while ig < n_t:
        kk = ks if stuck else k
        # ------------------------------------------------ next event
        ev = EV_NONE
        idx = -1
        t_ev = INF
        Yb = 0.0
        Vb = 0.0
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
            if not skip_bar:
                t_in, t_out = _bar_range(x, vx, xmin, xmax, t_ev)
                if t_in < t_out:
                    if t_in > 0.0 and two:
                        Yi, _ = advance_bar(Y, V, k, t_in)
                        side_new = 1.0 if yp + vy * t_in - rest - Yi >= 0.0 else -1.0
                    tb, Yb, Vb, it = first_root(side_new * (yp - rest), side_new * vy,
                                                -side_new, Y, V, k, t_in, t_out)
                    ncnt[C_ITER] += it
                    if tb < t_ev:
                        t_ev = tb
                        ev = EV_BAR
            if has_gap and vy != 0.0:
                tg = (gh - yp) / vy
                if tg > 0.0 and tg < t_ev:
                    dx = abs(x + vx * tg - gc)
                    if dx <= gx:
                        Yg, _ = advance_bar(Y, V, k, tg)
                        if dx >= hw(Yg):
                            t_ev = tg
                            ev = EV_GAP
        else:
            # sticking episode: combined body, y_p = rest + Y
            R = math.sqrt(Y * Y + V * V / ks)
            phi = math.atan2(Y, V / math.sqrt(ks))
            n_ = math.floor(phi / math.pi) + 1.0
            t_ev = (n_ * math.pi - phi) / math.sqrt(ks) if R > 0.0 else INF
            ev = EV_SEP
            if vx > 0.0:
                te = (xmax - x) / vx
            elif vx < 0.0:
                te = (xmin - x) / vx
            else:
                te = INF
            if te < t_ev:
                t_ev = te
                ev = EV_EXIT
            for s_i in range(nseg):
                nx = segs[s_i, 4]
                ny = segs[s_i, 5]
                al = nx * (x - segs[s_i, 0]) + ny * (rest - segs[s_i, 1])
                be = nx * vx
                if ny == 0.0:
                    ts = al / (-be) if be < 0.0 else INF
                    if not ts > 0.0:
                        ts = INF
                else:
                    ts, _, _, it = first_root(al, be, ny, Y, V, ks, 0.0, t_ev)
                    ncnt[C_ITER] += it
                if ts < t_ev:
                    t_ev = ts
                    ev = EV_SEG
                    idx = s_i
        # ------------------------------------------------ samples up to the event
        while ig < n_t and t_grid[ig] <= t + t_ev:
            dtg = t_grid[ig] - t
            Yg, Vg = advance_bar(Y, V, kk, dtg)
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
        if ig >= n_t:
            break
        nev += 1.0
        if nev > max_events:
            ncnt[C_ABORT] += 1
            for jg in range(ig, n_t):
                out[0, i, jg] = np.nan
                out[1, i, jg] = np.nan
                out[2, i, jg] = np.nan
            diag[i, D_DRIFT] = np.nan
            break
        # ------------------------------------------------ advance to the event
        if two and t_in <= t_ev:
            side = side_new
        t += t_ev
        x += vx * t_ev
        if ev == EV_BAR and not stuck:
            Y = Yb
            V = Vb
        else:
            Y, V = advance_bar(Y, V, kk, t_ev)
        if stuck:
            yp = rest + Y
            vy = V
        else:
            yp += vy * t_ev
        # ------------------------------------------------ apply it
        if stuck:
            if ev == EV_SEG:
                ncnt[C_WALL] += 1
                vx2, vy2 = reflect_seg(segs, idx, vx, V)
                vx = vx2
                if abs(vy2 - V) > 0.0:
                    stuck = False
                    vy = vy2
            else:  # separation or leaving the bar
                stuck = False
                skip_bar = ev == EV_SEP
            if not stuck:
                # back to two bodies: v_b = v_p = V keeps (1+m) V^2/2 exactly
                vy = vy if ev == EV_SEG else V
        elif ev == EV_SEG:
            ncnt[C_WALL] += 1
            vx, vy = reflect_seg(segs, idx, vx, vy)
            skip_bar = False
        elif ev == EV_ARC:
            ncnt[C_ARC] += 1
            vx, vy = reflect_arc(arcs, idx, x, yp, vx, vy)
            skip_bar = False
        elif ev == EV_GAP:
            ncnt[C_GAP] += 1
            yp = gh
            vy = -vy
            skip_bar = False
        elif ev == EV_BAR:
            yp = rest + Y
            u = vy - V
            if side * u < 0.0:
                ncnt[C_BAR] += 1
                vy, V = collide(vy, V, m_law)
            u = vy - V
            a_push = -side * k * Y
            if (not frozen) and a_push > 0.0 and 2.0 * side * u <= a_push * stick_dt:
                # sticking episode: one body of mass 1 + m, vertical energy kept
                ev_vert = 0.5 * V * V + 0.5 * m * vy * vy
                vc = (V + m * vy) / (1.0 + m)
                vc = math.copysign(math.sqrt(2.0 * ev_vert / (1.0 + m)), vc)
                V = vc
                vy = vc
                stuck = True
                ncnt[C_STICK] += 1
        if not stuck:
            x, yp, vx, vy, vl, nw, na = _relocate(segs, arcs, x, yp, vx, vy)
            ncnt[C_WALL] += nw
            ncnt[C_ARC] += na
            if vl > viol:
                viol = vl
            tin, tout = _bar_range(x, 0.0, xmin, xmax, 1.0)
            if tin == 0.0:
                g = side * (yp - rest - Y)
                if g < 0.0:
                    if -g > viol:
                        viol = -g
                    yp = rest + Y
        if yp < minpy:
            minpy = yp
    for c in range(N_CNT):
        counts[i, c] = ncnt[c]
    diag[i, D_MAXDRIFT] = maxdrift
    diag[i, D_MINPY] = minpy
    diag[i, D_VIOL] = viol


@numba.njit(cache=False, parallel=True)
def run_members(segs, arcs, par, hw, opt, state0, t_grid, out, counts, diag):
    """All members in parallel; see :func:`simulate_member`."""
    for i in numba.prange(state0.shape[0]):
        simulate_member(i, segs, arcs, par, hw, opt, state0, t_grid, out, counts, diag)
