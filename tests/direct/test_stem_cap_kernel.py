"""The stem-and-cap kernel (stadium, mushroom) against the generic one."""

import math

import numpy as np
import pytest

from slowfast.direct import initial_states, simulate
from slowfast.direct.engine import get_kernel
from slowfast.errors import ParameterError


def _both(table, m, state, t_grid, **kw):
    a = simulate(table, m, 1.0, *state, t_grid, kernel="generic", **kw)
    b = simulate(table, m, 1.0, *state, t_grid, **kw)
    return a, b


EVENTS = ("bar_collisions", "wall_events", "arc_events", "gap_events", "sticking_episodes",
          "aborted_members")


@pytest.mark.parametrize("name", ["stadium", "mushroom"])
def test_tables_use_the_plugin_kernel(tables, name):
    from slowfast.plugins import load

    assert tables[name].kernel == "stem-cap"
    assert "stem-cap" in load().direct_kernels
    assert get_kernel("stem-cap") is not get_kernel("generic")


def test_rejects_other_tables(tables):
    t = tables["rob"]
    st = initial_states(t, 1e-3, 1.0, 0.9, 2, np.random.default_rng(0))
    with pytest.raises(ParameterError, match="stem-and-cap"):
        simulate(t, 1e-3, 1.0, *st, np.array([0.0, 1.0]), kernel="stem-cap")


@pytest.mark.parametrize("name", ["stadium", "mushroom"])
@pytest.mark.parametrize("m", [1e-3, 1e-5, 1e-7])
@pytest.mark.parametrize("fraction", [0.9, 0.1])
def test_agrees_with_generic_on_short_runs(tables, name, m, fraction):
    """Same initial states: the same events, and the same states to round-off."""
    table = tables[name]
    st = initial_states(table, m, 1.0, fraction, 60, np.random.default_rng(4))
    t_end = 0.3 * math.sqrt(m / 1e-3)
    a, b = _both(table, m, st, np.linspace(0.0, t_end, 7))
    for key in EVENTS:
        assert a.counters[key] == b.counters[key], key
    assert b.counters["arc_events"] > 50 and b.counters["bar_collisions"] > 20
    np.testing.assert_allclose(b.y, a.y, atol=1e-8)
    np.testing.assert_allclose(b.v, a.v, atol=1e-8)
    np.testing.assert_allclose(b.E_p, a.E_p, atol=1e-8)


@pytest.mark.parametrize("name", ["stadium", "mushroom"])
@pytest.mark.parametrize("m", [1e-2, 0.3])
def test_slow_particles_agree_with_generic(tables, name, m):
    """Speeds comparable to the bar's: catch-ups from below, slow hits, throat changes."""
    table = tables[name]
    rng = np.random.default_rng(9)
    n = 40
    y0 = rng.uniform(-0.8, 0.8, n)
    v0 = rng.uniform(-0.5, 0.5, n)
    px, py = table.sample_positions(rng, y0)
    speed = rng.uniform(0.05, 3.0, n)
    ang = rng.uniform(0, 2 * np.pi, n)
    st = (y0, v0, px, py, speed * np.cos(ang), speed * np.sin(ang))
    a, b = _both(table, m, st, np.array([0.0, 1.0, 2.0]))
    assert b.counters["bar_collisions"] > 5
    for key in EVENTS:
        assert a.counters[key] == b.counters[key], key
    np.testing.assert_allclose(b.y, a.y, atol=1e-8)
    np.testing.assert_allclose(b.v, a.v, atol=1e-8)
    np.testing.assert_allclose(b.E_p, a.E_p, atol=1e-8)


def test_sticking_matches_generic(tables):
    table = tables["mushroom"]
    y0 = np.array([-0.8, -0.6, -0.9])
    v0 = np.array([0.3, -0.2, 0.1])
    px = np.array([0.1, -0.2, 0.5])
    py = table.bar.rest_height + y0 + 1e-15
    pvx = np.array([0.0, 0.05, 0.4])
    pvy = v0 - 1e-14
    a, b = _both(table, 1e-3, (y0, v0, px, py, pvx, pvy), np.linspace(0.0, 10.0, 21),
                 check_inside=False)
    assert b.counters["sticking_episodes"] >= 2
    for key in EVENTS:
        assert a.counters[key] == b.counters[key], key
    np.testing.assert_allclose(b.y, a.y, atol=1e-8)
    np.testing.assert_allclose(b.E_p, a.E_p, atol=1e-8)
    assert np.abs(b.diagnostics["max_energy_drift"]).max() < 1e-12


def test_frozen_bar_agrees_with_generic(tables):
    table = tables["mushroom"]
    st = list(initial_states(table, 1e-3, 1.0, 0.5, 40, np.random.default_rng(2)))
    a, b = _both(table, 1e-3, st, np.array([0.0, 0.5, 1.0]), frozen=True)
    for key in EVENTS:
        assert a.counters[key] == b.counters[key], key
    np.testing.assert_allclose(b.E_p, a.E_p, rtol=1e-12)


@pytest.mark.parametrize("name", ["stadium", "mushroom"])
def test_delta_ke_statistically_equal(tables, name):
    """Independent ensembles, one per kernel: Delta KE(t) agrees within its errors."""
    table = tables[name]
    n, m = 800, 1e-3
    t_grid = np.linspace(0.0, 40.0, 5)
    runs = []
    for seed, kernel in ((12, "generic"), (13, None)):
        st = initial_states(table, m, 1.0, 0.9, n, np.random.default_rng(seed))
        s = simulate(table, m, 1.0, *st, t_grid, kernel=kernel)
        assert s.counters["aborted_members"] == 0
        runs.append(0.5 * s.v**2 + 0.5 * table.k * s.y**2)
    a, b = runs
    diff = a.mean(axis=0) - b.mean(axis=0)
    se = np.sqrt(a.var(axis=0) / n + b.var(axis=0) / n)
    assert np.all(np.abs(diff[1:]) < 4.5 * se[1:])
    assert abs(b.mean(axis=0)[-1] - b.mean(axis=0)[0]) > 5 * se[-1]


def test_members_the_shape_cannot_hold_run_generic(tables):
    """A bar whose energy could reach the cap: that member runs with the generic kernel."""
    table = tables["mushroom"]
    st = [np.asarray(a, float).copy() for a in
          initial_states(table, 1e-3, 1.0, 0.9, 3, np.random.default_rng(3))]
    st[1][1] += 3.0  # member 1: bar amplitude above l0
    a, b = _both(table, 1e-3, st, np.array([0.0, 0.05, 0.1]))
    for key in EVENTS:
        assert a.counters[key] == b.counters[key], key
    np.testing.assert_allclose(b.y, a.y, atol=1e-8)
    np.testing.assert_allclose(b.E_p, a.E_p, atol=1e-8)


def test_particle_at_rest_in_the_stem_is_hit_by_the_bar(tables):
    table = tables["mushroom"]
    y0, v0 = np.array([-0.5]), np.array([0.6])
    px, py = np.array([0.1]), np.array([table.bar.rest_height - 0.5 + 0.3])
    zero = np.zeros(1)
    a, b = _both(table, 1e-2, (y0, v0, px, py, zero, zero), np.array([0.0, 2.0]))
    assert b.counters["bar_collisions"] >= 1
    for key in EVENTS:
        assert a.counters[key] == b.counters[key], key
    np.testing.assert_allclose(b.y, a.y, atol=1e-8)
