"""The straight wall: a :data:`~..records.SEGMENT` row ``a -> b`` with the table on its left.

Its distance is ``n.(p - a)`` (``n`` the unit inward normal: positive inside); a hit counts
within ``END`` of the segment's length beyond its ends, so a path through the joint of two
walls cannot miss both by round-off.
"""

from __future__ import annotations

from ..arith import END, INF, NEAR, exact, fast, fma
from ..records import EV_SEG

EVENT = EV_SEG
COUNTER = "wall"


@fast
def time(w, i, x, y, vx, vy):
    """First strictly positive hitting time of segment ``i`` (approach from inside) or inf."""
    s = w[i]
    nx = s.nx
    ny = s.ny
    vn = nx * vx + ny * vy
    if vn >= 0.0:
        return INF
    ax = s.ax
    ay = s.ay
    t = (nx * (x - ax) + ny * (y - ay)) / (-vn)
    if not t > 0.0:
        return INF
    hx = x + vx * t - ax
    hy = y + vy * t - ay
    p = (hx * (s.bx - ax) + hy * (s.by - ay)) * s.inv_len2
    if p < -END or p > 1.0 + END:
        return INF
    return t


@exact
def nn_minus_1(nx, ny):
    """``n.n - 1`` exactly (to ~1e-32): products by ``fma``, the sum by Knuth's two-sum.
    A constant of the wall: where the walls are compile-time constants it folds away."""
    p1 = nx * nx
    p2 = ny * ny
    sm = p1 + p2
    bb = sm - p1
    lo = ((p1 - (sm - bb)) + (p2 - bb)) + (fma(nx, nx, -p1) + fma(ny, ny, -p2))
    return (sm - 1.0) + lo


@exact
def reflect(w, i, x, y, vx, vy):
    """Specular reflection at segment ``i`` (anywhere on it: ``x, y`` are not read):
    ``v - f n`` with ``f = 2 (v.n)/(n.n)`` rounded once, from its exact value.

    Why not ``f = (v.n) * two_nn``: for the unit normals of :meth:`Table.pack
    <slowfast.direct.geometry.Table.pack>`, ``n.n`` is a fraction of an ulp from 1 and
    ``2/(n.n)`` rounds to the same double at every hit, so ``|v|^2`` would change by the
    same relative amount at every reflection off a wall, and the energy drift linearly
    with the wall hits; a product by ``2 + 1 ulp`` is biased too. Here ``v.n`` is carried
    to twice the precision (``fma``, Fast2Sum), divided by ``1 + (n.n - 1)`` to first
    order (:func:`nn_minus_1`, exact) and doubled: ``f`` takes one unbiased rounding. (A
    normal far from unit, which ``Table.pack`` never makes, keeps ``(v.n) * two_nn``.)
    Compiled without contraction: the error-free transformations need every operation
    rounded as written.
    """
    s = w[i]
    nx = s.nx
    ny = s.ny
    a = nx * vx
    b = ny * vy
    p = a + b
    dn = nn_minus_1(nx, ny)
    if abs(dn) < 1e-8:
        # the exact error of p = a + b by Fast2Sum (the larger magnitude first: a select,
        # not a branch), shorter than the two-sum's chain; the products' by fma
        a_big = abs(a) >= abs(b)
        big = a if a_big else b
        small = b if a_big else a
        e = (small - (p - big)) + ((fma(nx, vx, -a) + fma(ny, vy, -b)) - p * dn)
        g = p + e  # (v.n)/(n.n), rounded once
        return fma(-g, 2.0 * nx, vx), fma(-g, 2.0 * ny, vy)
    f = p * s.two_nn
    return vx - f * nx, vy - f * ny


@fast
def distance(w, i, x, y):
    """Signed distance from the line of segment ``i`` (positive on the table's side)."""
    return w[i].nx * (x - w[i].ax) + w[i].ny * (y - w[i].ay)


@fast
def near(w, i, x, y):
    """Within ``NEAR`` of segment ``i``'s line (or beyond it): branch-free."""
    return distance(w, i, x, y) < NEAR


@fast
def repair(w, i, x, y, vx, vy):
    """Corner repair at segment ``i``: ``(x, y, vx, vy, violation, hits)``.

    A particle within ``NEAR`` of the wall (and over it, ends widened by ``END``) that
    round-off left outside is put back onto its line; one still moving out is reflected.
    """
    s = w[i]
    ax = s.ax
    ay = s.ay
    nx = s.nx
    ny = s.ny
    dist = nx * (x - ax) + ny * (y - ay)
    if dist >= NEAR:
        return x, y, vx, vy, 0.0, 0
    p = ((x - ax) * (s.bx - ax) + (y - ay) * (s.by - ay)) * s.inv_len2
    if p < -END or p > 1.0 + END:
        # (ends widened as for hits, or a particle a hair past both walls' ends at a
        # joint, moving out, is claimed by neither)
        return x, y, vx, vy, 0.0, 0
    viol = 0.0
    if dist < 0.0:
        viol = -dist
        x -= dist * nx
        y -= dist * ny
    if nx * vx + ny * vy < 0.0:
        vx, vy = reflect(w, i, x, y, vx, vy)
        return x, y, vx, vy, viol, 1
    return x, y, vx, vy, viol, 0


__all__ = ["COUNTER", "EVENT", "distance", "near", "nn_minus_1", "reflect", "repair", "time"]
