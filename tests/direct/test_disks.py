"""Disks (convex scatterers hit from outside) in the core: geometry, contract, generic kernel."""

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slowfast.direct import Bar, Disk, Segment, Table, run_ensemble
from slowfast.direct.toolkit.obstacles import disk
from slowfast.direct.toolkit.records import DISK
from slowfast.direct.walls import Harmonic
from slowfast.errors import ParameterError
from slowfast.testing import mean_free_path

TWO_DISKS = (Disk(0.3, 0.5, 0.25), Disk(-0.45, 0.0, 0.2))


def box(disks=TWO_DISKS, k=4.0):
    """A box over a springy floor at -1, with disks; no specialised kernel."""
    segs = (Segment(1, -1.8, 1, 1), Segment(1, 1, -1, 1), Segment(-1, 1, -1, -1.8),
            Segment(-1, -1.8, 1, -1.8))
    ymax = math.sqrt(2.0 / k)
    holes = sum(math.pi * c.r**2 for c in disks)
    rims = sum(2 * math.pi * c.r for c in disks)
    return Table(segments=segs, arcs=(), disks=tuple(disks), bar=Bar(-1, 1, -1.0), gaps=(),
                 wall=Harmonic(k), d=2, area_fn=lambda yb: 2.0 * (2.0 - yb) - holes,
                 perimeter_fn=lambda yb: 2.0 * (2.0 - yb) + 4.0 + rims,
                 y_range=(-1.02 * ymax, 1.02 * ymax), name="disks")


def _brute_disk_time(q, v, r, t_max=20.0, n=400_000):
    ts = np.linspace(0.0, t_max, n)
    d2 = (q[0] + v[0] * ts) ** 2 + (q[1] + v[1] * ts) ** 2 - r * r
    hit = np.flatnonzero(d2[1:] <= 0.0)
    return math.inf if len(hit) == 0 else ts[hit[0] + 1]


@given(ang=st.floats(0, 2 * math.pi), dist=st.floats(0.51, 3.0),
       aim=st.floats(-1.2, 1.2), speed=st.floats(0.1, 10.0))
@settings(max_examples=80, deadline=None)
def test_disk_time_is_the_first_positive_time_or_inf(ang, dist, aim, speed):
    r = 0.5
    q = (dist * math.cos(ang), dist * math.sin(ang))
    # aim at the centre, turned by `aim` radians
    phi = math.atan2(-q[1], -q[0]) + aim
    v = (speed * math.cos(phi), speed * math.sin(phi))
    disks = np.zeros(1, DISK)
    disks[0] = (0.0, 0.0, r)
    t = disk.time(disks, 0, q[0], q[1], v[0], v[1])
    ref = _brute_disk_time(q, v, r, t_max=30.0 / speed)
    if math.isinf(ref):
        # brute force may only miss a sub-grid graze
        assert math.isinf(t) or abs(math.hypot(q[0] + v[0] * t, q[1] + v[1] * t) - r) < 1e-9
    else:
        assert t > 0 and t == pytest.approx(ref, abs=2 * 30.0 / speed / 400_000)
        assert math.hypot(q[0] + v[0] * t, q[1] + v[1] * t) == pytest.approx(r, abs=1e-12)
        # reflected at the hit point, it leaves: no second hit
        x, y = q[0] + v[0] * t, q[1] + v[1] * t
        vx, vy = disk.reflect(disks, 0, x, y, v[0], v[1])
        assert disk.time(disks, 0, x, y, vx, vy) == math.inf


def test_table_checks_disks():
    with pytest.raises(ParameterError, match="not strictly inside"):
        box((Disk(0.9, 0.0, 0.2),))
    with pytest.raises(ParameterError, match="overlap"):
        box((Disk(0.0, 0.5, 0.3), Disk(0.4, 0.5, 0.2)))
    with pytest.raises(ParameterError, match="bar's reach"):
        box((Disk(0.0, -0.4, 0.2),))
    with pytest.raises(ParameterError, match="radius"):
        Disk(0.0, 0.0, -1.0)
    t = box()
    assert not t.inside(np.array([0.3]), np.array([0.5]), 0.0)[0]  # in a disk
    assert t.inside(np.array([0.3]), np.array([0.8]), 0.0)[0]


@pytest.mark.slow  # the generic kernel for this table (6 s cold); the fast tier has the sinai
# example's disks
def test_generic_kernel_conserves_energy_and_keeps_out_of_disks():
    t = box()
    rng = np.random.default_rng(2)
    total = 0
    for m in (1e-4, 1e-2):
        s = run_ensemble(t, m, 1.0, 0.5, 8, 40.0 * math.sqrt(m / 1e-4), 5, rng)
        c = s.counters
        assert c["arc_events"] == 0  # disks count on their own
        total += c["disk_events"]
        assert c["aborted_members"] == 0
        assert np.abs(s.diagnostics["max_energy_drift"]).max() < 1e-10
        assert s.diagnostics["max_violation"].max() < 1e-9
    assert total > 10_000


@pytest.mark.slow  # the generic kernel for this table (6 s cold); the sinai example's Santalo
# check stays in the fast tier
def test_santalo_with_disks():
    t = box()
    mfp, santalo, s = mean_free_path(t, -0.2, 20_000, 30.0, np.random.default_rng(5))
    assert mfp == pytest.approx(santalo, rel=0.005)
    assert s.diagnostics["max_violation"].max() < 1e-9
