"""Compiled checks of the direct simulation's invariants (compiled once for every table).

They take the table's wall arrays as arguments, so they compile once per machine; only
the thin check hooks (:mod:`.hooks`) are compiled with each kernel.

* :func:`inside_walls` / :func:`outside_depth`: the parity test of
  :meth:`slowfast.direct.geometry.Table.inside`, and for a point that fails it, its
  distance to the nearest wall (a particle on a wall measures ~1e-16, not "outside").
* :func:`bar_scan`: a *validated* lower bound of the gap between particle and bar over
  an interval, independent of the kernels' root search: adaptive bisection with the
  bound ``f(t) >= min(f(u), f(w), f(u) + f'(u) h/2 - M h^2/8, f(w) - f'(w) h/2 - M
  h^2/8)`` on ``[u, w]`` (``h = w - u``, ``|f''| <= M``). A point below ``-tol`` is a
  crossing, however brief (a grazing miss included).
* :func:`bar_at`: the bar's own motion, independent of the kernels' walls: the spring by
  its exact rotation (``uc`` empty), any polynomial ``U' = sum_j uc[j] y^j`` by
  :func:`series_advance`, a Taylor integrator of its own (another degree, step rule and
  composition than :mod:`slowfast.direct.toolkit.wall_smooth`, no energy projection).
* :func:`flight`: the independent propagation of one flight between two events, reflected
  at every fixed wall on the way, with :func:`bar_scan` on every piece over the bar's
  span, and the first crossing of the gap's line.
"""

from __future__ import annotations

import math

import numpy as np

from ...cache import jit
from ..toolkit import numerics as nm
from ..toolkit import obstacles as ob
from ..toolkit.arith import two_sum
from ..toolkit.records import EV_NONE, TALLY

INF = math.inf
_jit = jit(fastmath={"contract"}, error_model="numpy")


@_jit
def inside_walls(segs, arcs, x, y):
    """Parity of the crossings of the ray towards +x with the segments and arcs."""
    cross = 0
    for i in range(segs.shape[0]):
        y0 = segs[i].ay
        y1 = segs[i].by
        if y0 == y1:
            continue
        lo = min(y0, y1)
        hi = max(y0, y1)
        if y >= lo and y < hi:
            xs = segs[i].ax + (y - y0) * (segs[i].bx - segs[i].ax) / (y1 - y0)
            if xs > x:
                cross += 1
    for j in range(arcs.shape[0]):
        dy = y - arcs[j].cy
        r = arcs[j].r
        if abs(dy) < r:
            dx = math.sqrt(r * r - dy * dy)
            for sgn in (1.0, -1.0):
                if arcs[j].cx + sgn * dx > x and ob.arc.on_arc(arcs, j, sgn * dx, dy):
                    cross += 1
    return cross % 2 == 1


@_jit
def wall_distance(segs, arcs, disks, x, y):
    """Distance from ``(x, y)`` to the nearest segment, arc or disk."""
    best = INF
    for i in range(segs.shape[0]):
        ax = segs[i].ax
        ay = segs[i].ay
        dx = segs[i].bx - ax
        dy = segs[i].by - ay
        p = ((x - ax) * dx + (y - ay) * dy) * segs[i].inv_len2
        p = min(1.0, max(0.0, p))
        best = min(best, math.hypot(x - ax - p * dx, y - ay - p * dy))
    for j in range(arcs.shape[0]):
        qx = x - arcs[j].cx
        qy = y - arcs[j].cy
        r = arcs[j].r
        if ob.arc.on_arc(arcs, j, qx, qy):
            best = min(best, abs(math.hypot(qx, qy) - r))
        else:  # the nearer end point
            e0 = math.hypot(qx - r * arcs[j].a0x, qy - r * arcs[j].a0y)
            e1 = math.hypot(qx - r * arcs[j].a1x, qy - r * arcs[j].a1y)
            best = min(best, e0, e1)
    for j in range(disks.shape[0]):
        best = min(best, abs(math.hypot(x - disks[j].cx, y - disks[j].cy) - disks[j].r))
    return best


@_jit
def outside_depth(segs, arcs, disks, x, y):
    """0 inside the table (parity, outside every disk); else the distance to the nearest wall."""
    ins = inside_walls(segs, arcs, x, y)
    for j in range(disks.shape[0]):
        qx = x - disks[j].cx
        qy = y - disks[j].cy
        if qx * qx + qy * qy < disks[j].r * disks[j].r:
            ins = False
    if ins:
        return 0.0
    return wall_distance(segs, arcs, disks, x, y)


#: the check's Taylor series: its degree, and its step as a fraction of the radius (root
#: test over the last half of the terms): the truncation is about ``(1/4)^SERIES_N``
SERIES_N = 28
SERIES_STEP = 0.25


@_jit
def series_coef(Y, V, k, uc, a, pw):
    """The Taylor series ``a[0..SERIES_N]`` of the bar ``y'' = -k sum_j uc[j] y^j`` from
    ``(Y, V)``, and the step within which :func:`series_advance` uses it, from the powers
    ``y(t)^j`` (rows of the scratch ``pw``) as Cauchy products."""
    n_c = uc.shape[0]
    a[0] = Y
    a[1] = V
    for n in range(SERIES_N - 1):
        pw[0, n] = 1.0 if n == 0 else 0.0
        f = uc[0] * pw[0, n]
        for j in range(1, n_c):
            acc = 0.0
            for i in range(n + 1):
                acc += pw[j - 1, i] * a[n - i]
            pw[j, n] = acc
            f += uc[j] * acc
        a[n + 2] = -k * f / ((n + 1) * (n + 2))
    lr = INF  # log of the radius (table lengths are O(1))
    for n in range(SERIES_N // 2, SERIES_N + 1):
        c = abs(a[n])
        if c > 0.0:
            lr = min(lr, -math.log(c) / n)
    return SERIES_STEP * math.exp(lr)


@_jit
def series_advance(Y, V, k, uc, dt):
    """The bar moved by ``dt >= 0`` on ``y'' = -k U'(y)``: steps of :func:`series_coef`'s
    length, each from the state the last one reached (no projection)."""
    if k == 0.0 or dt <= 0.0:
        return Y + V * max(dt, 0.0), V
    a = np.empty(SERIES_N + 1)
    pw = np.empty((uc.shape[0], SERIES_N + 1))
    while dt > 0.0:
        h = series_coef(Y, V, k, uc, a, pw)
        if h >= dt:
            return nm.series_at(a, SERIES_N, dt)
        Y, V = nm.series_at(a, SERIES_N, h)
        dt -= h
    return Y, V


@_jit
def bar_at(Y, V, k, uc, dt):
    """The bar ``dt`` after ``(Y, V)``: the harmonic spring ``k`` (``uc`` empty) exactly,
    else ``y'' = -k sum_j uc[j] y^j`` (:func:`series_advance`)."""
    if uc.shape[0] == 0:
        return nm.advance_bar(Y, V, k, dt)
    return series_advance(Y, V, k, uc, dt)


@_jit
def bar_curvature(Y, V, k, uc, M, h):
    """A bound of ``|y_b''|`` on ``[0, h]`` from ``(Y, V)``, ``M >= |y_b''|`` everywhere:
    ``|y_b| <= r = |Y| + |V| h + M h^2/2`` there, so ``|y_b''| <= k sum_j |uc_j| r^j``
    (harmonic: ``k r``); at most ``M``."""
    r = abs(Y) + abs(V) * h + 0.5 * M * h * h
    if uc.shape[0] == 0:
        Ml = k * r
    else:
        Ml = 0.0
        for j in range(uc.shape[0] - 1, -1, -1):
            Ml = Ml * r + abs(uc[j])
        Ml *= k
    return min(Ml, M)


@_jit
def bar_scan(a0, b0, side, Y0, V0, k, M, ta, tb, tol, max_iter, uc):
    """Validated minimum of ``f(t) = side (a0 + b0 t - y_b(t))`` on ``[ta, tb]``.

    ``y_b`` starts at ``(Y0, V0)`` at ``t = 0`` (:func:`bar_at`); ``M >= |y_b''|``. Returns
    ``(f_min, iterations, unresolved)``: the least ``f`` evaluated, below ``-tol`` if and
    only if the scan found a crossing, and ``unresolved = 1`` if the bound could not be
    brought above ``-tol`` within ``max_iter`` evaluations or a relative step of 1e-15.
    """
    Yu, Vu = bar_at(Y0, V0, k, uc, ta)
    fu = side * (a0 + b0 * ta - Yu)
    fpu = side * (b0 - Vu)
    fmin = fu
    if fu < -tol:
        return fmin, 1, 0
    u = ta
    h = tb - ta
    it = 0
    hmin = 1e-15 * max(1.0, abs(tb))
    # an integrated bar: one series serves every trial point within its reach from ua
    n_c = uc.shape[0]
    a = np.empty(SERIES_N + 1)
    pw = np.empty((max(n_c, 1), SERIES_N + 1))
    ua = u
    hu = series_coef(Yu, Vu, k, uc, a, pw) if n_c > 0 and k != 0.0 else INF
    while u < tb:
        if it >= max_iter:
            return fmin, it, 1
        it += 1
        w = u + h
        if w >= tb:
            w = tb
        hh = w - u
        if n_c == 0:
            Yw, Vw = nm.advance_bar(Y0, V0, k, w)
        elif k == 0.0:
            Yw, Vw = Yu + Vu * hh, Vu
        else:
            if w - ua > hu and u > ua:
                ua = u
                hu = series_coef(Yu, Vu, k, uc, a, pw)
            if w - ua <= hu:
                Yw, Vw = nm.series_at(a, SERIES_N, w - ua)
            else:
                Yw, Vw = series_advance(Yu, Vu, k, uc, hh)
        fw = side * (a0 + b0 * w - Yw)
        fpw = side * (b0 - Vw)
        if fw < fmin:
            fmin = fw
        if fw < -tol:
            return fmin, it, 0
        Ml = bar_curvature(Yu, Vu, k, uc, M, hh)
        q = 0.125 * Ml * hh * hh
        lb = min(fu, fw, fu + 0.5 * fpu * hh - q, fw - 0.5 * fpw * hh - q)
        if lb >= -tol or hh <= hmin:
            if lb < -tol:
                return fmin, it, 1
            u = w
            fu = fw
            fpu = fpw
            Yu = Yw
            Vu = Vw
            h = 2.0 * hh
        else:
            h = 0.5 * hh
    return fmin, it, 0


@_jit
def bar_along(Y0, V0, Yc, Vc, sc, k, uc, s, dt):
    """``(Yc, Vc, sc, y_b, v_b)``: the bar at ``s + dt`` of a flight from ``(Y0, V0)``;
    ``(Yc, Vc)`` at ``sc <= s`` is carried along, so a flight integrates once."""
    if uc.shape[0] == 0:
        yb, vb = nm.advance_bar(Y0, V0, k, s + dt)
        return Yc, Vc, sc, yb, vb
    if s > sc:
        Yc, Vc = series_advance(Yc, Vc, k, uc, s - sc)
        sc = s
    yb, vb = series_advance(Yc, Vc, k, uc, dt)
    return Yc, Vc, sc, yb, vb


@_jit
def flight(segs, arcs, disks, xmin, xmax, rest, two, has_gap, gh, gc, gx, x, y, vx, vy,
           Y0, V0, k, M2, A, side, side_ok, T, tol, tol_x, check_bar, max_refl, max_iter,
           repair, uc):
    """Propagate one flight of duration ``T`` through the fixed walls, checking the bar.

    Straight from ``(x, y)``, ``(vx, vy)`` between fixed walls, reflected at each (corner
    repair as the generic kernel's); each piece over the bar's span (shrunk by ``tol_x``
    at both ends) is scanned (:func:`bar_scan`) on the particle's side, which for a
    two-sided bar is taken where the path enters the span (not judged within ``tol`` of
    the bar). ``check_bar`` False: no bar or gap checks (a sticking episode).

    Returns ``(x, y, vx, vy, side, side_ok, reflections, f_min, scan_iterations,
    unresolved, ambiguous, t_gap, x_gap, y_b_gap, capped)``: the state at ``T``; the least
    bar gap (``inf`` if none scanned); the first crossing of the gap's line more than
    ``tol_x`` from both ends (``t_gap = -1`` if none), with the bar then; ``capped`` if
    ``max_refl`` reflections did not reach ``T``. ``repair``: first push a start within
    ``NEAR`` of a wall back inside, as the kernels do after an event.
    """
    s = 0.0
    s_lo = 0.0  # the time reached is s + s_lo (compensated: a ROB leg folds thousands of walls)
    n_refl = 0
    f_min = INF
    its = 0
    unres = 0
    amb = 0
    t_gap = -1.0
    x_gap = 0.0
    yb_gap = 0.0
    speed = math.sqrt(vx * vx + vy * vy)
    lo = xmin + tol_x
    hi = xmax - tol_x
    Yc, Vc, sc = Y0, V0, 0.0
    walls = (segs, arcs, disks)
    counts = np.zeros(1, TALLY)[0]  # the shadow's wall hits (not compared with the kernel's)
    if repair and ob.near(walls, x, y, EV_NONE, -1):
        # not the initial state, which kernels take as it is (repairing it made false alarms)
        x, y, vx, vy = ob.relocate(walls, x, y, vx, vy, counts)
    while True:
        tw, kind, idx = ob.earliest(walls, x, y, vx, vy)
        rem = (T - s) - s_lo
        last = tw >= rem
        dtp = rem if last else tw
        if check_bar:
            # ---------------------------------------------- the bar on this piece
            ta, tb = nm.bar_range(x, vx, lo, hi, dtp)
            if ta < tb:
                if two and (ta > 0.0 or not side_ok):
                    Yc, Vc, sc, Ya, _ = bar_along(Y0, V0, Yc, Vc, sc, k, uc, s, ta)
                    g = y + vy * ta - rest - Ya
                    if abs(g) > tol:
                        side = 1.0 if g > 0.0 else -1.0
                        side_ok = True
                    else:
                        side_ok = False
                        amb += 1
                if side_ok or not two:
                    sd = side if two else 1.0
                    za = sd * (y + vy * ta - rest)
                    zb = sd * (y + vy * tb - rest)
                    if not (za > A + tol and zb > A + tol):  # within the bar's reach
                        Yc, Vc, sc, Ys, Vs = bar_along(Y0, V0, Yc, Vc, sc, k, uc, s, 0.0)
                        fm, it, un = bar_scan(y - rest, vy, sd, Ys, Vs, k, M2, ta, tb, tol,
                                              max_iter, uc)
                        its += it
                        unres += un
                        if fm < f_min:
                            f_min = fm
            # ---------------------------------------------- the gap's line
            if has_gap and vy != 0.0 and t_gap < 0.0:
                tg = (gh - y) / vy
                if tg > 0.0 and tg < dtp:
                    away_start = (s + tg) * speed > tol_x
                    away_end = (rem - tg) * speed > tol_x
                    xc = x + vx * tg
                    if away_start and away_end and abs(xc - gc) <= gx:
                        t_gap = s + tg
                        x_gap = xc
                        Yc, Vc, sc, yb_gap, _ = bar_along(Y0, V0, Yc, Vc, sc, k, uc, s, tg)
        if last:
            x += vx * dtp
            y += vy * dtp
            break
        # ---------------------------------------------- reflect at the wall
        x += vx * tw
        y += vy * tw
        s, e = two_sum(s, tw)
        s_lo += e
        vx, vy = ob.reflect(walls, kind, idx, x, y, vx, vy, counts)
        n_refl += 1
        if ob.near(walls, x, y, kind, idx):
            x, y, vx, vy = ob.relocate(walls, x, y, vx, vy, counts)
        if n_refl >= max_refl:
            break
    return (x, y, vx, vy, side, side_ok, n_refl, f_min, its, unres, amb, t_gap, x_gap, yb_gap,
            not last)


__all__ = ["SERIES_N", "SERIES_STEP", "bar_along", "bar_at", "bar_curvature", "bar_scan",
           "flight", "inside_walls", "outside_depth", "series_advance", "series_coef",
           "wall_distance"]
