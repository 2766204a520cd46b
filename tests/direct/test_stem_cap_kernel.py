"""The stem-and-cap kernel (stadium, mushroom) against the generic one."""

import math

import numpy as np
import pytest

from slowfast.direct import initial_states, simulate
from slowfast.direct.engine import get_kernel
from slowfast.errors import ParameterError

from .kernel_checks import assert_ensembles_agree, assert_same_run, both, slow_states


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


# the stadium's generic kernel compiles for 10 s: the fast tier compares on the mushroom
# (the same hooks; the stadium's table has no throat)
STADIUM_SLOW = pytest.param("stadium", marks=pytest.mark.slow)


@pytest.mark.parametrize("name", [STADIUM_SLOW, "mushroom"])
@pytest.mark.parametrize("m", [1e-3, 1e-5, 1e-7])
@pytest.mark.parametrize("fraction", [0.9, 0.1])
def test_agrees_with_generic_on_short_runs(tables, name, m, fraction):
    """Same initial states: the same events, and the same states to round-off."""
    table = tables[name]
    st = initial_states(table, m, 1.0, fraction, 60, np.random.default_rng(4))
    t_end = 0.3 * math.sqrt(m / 1e-3)
    a, b = both(table, m, st, np.linspace(0.0, t_end, 7))
    assert b.counters["arc_events"] > 50 and b.counters["bar_collisions"] > 20
    assert_same_run(a, b)


@pytest.mark.parametrize("name", [STADIUM_SLOW, "mushroom"])
@pytest.mark.parametrize("m", [1e-2, 0.3])
def test_slow_particles_agree_with_generic(tables, name, m):
    """Speeds comparable to the bar's: catch-ups from below, slow hits, throat changes."""
    table = tables[name]
    st = slow_states(table, np.random.default_rng(9), 40, y_scale=1.6)
    a, b = both(table, m, st, np.array([0.0, 1.0, 2.0]))
    assert b.counters["bar_collisions"] > 5
    assert_same_run(a, b, fields=("y", "v", "E_p",))


def test_sticking_matches_generic(tables):
    table = tables["mushroom"]
    y0 = np.array([-0.8, -0.6, -0.9])
    v0 = np.array([0.3, -0.2, 0.1])
    px = np.array([0.1, -0.2, 0.5])
    py = table.bar.rest_height + y0 + 1e-15
    pvx = np.array([0.0, 0.05, 0.4])
    pvy = v0 - 1e-14
    a, b = both(table, 1e-3, (y0, v0, px, py, pvx, pvy), np.linspace(0.0, 10.0, 21),
                 check_inside=False)
    assert b.counters["sticking_episodes"] >= 2
    assert_same_run(a, b, fields=("y", "E_p",))
    assert np.abs(b.diagnostics["max_energy_drift"]).max() < 1e-12


def test_frozen_bar_agrees_with_generic(tables):
    table = tables["mushroom"]
    st = list(initial_states(table, 1e-3, 1.0, 0.5, 40, np.random.default_rng(2)))
    a, b = both(table, 1e-3, st, np.array([0.0, 0.5, 1.0]), frozen=True)
    assert_same_run(a, b, fields=("E_p",), atol=1e-12)


@pytest.mark.parametrize("name", [STADIUM_SLOW, "mushroom"])
def test_delta_ke_statistically_equal(tables, name):
    """Independent ensembles, one per kernel: the bar energy's mean agrees within its errors."""
    table = tables[name]
    assert_ensembles_agree(table, 1e-3, 800, np.linspace(0.0, 40.0, 5),
                           lambda s: 0.5 * s.v**2 + 0.5 * table.k * s.y**2)


def test_members_the_shape_cannot_hold_run_generic(tables):
    """A bar whose energy could reach the cap: that member runs with the generic kernel."""
    table = tables["mushroom"]
    st = [np.asarray(a, float).copy() for a in
          initial_states(table, 1e-3, 1.0, 0.9, 3, np.random.default_rng(3))]
    st[1][1] += 3.0  # member 1: bar amplitude above l0
    a, b = both(table, 1e-3, st, np.array([0.0, 0.05, 0.1]))
    assert_same_run(a, b, fields=("y", "E_p",))


def test_particle_at_rest_in_the_stem_is_hit_by_the_bar(tables):
    table = tables["mushroom"]
    y0, v0 = np.array([-0.5]), np.array([0.6])
    px, py = np.array([0.1]), np.array([table.bar.rest_height - 0.5 + 0.3])
    zero = np.zeros(1)
    a, b = both(table, 1e-2, (y0, v0, px, py, zero, zero), np.array([0.0, 2.0]))
    assert b.counters["bar_collisions"] >= 1
    assert_same_run(a, b, fields=("y",))
