"""The circular arc seen from inside: an :data:`~..records.ARC` row (centre, radius, the
unit vectors ``a0``/``a1`` to its ends, counter-clockwise from ``a0``).

Its distance is ``r - |q|`` (``q`` from the centre: positive inside); a hit counts within
``END`` of the radius beyond its ends.
"""

from __future__ import annotations

import math

from ..arith import END, INF, NEAR, exact, fast, fma
from ..records import EV_ARC

EVENT = EV_ARC
COUNTER = "arc"


@exact
def reflect_circle(cx, cy, x, y, vx, vy):
    """Specular reflection at the point ``(x, y)`` of a circle of centre ``(cx, cy)``:
    ``v - f q``, ``q = (x, y) - c``, with ``f = 2 (q.v)/(q.q)`` rounded once from its exact
    value.

    Why not ``2 (q.v)/(q.q)`` as written: every hit point lies on the circle, so ``q.q``
    rounds to the same few doubles next to ``r^2`` at every hit, a fixed relative error
    that makes ``|v|`` drift steadily. Here ``q.v`` and ``q.q`` are carried to twice the
    precision (``fma``, two-sum) and the quotient gets one correction step, so ``f`` is
    rounded once from its exact value. Compiled without contraction, as the error-free
    transformations need.
    """
    qx = x - cx
    qy = y - cy
    return reflect_q(qx, qy, 1.0 / (qx * qx + qy * qy), vx, vy)


@exact
def reflect_q(qx, qy, inv, vx, vy):
    """:func:`reflect_circle`'s ``v - f q`` given ``inv``, any approximation of ``1/(q.q)``
    to within ~1e-13 relative (``1/r^2`` of the circle: the hit point is on it).

    ``f0 = 2 (q.v) inv`` is off by that much; the residual ``2 (q.v) - f0 (q.q)``,
    exact to first order from ``q.v`` and ``q.q`` carried to twice the precision
    (``fma``; Fast2Sum, the larger magnitude first), times ``inv`` corrects it to
    ~1e-29: ``f`` is rounded once from its exact value, with no division on the chain.
    """
    a = qx * vx
    b = qy * vy
    p = a + b
    a_big = abs(a) >= abs(b)
    big = a if a_big else b
    small = b if a_big else a
    p_lo = (small - (p - big)) + (fma(qx, vx, -a) + fma(qy, vy, -b))
    c = qx * qx
    d = qy * qy
    D = c + d
    D_lo = (min(c, d) - (D - max(c, d))) + (fma(qx, qx, -c) + fma(qy, qy, -d))
    p2 = 2.0 * p
    f0 = p2 * inv
    # 2 (p + p_lo) - f0 (D + D_lo), exactly to first order: the quotient's residual
    res = fma(-f0, D, p2) + (2.0 * p_lo - f0 * D_lo)
    f = fma(res, inv, f0)
    return fma(-f, qx, vx), fma(-f, qy, vy)



@fast
def on_arc(w, j, qx, qy):
    """Is the direction ``q`` (from the centre) within arc ``j``'s angular range?"""
    a = w[j]
    c0 = a.a0x * qy - a.a0y * qx >= 0.0  # cross(a0, q)
    c1 = qx * a.a1y - qy * a.a1x >= 0.0  # cross(q, a1)
    big = a.big
    return (big & (c0 | c1)) | ((not big) & c0 & c1)


@fast
def on_arc_near(w, j, qx, qy):
    """:func:`on_arc` with the range widened by ``END`` of the radius at both ends, for hits."""
    a = w[j]
    tol = -END * a.r
    c0 = a.a0x * qy - a.a0y * qx >= tol
    c1 = qx * a.a1y - qy * a.a1x >= tol
    big = a.big
    return (big & (c0 | c1)) | ((not big) & c0 & c1)


@fast
def time(w, j, x, y, vx, vy):
    """First strictly positive time the particle reaches arc ``j`` from inside, or inf."""
    qx = x - w[j].cx
    qy = y - w[j].cy
    r = w[j].r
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
    if not on_arc_near(w, j, qx + vx * t, qy + vy * t):
        return INF
    return t


@fast
def reflect(w, j, x, y, vx, vy):
    """Specular reflection at the point ``(x, y)`` of arc ``j`` (:func:`reflect_q`)."""
    r = w[j].r
    return reflect_q(x - w[j].cx, y - w[j].cy, 1.0 / (r * r), vx, vy)


@fast
def distance(w, j, x, y):
    """Signed distance from arc ``j``'s circle (positive inside)."""
    return w[j].r - math.hypot(x - w[j].cx, y - w[j].cy)


@fast
def near(w, j, x, y):
    """Within ``NEAR`` (relative) of arc ``j`` or beyond it, within its angular range."""
    qx = x - w[j].cx
    qy = y - w[j].cy
    r_in = w[j].r * (1.0 - NEAR)
    return (qx * qx + qy * qy > r_in * r_in) & on_arc(w, j, qx, qy)


@fast
def repair(w, j, x, y, vx, vy):
    """Corner repair at arc ``j``: ``(x, y, vx, vy, violation, hits)``: a particle a hair
    outside is put back onto the circle; one still moving out is reflected."""
    qx = x - w[j].cx
    qy = y - w[j].cy
    r = w[j].r
    q2 = qx * qx + qy * qy
    r_in = r * (1.0 - NEAR)
    if q2 <= r_in * r_in or not on_arc_near(w, j, qx, qy):
        return x, y, vx, vy, 0.0, 0
    rr = math.sqrt(q2)
    viol = 0.0
    hit = 0
    if rr > r_in:
        if rr > r:
            viol = rr - r
            x = w[j].cx + qx * (r / rr)
            y = w[j].cy + qy * (r / rr)
        if qx * vx + qy * vy > 0.0:
            vx, vy = reflect(w, j, x, y, vx, vy)
            hit = 1
    return x, y, vx, vy, viol, hit


__all__ = ["COUNTER", "EVENT", "distance", "near", "on_arc", "on_arc_near", "reflect",
           "reflect_circle", "reflect_q", "repair", "time"]
