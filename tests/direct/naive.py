"""Slow, obviously correct twins of the direct kernels (plain Python, math module).

The bar collision is found by brute force: ``g(t)`` (particle height minus bar
height, times the side) is scanned on a fine grid with the exact ``cos``/``sin``
bar motion, and the first sign change is bisected. Fixed walls use the closed
forms written out once more, independently of the kernels' packing.
"""

from __future__ import annotations

import math


def bar_pos(Y, V, k, t):
    w = math.sqrt(k)
    if w == 0:
        return Y + V * t, V
    return (Y * math.cos(w * t) + V / w * math.sin(w * t),
            V * math.cos(w * t) - Y * w * math.sin(w * t))


def first_bar_root(yp, vy, rest, side, Y, V, k, t_max, h):
    """First t in (0, t_max) with ``side (yp + vy t - rest - y_b(t)) = 0`` (scan+bisect)."""
    def g(t):
        return side * (yp + vy * t - rest - bar_pos(Y, V, k, t)[0])

    t0 = 0.0
    n = int(math.ceil(t_max / h))
    for i in range(1, n + 1):
        t1 = min(i * h, t_max)
        g1 = g(t1)
        if g1 <= 0.0:
            a, b = t0, t1
            for _ in range(200):
                c = 0.5 * (a + b)
                if g(c) > 0:
                    a = c
                else:
                    b = c
            return a
        t0 = t1
    return math.inf


def collide(vp, vb, m):
    return (2 * vb - (1 - m) * vp) / (1 + m), ((1 - m) * vb + 2 * m * vp) / (1 + m)


def seg_hit(seg, x, y, vx, vy, t_min=1e-15):
    """Time to the segment ``seg`` (hit from its left side only), beyond ``t_min``."""
    (x0, y0, x1, y1) = seg
    dx, dy = x1 - x0, y1 - y0
    nx, ny = -dy, dx
    vn = nx * vx + ny * vy
    if vn >= 0:
        return math.inf
    t = (nx * (x - x0) + ny * (y - y0)) / -vn
    if t <= t_min:
        return math.inf
    s = ((x + vx * t - x0) * dx + (y + vy * t - y0) * dy) / (dx * dx + dy * dy)
    return t if 0 <= s <= 1 else math.inf


def arc_hit(arc, x, y, vx, vy):
    cx, cy, r, th0, th1 = arc
    qx, qy = x - cx, y - cy
    a = vx * vx + vy * vy
    b = qx * vx + qy * vy
    c = qx * qx + qy * qy - r * r
    disc = b * b - a * c
    if disc < 0:
        return math.inf
    t = (-b + math.sqrt(disc)) / a
    if t <= 1e-12:
        return math.inf
    ang = math.atan2(qy + vy * t, qx + vx * t) % (2 * math.pi)
    return t if th0 - 1e-12 <= ang <= th1 + 1e-12 else math.inf


def reflect(vx, vy, nx, ny):
    f = 2 * (vx * nx + vy * ny) / (nx * nx + ny * ny)
    return vx - f * nx, vy - f * ny


def run(table, m, state, t_end, h=1e-4):
    """Plain event loop of one member (no gaps, no sticking) up to ``t_end``.

    Returns the final ``(y_b, v_b, E_p)`` from the exact free motion at ``t_end``.
    """
    Y, V, x, y, vx, vy = state
    k = table.k
    bar = table.bar
    side = 1.0 if (not bar.two_sided or y >= bar.rest_height + Y) else -1.0
    segs = [(s.x0, s.y0, s.x1, s.y1) for s in table.segments]
    arcs = [(a.cx, a.cy, a.r, a.theta0, a.theta1) for a in table.arcs]
    t = 0.0
    while True:
        best, what = math.inf, None
        for s in segs:
            ts = seg_hit(s, x, y, vx, vy)
            if ts < best:
                best, what = ts, ("seg", s)
        for a in arcs:
            ta = arc_hit(a, x, y, vx, vy)
            if ta < best:
                best, what = ta, ("arc", a)
        # the bar, while the particle is over it
        lo, hi = 0.0, best
        if vx > 0:
            lo, hi = max(0.0, (bar.x_min - x) / vx), min(hi, (bar.x_max - x) / vx)
        elif vx < 0:
            lo, hi = max(0.0, (bar.x_max - x) / vx), min(hi, (bar.x_min - x) / vx)
        if lo < hi:
            s_side = side
            if lo > 0 and bar.two_sided:
                yb = bar_pos(Y, V, k, lo)[0]
                s_side = 1.0 if y + vy * lo >= bar.rest_height + yb else -1.0
            if lo > 0:
                # the scan restarts at the entry point
                Yl, Vl = bar_pos(Y, V, k, lo)
                tb = lo + first_bar_root(y + vy * lo, vy, bar.rest_height, s_side, Yl, Vl, k,
                                         hi - lo, h)
            else:
                tb = first_bar_root(y, vy, bar.rest_height, s_side, Y, V, k, hi, h)
            if lo > 0 and lo < best:
                side = s_side
            if tb < best:
                best, what = tb, ("bar", None)
        if t + best >= t_end:
            dt = t_end - t
            Y, V = bar_pos(Y, V, k, dt)
            ep = 0.5 * m * (vy * vy + (vx * vx if table.d == 2 else 0.0))
            return Y, V, ep
        t += best
        x += vx * best
        y += vy * best
        Y, V = bar_pos(Y, V, k, best)
        kind, obj = what
        if kind == "seg":
            x0, y0, x1, y1 = obj
            vx, vy = reflect(vx, vy, -(y1 - y0), x1 - x0)
        elif kind == "arc":
            vx, vy = reflect(vx, vy, x - obj[0], y - obj[1])
        else:
            vy, V = collide(vy, V, m)
