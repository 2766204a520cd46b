"""The ROB-specialised kernel against the generic one: registration, agreement, invariants."""

import math

import numpy as np
import pytest

from slowfast.direct import Bar, Table, initial_states, simulate
from slowfast.direct.engine import get_kernel
from slowfast.direct.walls import Harmonic
from slowfast.errors import ParameterError

from . import naive
from .kernel_checks import assert_ensembles_agree, assert_same_run, both


def test_rob_table_uses_the_plugin_kernel(tables):
    from slowfast.plugins import load

    assert tables["rob"].kernel == "rob"
    assert "rob" in load().direct_kernels
    assert get_kernel("rob") is not get_kernel("generic")
    # forcing the generic kernel runs a different loop (its own root iteration count)
    st = initial_states(tables["rob"], 1e-4, 1.0, 0.9, 4, np.random.default_rng(0))
    a, b = both(tables["rob"], 1e-4, st, np.array([0.0, 1.0]))
    assert a.counters["root_iterations"] != b.counters["root_iterations"]


def test_rob_kernel_rejects_other_tables(tables):
    t = tables["stadium"]
    st = initial_states(t, 1e-3, 1.0, 0.9, 2, np.random.default_rng(0))
    with pytest.raises(ParameterError, match="ROB-shaped"):
        simulate(t, 1e-3, 1.0, *st, np.array([0.0, 1.0]), kernel="rob")


@pytest.mark.parametrize("m", [1e-3, 1e-5, 1e-7])
@pytest.mark.parametrize("fraction", [0.9, 0.1])
def test_agrees_with_generic_on_short_runs(tables, m, fraction):
    """Same initial states: same events, final states equal to ~1e-8 before chaos acts."""
    table = tables["rob"]
    st = initial_states(table, m, 1.0, fraction, 60, np.random.default_rng(4))
    t_end = 0.6 * math.sqrt(m / 1e-3) + 0.02
    a, b = both(table, m, st, np.linspace(0.0, t_end, 7))
    assert b.counters["bar_collisions"] > 100
    assert_same_run(a, b)


@pytest.mark.parametrize("m", [1e-2, 0.3])
def test_slow_particles_agree_with_generic_and_brute_force(tables, m):
    """Vertical speeds comparable to the bar's: catch-ups, slow hits, no missed root."""
    table = tables["rob"]
    rng = np.random.default_rng(8)
    n = 30
    y0 = rng.uniform(-0.1, 0.1, n)
    v0 = rng.uniform(-0.8, 0.8, n)
    px, py = table.sample_positions(rng, y0)
    pvx = rng.choice([-0.7, 0.7], n)
    pvy = rng.uniform(-1.5, 1.5, n)
    st = (y0, v0, px, py, pvx, pvy)
    a, b = both(table, m, st, np.array([0.0, 1.0, 2.0]))  # ~n/2 bar hits per unit time
    assert b.counters["bar_collisions"] > 5
    assert_same_run(a, b, fields=("y", "v"))
    for i in range(0, n, 3):
        Y, V, ep = naive.run(table, m, tuple(float(s[i]) for s in st), 2.0, h=2e-4)
        assert b.y[i, -1] == pytest.approx(Y, abs=1e-6)
        assert b.v[i, -1] == pytest.approx(V, abs=1e-6)
        assert b.E_p[i, -1] == pytest.approx(ep, abs=1e-6)


def test_sticking_matches_generic(tables):
    """Particles resting on a bar that accelerates into them (both chambers)."""
    table = tables["rob"]
    y0 = np.array([-0.12, 0.12, -0.05])
    v0 = np.array([0.3, -0.2, -0.4])
    side = np.array([1.0, -1.0, 1.0])
    py = y0 + side * 1e-15
    px = np.array([0.3, 0.6, 0.9])
    pvx = np.array([0.7, -0.7, 0.7])
    pvy = v0 - side * 1e-14
    st = (y0, v0, px, py, pvx, pvy)
    a, b = both(table, 1e-3, st, np.linspace(0.0, 3.0, 13), check_inside=False)
    assert b.counters["sticking_episodes"] >= 3
    assert_same_run(a, b)
    assert np.abs(b.diagnostics["max_energy_drift"]).max() < 1e-12


def test_frozen_bar_agrees_with_generic(tables):
    table = tables["rob"]
    st = list(initial_states(table, 1e-3, 1.0, 0.5, 40, np.random.default_rng(2)))
    a, b = both(table, 1e-3, st, np.array([0.0, 0.5, 1.0]), frozen=True)
    assert_same_run(a, b, fields=("E_p",), atol=1e-12)
    np.testing.assert_allclose(b.y, np.repeat(st[0][:, None], 3, axis=1))


def test_bar_on_the_right_wall_is_mirrored(tables):
    """A ROB whose bar hangs from x = L runs mirrored and agrees with the generic kernel."""
    base = tables["rob"]
    L = 2.0
    t = Table(segments=base.segments, arcs=(), bar=Bar(1.0, L, 0.0, two_sided=True), gaps=(),
              wall=Harmonic(81.0), d=1, area_fn=base.area_fn, perimeter_fn=base.perimeter_fn,
              horizontal_speed=base.horizontal_speed, y_range=base.y_range, name="rob-right",
              kernel="rob")
    st = initial_states(t, 1e-4, 1.0, 0.9, 40, np.random.default_rng(6))
    a, b = both(t, 1e-4, st, np.linspace(0.0, 0.3, 4))
    assert b.counters["bar_collisions"] > 100
    assert_same_run(a, b, fields=("y", "E_p"))


def test_delta_ke_statistically_equal(tables):
    """Independent ensembles, one per kernel: Delta KE(t) agrees within its errors."""
    assert_ensembles_agree(tables["rob"], 1e-4, 1500, np.linspace(0.0, 15.0, 4),
                           lambda s: 0.5 * s.v**2 - s.E_p)  # per member Delta KE, d = 1


def test_million_collisions_energy_and_inside(tables):
    table = tables["rob"]
    rng = np.random.default_rng(21)
    s = initial_states(table, 1e-7, 1.0, 0.5, 8, rng)
    out = simulate(table, 1e-7, 1.0, *s, np.linspace(0.0, 250.0, 51))
    c = out.counters
    assert c["bar_collisions"] > 1e6
    assert c["aborted_members"] == 0
    assert np.abs(out.diagnostics["max_energy_drift"]).max() < 1e-10
    assert out.diagnostics["max_violation"].max() < 1e-9
    assert out.diagnostics["min_particle_height"].min() >= -1.0
    assert np.all(out.E_p >= 0)
    # no trend: the signed drifts are round-off sized
    assert np.abs(out.diagnostics["energy_drift"]).max() < 1e-11
