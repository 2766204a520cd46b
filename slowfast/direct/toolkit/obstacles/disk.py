"""The disk: a fixed scatterer seen from outside, a :data:`~..records.DISK` row (centre and
radius). Its distance is ``|q| - r`` (``q`` from the centre: positive on the table's side).
"""

from __future__ import annotations

import math

from ..arith import INF, NEAR, fast
from ..records import EV_DISK
from .arc import reflect  # a disk's row has the arc's centre and radius fields

EVENT = EV_DISK
COUNTER = "disk"


@fast
def time(w, j, x, y, vx, vy):
    """First strictly positive time the particle reaches disk ``j`` from outside, or inf.

    The smaller root of ``|q + v t|^2 = r^2`` in its cancellation-free form
    ``c/(-b + sqrt(b^2 - a c))``; only an approaching path (``b = q.v < 0``) can hit. A
    particle that round-off left inside the disk gets ``t <= 0``, hence inf:
    :func:`repair` puts it back.
    """
    qx = x - w[j].cx
    qy = y - w[j].cy
    b = qx * vx + qy * vy
    if b >= 0.0:
        return INF
    r = w[j].r
    a = vx * vx + vy * vy
    c = qx * qx + qy * qy - r * r
    disc = b * b - a * c
    if disc < 0.0:
        return INF
    t = c / (math.sqrt(disc) - b)
    if not t > 0.0:
        return INF
    return t


@fast
def distance(w, j, x, y):
    """Signed distance from disk ``j`` (positive outside it, on the table's side)."""
    return math.hypot(x - w[j].cx, y - w[j].cy) - w[j].r


@fast
def near(w, j, x, y):
    """Within ``NEAR`` (relative) of disk ``j`` or inside it."""
    qx = x - w[j].cx
    qy = y - w[j].cy
    r_out = w[j].r * (1.0 + NEAR)
    return qx * qx + qy * qy < r_out * r_out


@fast
def repair(w, j, x, y, vx, vy):
    """Corner repair at disk ``j``: ``(x, y, vx, vy, violation, hits)``: a particle that
    round-off left inside is put back onto the circle; one still moving in is reflected."""
    qx = x - w[j].cx
    qy = y - w[j].cy
    r = w[j].r
    q2 = qx * qx + qy * qy
    r_out = r * (1.0 + NEAR)
    if q2 >= r_out * r_out:
        return x, y, vx, vy, 0.0, 0
    rr = math.sqrt(q2)
    viol = 0.0
    if rr < r:
        viol = r - rr
        if rr > 0.0:
            x = w[j].cx + qx * (r / rr)
            y = w[j].cy + qy * (r / rr)
    if qx * vx + qy * vy < 0.0:
        vx, vy = reflect(w, j, x, y, vx, vy)
        return x, y, vx, vy, viol, 1
    return x, y, vx, vy, viol, 0


__all__ = ["COUNTER", "EVENT", "distance", "near", "reflect", "repair", "time"]
