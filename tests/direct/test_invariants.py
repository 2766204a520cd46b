"""Long-run invariants, geometry, billiard identities (Santalo, trapped cap volume)."""

import math

import numpy as np
import pytest

from slowfast.direct import initial_states, run_ensemble, simulate
from slowfast.errors import ParameterError
from slowfast.testing import mean_free_path


def test_mass_and_inputs_are_validated(tables):
    t = tables["rob"]
    with pytest.raises(ParameterError, match="m = 1.5"):
        run_ensemble(t, 1.5, 1.0, 0.9, 2, 1.0, 2, np.random.default_rng(0))
    with pytest.raises(ParameterError, match=r"\(0, 1\)"):
        run_ensemble(t, 0.0, 1.0, 0.9, 2, 1.0, 2, np.random.default_rng(0))
    with pytest.raises(ParameterError, match="outside"):
        simulate(t, 0.1, 1.0, [0.0], [0.0], [5.0], [0.0], [1.0], [1.0], [0.0, 1.0])


@pytest.mark.parametrize("name", ["rob", "stadium", "mushroom"])
def test_area_matches_monte_carlo_and_spec(tables, name):
    table = tables[name]
    rng = np.random.default_rng(3)
    for y_b in (-0.1, 0.0, 0.12):
        x0, x1, y0, y1 = table.bounding_box()
        n = 400_000
        x = rng.uniform(x0, x1, n)
        y = rng.uniform(y0, y1, n)
        area_mc = table.inside(x, y, y_b).mean() * (x1 - x0) * (y1 - y0)
        assert area_mc == pytest.approx(table.area_fn(y_b), rel=0.01)
        if name != "rob":
            ll = 2.0 - y_b
            V = math.pi**2 + 2 * math.pi * (2 * ll - ll**2 * 0.17)
            assert table.area_fn(y_b) == pytest.approx(V / (2 * math.pi), rel=1e-14)


@pytest.mark.parametrize("name", ["rob", "stadium", "mushroom"])
def test_ensemble_draws(tables, name):
    table = tables[name]
    y0, v0, px, py, pvx, pvy = initial_states(table, 1e-4, 1.0, 0.9, 2000,
                                              np.random.default_rng(1))
    eb = 0.5 * v0**2 + 0.5 * table.k * y0**2
    assert np.allclose(eb, 0.9)
    assert table.inside(px, py, y0).all()
    ep = 0.5e-4 * (pvy**2 + (pvx**2 if table.d == 2 else 0))
    assert np.allclose(ep, 0.1)
    if table.d == 1:
        assert np.allclose(np.abs(pvx), table.horizontal_speed)


# the stadium's members that reach its cap run its generic kernel (10 s cold)
@pytest.mark.parametrize("name,t_max", [("rob", 700.0),
                                        pytest.param("stadium", 3000.0, marks=pytest.mark.slow),
                                        ("mushroom", 3000.0)])
def test_million_collisions_conserve_energy_and_stay_inside(tables, name, t_max):
    table = tables[name]
    rng = np.random.default_rng(11)
    total = 0
    for m in (1e-5, 3e-3):
        s = run_ensemble(table, m, 1.0, float(rng.uniform(0.1, 0.9)), 4,
                         t_max * math.sqrt(m / 1e-5), 5, rng)
        c = s.counters
        total += c["bar_collisions"] + c["wall_events"] + c["arc_events"] + c["gap_events"]
        assert c["aborted_members"] == 0
        assert np.abs(s.diagnostics["max_energy_drift"]).max() < 1e-10
        assert s.diagnostics["max_violation"].max() < 1e-9
        assert np.all(s.E_p >= 0)
    assert total > 1e6


@pytest.mark.parametrize("name", ["stadium", "mushroom"])
def test_santalo_mean_free_path(tables, name):
    table = tables[name]
    y_b = -0.2436
    mfp, santalo, s = mean_free_path(table, y_b, 40_000, 60.0, np.random.default_rng(5))
    assert mfp == pytest.approx(santalo, rel=0.005)
    assert s.diagnostics["max_violation"].max() < 1e-9


def test_sticking_episode_is_detected_and_conserves_energy(tables):
    """A particle resting on the stadium floor while the bar accelerates upwards."""
    table = tables["stadium"]
    Y = -0.8
    y0 = np.array([Y, Y])
    v0 = np.array([0.3, -0.2])
    px = np.array([0.1, -0.2])
    py = table.bar.rest_height + y0 + 1e-15
    pvx = np.array([0.0, 0.05])
    pvy = v0 - 1e-14  # approaching the bar with a vanishing relative speed
    s = simulate(table, 1e-3, 1.0, y0, v0, px, py, pvx, pvy, np.linspace(0, 20, 41),
                 check_inside=False)
    assert s.counters["sticking_episodes"] >= 2
    assert s.counters["aborted_members"] == 0
    assert np.abs(s.diagnostics["max_energy_drift"]).max() < 1e-12
    assert s.diagnostics["max_violation"].max() < 1e-9


def test_trapped_fraction_of_the_mushroom_cap(tables):
    """Frozen bar at y_f (w = w_min): cap points whose orbit never enters the stem.

    Points are drawn uniformly in the cap only (lower variance); the trapped volume
    fraction of the whole table is then ``p_cap * V_cap / V`` with ``V_cap = pi^2 h^2``.
    """
    table = tables["mushroom"]
    y_b = -0.2436
    w = 0.7
    rng = np.random.default_rng(9)
    n = 60_000
    r = np.sqrt(rng.uniform(0, 1, n))
    th = rng.uniform(0, np.pi, n)
    px, py = r * np.cos(th), r * np.sin(th)
    ang = rng.uniform(0, 2 * np.pi, n)
    s = simulate(table, 0.5, 1.0, np.full(n, y_b), np.zeros(n), px, py, np.cos(ang),
                 np.sin(ang), np.array([0.0, 300.0]), frozen=True)
    trapped = s.diagnostics["min_particle_height"] > -1e-9
    p = trapped.mean()
    se = math.sqrt(p * (1 - p) / n)
    V_ell = 2 * math.pi * (math.acos(w) - w * math.sqrt(1 - w * w))
    # as fractions of the whole phase volume V(y_b) = 2 pi area
    V = 2 * math.pi * table.area_fn(y_b)
    frac, frac_se = p * math.pi**2 / V, se * math.pi**2 / V
    assert abs(frac - V_ell / V) < 3 * frac_se
    assert abs(frac / (V_ell / V) - 1) < 0.02
