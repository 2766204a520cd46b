"""Fixed obstacles, one module per kind, and the steps a kernel takes over all of them.

A kind (:mod:`.segment`, :mod:`.arc`, :mod:`.disk`) supplies, for row ``i`` of its wall
array ``w``: ``time`` (first strictly positive hitting time, or ``inf``), ``reflect``
(at the point ``(x, y)`` on it), ``distance`` (signed, positive on the table's side),
``near`` (branch-free: within ``NEAR``, a corner repair may be due), ``repair`` (put a
particle that round-off left beyond it back, reflect it if still moving out), its event
code ``EVENT`` and counter ``COUNTER`` (``docs/toolkit.md``, "Obstacles"). :data:`KINDS`
is their order in every search (strict ``<``: the first found wins a tie), and a kernel
passes its walls as the tuple ``walls = (segments, arcs, disks)`` in that order. The
sliding gap (:mod:`.gap`) and the bar (:mod:`.bar`) move with the bar: a kernel searches
them itself, after the fixed ones.
"""

from __future__ import annotations

from ..arith import INF, fast, inline
from ..records import EV_NONE
from . import arc, disk, segment

#: the fixed kinds, in the order of every search
KINDS = (segment, arc, disk)


@inline
def earliest(walls, x, y, vx, vy):
    """``(t, kind, index)`` of the first fixed obstacle on the path; ``(inf, EV_NONE, -1)``."""
    segs, arcs, disks = walls
    t_ev, kind, idx = INF, EV_NONE, -1
    for i in range(segs.shape[0]):
        t = segment.time(segs, i, x, y, vx, vy)
        if t < t_ev:
            t_ev, kind, idx = t, segment.EVENT, i
    for j in range(arcs.shape[0]):
        t = arc.time(arcs, j, x, y, vx, vy)
        if t < t_ev:
            t_ev, kind, idx = t, arc.EVENT, j
    for j in range(disks.shape[0]):
        t = disk.time(disks, j, x, y, vx, vy)
        if t < t_ev:
            t_ev, kind, idx = t, disk.EVENT, j
    return t_ev, kind, idx


@inline
def fixed(kind):
    """Is ``kind`` the event code of a fixed obstacle?"""
    return kind == segment.EVENT or kind == arc.EVENT or kind == disk.EVENT


@inline
def reflect(walls, kind, i, x, y, vx, vy, tally):
    """Reflect at obstacle ``(kind, i)`` (the particle is on it) and count the hit."""
    segs, arcs, disks = walls
    if kind == segment.EVENT:
        tally.wall += 1
        return segment.reflect(segs, i, x, y, vx, vy)
    if kind == arc.EVENT:
        tally.arc += 1
        return arc.reflect(arcs, i, x, y, vx, vy)
    tally.disk += 1
    return disk.reflect(disks, i, x, y, vx, vy)


@fast
def near(walls, x, y, kind, i):
    """Could :func:`relocate` have anything to do? Branch-free, so cheap after every event.

    The obstacle just reflected from (``(kind, i)``; any other kind for none) is left
    out: the particle sits on it but moves away from it, so its next hitting time is
    found correctly even if round-off left it a few ulps outside; only a *second*
    obstacle within ``NEAR`` (a corner hit) needs the repair.
    """
    segs, arcs, disks = walls
    skip_seg = i if kind == segment.EVENT else -1
    skip_arc = i if kind == arc.EVENT else -1
    skip_disk = i if kind == disk.EVENT else -1
    hit = False
    for s in range(segs.shape[0]):
        hit = hit | (segment.near(segs, s, x, y) & (s != skip_seg))
    for j in range(arcs.shape[0]):
        hit = hit | (arc.near(arcs, j, x, y) & (j != skip_arc))
    for j in range(disks.shape[0]):
        hit = hit | (disk.near(disks, j, x, y) & (j != skip_disk))
    return hit


@fast
def relocate(walls, x, y, vx, vy, tally):
    """Repair round-off at every obstacle in turn (each kind's ``repair``): ``(x, y, vx, vy)``.

    Counts the reflections (a simultaneous corner hit) in ``tally`` and raises its
    ``max_violation`` to the largest distance a particle was put back. The cheap distance
    test comes first in every ``repair``, so a particle away from every wall costs one
    dot product per segment and one squared radius per arc or disk.
    """
    segs, arcs, disks = walls
    viol = 0.0
    nw = 0
    na = 0
    nd = 0
    for s in range(segs.shape[0]):
        x, y, vx, vy, v, h = segment.repair(segs, s, x, y, vx, vy)
        viol = max(viol, v)
        nw += h
    for j in range(arcs.shape[0]):
        x, y, vx, vy, v, h = arc.repair(arcs, j, x, y, vx, vy)
        viol = max(viol, v)
        na += h
    for j in range(disks.shape[0]):
        x, y, vx, vy, v, h = disk.repair(disks, j, x, y, vx, vy)
        viol = max(viol, v)
        nd += h
    tally.wall += nw
    tally.arc += na
    tally.disk += nd
    if viol > tally.max_violation:
        tally.max_violation = viol
    return x, y, vx, vy


__all__ = ["KINDS", "arc", "disk", "earliest", "fixed", "near", "reflect", "relocate",
           "segment"]
