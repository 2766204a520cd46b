"""The obstacle contract, kind by kind (segment, arc, disk) and over all kinds.

Each kind's hitting time against a brute-force scan of the path, its reflection (``|v|``
kept, the normal component reversed), its distance (zero on the obstacle); the search
over all kinds compares in the order segments, arcs, disks, and the corner repair counts
each kind on its own counter. Only the small obstacle functions compile here.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slowfast.direct.toolkit import obstacles as ob
from slowfast.direct.toolkit.records import (
    ARC,
    DISK,
    EV_ARC,
    EV_DISK,
    EV_NONE,
    EV_SEG,
    SEGMENT,
    new_tally,
)


def segments(*ends):
    """Segment rows ``a -> b`` with the unit inward normal on the left."""
    w = np.zeros(len(ends), SEGMENT)
    for i, (ax, ay, bx, by) in enumerate(ends):
        L = math.hypot(bx - ax, by - ay)
        nx, ny = -(by - ay) / L, (bx - ax) / L
        w[i] = (ax, ay, bx, by, nx, ny, 2.0 / (nx * nx + ny * ny), 1.0 / L**2)
    return w


def arcs(*rows):
    """Arc rows ``(cx, cy, r, theta0, theta1)``, counter-clockwise from theta0."""
    w = np.zeros(len(rows), ARC)
    for i, (cx, cy, r, t0, t1) in enumerate(rows):
        w[i] = (cx, cy, r, math.cos(t0), math.sin(t0), math.cos(t1), math.sin(t1),
                t1 - t0 > math.pi)
    return w


def disks(*rows):
    w = np.zeros(len(rows), DISK)
    for i, row in enumerate(rows):
        w[i] = row
    return w


#: one obstacle of each kind, each with the side the particle starts on
SEG = segments((-1.0, -1.0, 1.0, -1.0))  # the floor, table above
ARC1 = arcs((0.0, 0.0, 1.0, -0.5, 2.5))  # most of the unit circle, table inside
DISK1 = disks((0.3, 0.2, 0.25))  # a scatterer, table outside
KIND = {"segment": (ob.segment, SEG), "arc": (ob.arc, ARC1), "disk": (ob.disk, DISK1)}


def beyond(name, x, y):
    """Beyond the obstacle's line or circle (numpy, independent of the kernels' arithmetic)?"""
    if name == "segment":
        return y < -1.0
    if name == "arc":
        return x * x + y * y > 1.0
    return (x - 0.3) ** 2 + (y - 0.2) ** 2 < 0.25**2


def on_it(name, x, y):
    """Is a point of the line or circle a point of the obstacle?"""
    if name == "segment":
        return abs(x) <= 1.0
    if name == "arc":
        return np.mod(np.arctan2(y, x) + 0.5, 2 * math.pi) <= 3.0
    return True


def brute_time(name, x, y, vx, vy, t_max=6.0, n=100_000):
    """The first grid time beyond the line or circle, if the path crosses it on the obstacle."""
    ts = np.linspace(0.0, t_max, n)[1:]
    hit = np.flatnonzero(beyond(name, x + vx * ts, y + vy * ts))
    if len(hit) == 0 or not on_it(name, x + vx * ts[hit[0]], y + vy * ts[hit[0]]):
        return math.inf
    return ts[hit[0]]


start = st.tuples(st.floats(-0.7, 0.7), st.floats(-0.7, 0.7), st.floats(0, 2 * math.pi))


@pytest.mark.parametrize("name", sorted(KIND))
@given(p=start)
@settings(max_examples=60, deadline=None)
def test_hit_time_is_the_first_crossing_of_a_brute_force_scan(name, p):
    kind, w = KIND[name]
    x, y, phi = p
    if beyond(name, x, y) or abs(kind.distance(w, 0, x, y)) < 1e-3:
        return  # starts beyond (or on) the obstacle: not a flight towards it
    vx, vy = math.cos(phi), math.sin(phi)
    t = kind.time(w, 0, x, y, vx, vy)
    ref = brute_time(name, x, y, vx, vy)
    step = 6.0 / 100_000
    if math.isinf(ref):
        # the scan may only miss a graze shorter than its step
        assert math.isinf(t) or abs(kind.distance(w, 0, x + vx * t, y + vy * t)) < 1e-9
    else:
        assert ref - 2 * step <= t <= ref + 1e-12
        assert abs(kind.distance(w, 0, x + vx * t, y + vy * t)) < 1e-12


@pytest.mark.parametrize("name", sorted(KIND))
@given(where=st.floats(0.05, 0.95), phi=st.floats(0, 2 * math.pi), speed=st.floats(0.1, 10))
@settings(max_examples=60, deadline=None)
def test_reflection_keeps_the_speed_and_reverses_the_normal_component(name, where, phi, speed):
    kind, w = KIND[name]
    if name == "segment":
        x, y, nx, ny = -1.0 + 2.0 * where, -1.0, 0.0, 1.0
    elif name == "arc":
        th = -0.5 + 3.0 * where
        x, y, nx, ny = math.cos(th), math.sin(th), -math.cos(th), -math.sin(th)
    else:
        th = 2 * math.pi * where
        nx, ny = math.cos(th), math.sin(th)
        x, y = 0.3 + 0.25 * nx, 0.2 + 0.25 * ny
    assert abs(kind.distance(w, 0, x, y)) < 1e-15  # zero on the obstacle
    vx, vy = speed * math.cos(phi), speed * math.sin(phi)
    rx, ry = kind.reflect(w, 0, x, y, vx, vy)
    assert math.hypot(rx, ry) == pytest.approx(speed, rel=4e-16)
    assert rx * nx + ry * ny == pytest.approx(-(vx * nx + vy * ny), abs=4e-15 * speed)
    assert rx * -ny + ry * nx == pytest.approx(vx * -ny + vy * nx, abs=4e-15 * speed)


def test_the_search_compares_segments_then_arcs_then_disks():
    walls = (SEG, ARC1, DISK1)
    # straight down from above the disk: the disk first
    assert ob.earliest(walls, 0.3, 0.9, 0.0, -1.0) == (pytest.approx(0.45), EV_DISK, 0)
    # down beside it: the floor (the arc is open below, theta in (-pi, -0.5) misses it)
    t, kind, i = ob.earliest(walls, -0.5, 0.0, 0.0, -1.0)
    assert (kind, i) == (EV_SEG, 0) and t == pytest.approx(1.0)
    # to the right: the arc
    t, kind, i = ob.earliest(walls, 0.0, 0.6, 1.0, 0.0)
    assert (kind, i) == (EV_ARC, 0) and t == pytest.approx(0.8)
    # a tie between a segment and an arc at the same point goes to the segment
    tie = (segments((1.0, -1.0, 1.0, 1.0)), arcs((0.0, 0.0, 1.0, -1.0, 1.0)), disks())
    assert ob.earliest(tie, 0.0, 0.0, 1.0, 0.0)[1:] == (EV_SEG, 0)
    # nothing ahead
    assert ob.earliest((SEG, arcs(), disks()), 0.0, 0.0, 0.0, 1.0) == (math.inf, EV_NONE, -1)


def test_each_kind_counts_on_its_own_counter():
    walls = (SEG, ARC1, DISK1)
    tally = new_tally(1)
    for kind in (EV_SEG, EV_ARC, EV_DISK, EV_DISK):
        ob.reflect(walls, kind, 0, 0.0, -1.0, 0.0, -1.0, tally[0])
    assert (tally["wall"][0], tally["arc"][0], tally["disk"][0]) == (1, 1, 2)
    # a particle a hair inside the disk, moving in: put back on the rim and reflected
    x, y = 0.3, 0.2 + 0.25 * (1 - 1e-15)
    assert ob.near(walls, x, y, EV_NONE, -1) and not ob.near(walls, x, y, EV_DISK, 0)
    x2, y2, vx, vy = ob.relocate(walls, x, y, 0.0, -1.0, tally[0])
    assert (vx, vy) == (0.0, 1.0) and y2 == pytest.approx(0.45, abs=1e-16)
    assert (tally["wall"][0], tally["arc"][0], tally["disk"][0]) == (1, 1, 3)
    assert 0.0 < tally["max_violation"][0] < 1e-15
