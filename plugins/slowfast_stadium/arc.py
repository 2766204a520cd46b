"""The cap's arc, shared by the stem-cap hooks (templates cannot import each other): the
exit time of a chord, and the repair of a particle creeping along the arc once round-off
has taken its angle to it (docs/reliability.md)."""

import math

from slowfast.cache import jit
from slowfast.direct.toolkit import INF

CREEP = 8.0 * 2.0**-52  # how far inside the arc a creeping particle is put back
CREEPING = -2  # the event index of such an arc event (walls are >= 0, none is -1)


@jit(fastmath={"contract"}, error_model="numpy")
def arc_exit(qx, qy, vx, vy, a, inv_a, r2):
    """Time at which the line from ``q`` (relative to the centre) leaves the circle, or inf.

    The larger root of ``|q + v t|^2 = r^2`` in its cancellation-free form; the
    particle is inside the disk, or outside it on a path that enters (coming up the
    stem through the open diameter).
    """
    b = qx * vx + qy * vy
    c = qx * qx + qy * qy - r2
    disc = b * b - a * c
    if disc < 0.0:
        disc = 0.0  # a grazing path, rounded
    sq = math.sqrt(disc)
    if b <= 0.0:
        return (sq - b) * inv_a
    t = -c / (b + sq)
    return t if t > 0.0 else INF


@jit(fastmath={"contract"}, error_model="numpy", inline="always")
def creep_inside(x, yp, cx, cy, r):
    """``(x, y)`` moved a few ulps inside the circle, so that the next chord is not empty
    (on the circle itself a path along the tangent leaves it at once: a stall)."""
    qx = x - cx
    qy = yp - cy
    f = r * (1.0 - CREEP) / math.sqrt(qx * qx + qy * qy)
    return cx + qx * f, cy + qy * f
