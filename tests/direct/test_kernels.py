"""Collision law, bar root finder against brute force, and the event loop against its twin."""

import math
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

from slowfast.cache import jit
from slowfast.direct import simulate
from slowfast.direct import toolkit as kern
from slowfast.direct.toolkit import arith
from slowfast.direct.toolkit import numerics as nm
from slowfast.direct.toolkit.records import EV_EXIT, EV_SEG, EV_SEP

from . import naive
from .kernel_checks import slow_states
from .test_obstacles import segments

masses = st.floats(1e-12, 1 - 1e-9)
vels = st.floats(-1e4, 1e4, allow_nan=False, allow_subnormal=False)
TINY = 1e-290  # velocities this small underflow; no physical scale is near them
#: the kernels' flavour (contraction allowed), compiled in memory
kern_jit = jit(fastmath={"contract"}, error_model="numpy", cache=False)


@given(m=masses, vp=vels, vb=st.floats(-10, 10, allow_subnormal=False))
@example(m=1e-9, vp=-3e4 + 1e-3, vb=1.0)
@settings(max_examples=300, deadline=None)
def test_collision_law_conserves_energy_and_momentum(m, vp, vb):
    vp2, vb2 = kern.collide(vp, vb, m)
    e0 = 0.5 * vb**2 + 0.5 * m * vp**2
    e1 = 0.5 * vb2**2 + 0.5 * m * vp2**2
    scale = 0.5 * vb**2 + 0.5 * m * vp**2 + 1e-300
    assert abs(e1 - e0) <= 1e-14 * scale + 1e-300
    p0 = vb + m * vp
    p1 = vb2 + m * vp2
    assert abs(p1 - p0) <= 1e-14 * (abs(vb) + m * abs(vp) + abs(vb2) + m * abs(vp2)) + TINY
    # and it is the textbook law
    ref_p, ref_b = naive.collide(vp, vb, m)
    assert vp2 == pytest.approx(ref_p, rel=1e-12, abs=1e-12 * (abs(vp) + abs(vb)) + TINY)
    assert vb2 == pytest.approx(ref_b, rel=1e-12, abs=1e-12 * (abs(vp) + abs(vb)) + TINY)


def test_collision_round_off_is_a_random_walk():
    """Signed energy drift over many collisions: no trend (|mean| << spread)."""
    import numba

    @numba.njit
    def drift(n, m, seed):
        np.random.seed(seed)
        vb, vp = 0.9, -math.sqrt(0.2 / m)
        e0 = 0.5 * vb * vb + 0.5 * m * vp * vp
        for _ in range(n):
            vp, vb = kern.collide(-abs(vp), vb, m)
            if np.random.random() < 0.5:
                vb = -vb
        return (0.5 * vb * vb + 0.5 * m * vp * vp - e0) / e0

    for m in (1e-7, 1e-3):
        d = np.array([drift(200_000, m, s) for s in range(16)])
        # a trend of 1e-16 per collision would give |mean| ~ 2e-11
        assert abs(d.mean()) < 3 * d.std() / 4 + 1e-15
        assert np.abs(d).max() < 1e-12


def _g(t, yp, vy, Y, V, k):
    return yp + vy * t - naive.bar_pos(Y, V, k, t)[0]


@given(
    Y=st.floats(-0.15, 0.15), V=st.floats(-1.4, 1.4), gap=st.floats(1e-9, 1.0),
    vy=st.one_of(st.floats(-2.0, 2.0), st.floats(-3e3, 3e3)),
)
@example(Y=0.0, V=-1.0, gap=1e-9, vy=-1.0)  # slow: relative speed vanishes at the root
@example(Y=0.0, V=5.960464477539063e-08, gap=1e-9, vy=0.0)  # TOL/|g'| = 1.7e-5 in time
@example(Y=-0.125, V=4.110969925836243e-248, gap=0.125, vy=0.0)  # |f'| tiny: no false touch
@example(Y=0.125, V=4.110969925836243e-248, gap=1.0, vy=0.0)
@settings(max_examples=200, deadline=None)
def test_bar_root_agrees_with_brute_force(Y, V, gap, vy):
    k, t1 = 81.0, 1.0
    yp = Y + gap
    t, *_ = kern.first_root(yp, vy, -1.0, Y, V, k, 0.0, t1)
    ref = naive.first_bar_root(yp, vy, 0.0, 1.0, Y, V, k, t1, 2e-4)
    if math.isinf(ref):
        # brute force may only miss a sub-grid graze: then the gap must be tiny there
        assert math.isinf(t) or abs(_g(t, yp, vy, Y, V, k)) < 1e-9
    else:
        # never after the true first root, and the particle within TOL of the bar there
        assert t <= ref + 1e-9
        assert abs(_g(t, yp, vy, Y, V, k)) < 2 * kern.TOL
        # accepting at a gap <= TOL moves the time by up to TOL/|g'| (slow approach)
        slope = abs(vy - naive.bar_pos(Y, V, k, ref)[1])
        assert t == pytest.approx(ref, abs=1e-6 + 2 * kern.TOL / max(slope, 1e-300))


@pytest.mark.parametrize("delta", [-1e-6, -1e-9, 1e-9, 1e-6])
@pytest.mark.parametrize("Ystar", [0.02, 0.15])
def test_grazing(delta, Ystar):
    """Particle tangent to the decelerating bar at t*, offset by delta: hit iff delta < 0."""
    k, tstar = 81.0, 0.05
    Vstar = 0.4
    # bar state at 0 such that it is at (Ystar, Vstar) at tstar
    Y0, V0 = naive.bar_pos(Ystar, Vstar, k, -tstar)
    vy = Vstar
    yp = Ystar + delta - vy * tstar
    assert _g(0.0, yp, vy, Y0, V0, k) > 0
    t, *_ = kern.first_root(yp, vy, -1.0, Y0, V0, k, 0.0, 1.0)
    if delta > 0:
        assert math.isinf(t) or t > tstar + 0.01
    else:
        ref = naive.first_bar_root(yp, vy, 0.0, 1.0, Y0, V0, k, tstar, 1e-6)
        assert ref == pytest.approx(tstar - math.sqrt(2 * -delta / (k * Ystar)), rel=1e-3)
        assert t <= ref + 1e-12
        assert -1e-13 < _g(t, yp, vy, Y0, V0, k) <= 2 * kern.TOL


# the stadium's members the stem-cap kernel cannot hold run its generic kernel (10 s cold)
@pytest.mark.parametrize("name", ["rob", pytest.param("stadium", marks=pytest.mark.slow)])
@pytest.mark.parametrize("m", [1e-2, 0.3])
def test_event_loop_agrees_with_slow_twin(tables, name, m):
    """Short random trajectories, slow particles included, final state compared."""
    table = tables[name]
    n = 12
    y0, v0, px, py, pvx, pvy = slow_states(table, np.random.default_rng(7), n,
                                           y_scale=0.15 if name == "rob" else 1.0)
    if name == "rob":
        pvx = np.sign(pvx) * 0.7
    t_end = 2.0
    s = simulate(table, m, 1.0, y0, v0, px, py, pvx, pvy, np.array([0.0, t_end]))
    assert s.counters["bar_collisions"] > 0
    for i in range(n):
        Y, V, ep = naive.run(table, m, (y0[i], v0[i], px[i], py[i], pvx[i], pvy[i]), t_end,
                             h=2e-4)
        assert s.y[i, -1] == pytest.approx(Y, abs=1e-6)
        assert s.v[i, -1] == pytest.approx(V, abs=1e-6)
        assert s.E_p[i, -1] == pytest.approx(ep, abs=1e-6)


@given(a=st.floats(-1e100, 1e100, allow_subnormal=False),
       b=st.floats(-1e100, 1e100, allow_subnormal=False))
@settings(max_examples=300, deadline=None)
def test_error_free_products_and_sums_are_exact(a, b):
    """Inlined into a contracting caller (the kernels' flavour), they stay exact."""
    p, ep, s, es = _error_free(a, b)
    if abs(p) > 1e-200:  # (below, the product's error is not representable)
        assert Fraction(p) + Fraction(ep) == Fraction(a) * Fraction(b)
    assert Fraction(s) + Fraction(es) == Fraction(a) + Fraction(b)


def test_a_ride_ties_go_to_the_later_candidate_only_on_request():
    """A vertical wall at the bar's end (x = 1) is met when the ride leaves the span: every
    wall takes the wall (it flips v_x and the ride goes on; leaving there left a Sinai
    rider free on a bar pressing into it); a separation at the exit's time goes to the
    separation on the springy walls, to the exit on the prescribed wall (``tie``)."""
    wall = segments((1.0, -1.0, 1.0, 1.0))
    assert _ride(wall, 1.57, False)[:3] == (1.0, EV_SEG, 0)
    assert _ride(wall, 1.57, True)[:3] == (1.0, EV_SEG, 0)
    none = segments()
    assert _ride(none, 1.0, False)[:3] == (1.0, EV_SEP, -1)
    assert _ride(none, 1.0, True)[:3] == (1.0, EV_EXIT, -1)


@kern_jit
def _error_free(a, b):
    p, ep = arith.two_prod(a, b)
    s, es = arith.two_sum(a, b)
    return p, ep, s, es


@kern_jit
def _ride(segs, t_sep, tie):
    # riding at x = 0 with vx = 1 on the span [-1, 1]: the exit at t = 1
    return nm.ride_search(segs, 0.0, 1.0, 0.0, t_sep, 1.0, 0, tie, nm.spring_root,
                          nm.first_root_b, (0.5, 0.0, 1.0, 1.0, 1.0))
