"""The Sinai plugin's tests, written with slowfast's public testing kit and toolkit checks."""

import math
from dataclasses import replace

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slowfast.direct import initial_states, simulate, system_table
from slowfast.direct.toolkit.checks import (
    assert_ensembles_agree,
    assert_same_run,
    both,
    resting_states,
    slow_states,
)
from slowfast.errors import ParameterError
from slowfast.plugins import load
from slowfast.spec import E_p, y
from slowfast.symbolic import Derivation
from slowfast.testing import (
    check_direct,
    check_identities,
    check_invariant_along_flow,
    check_santalo,
    force_from_invariant_residual,
    parameters,
    states,
)

SYSTEM = load().get("sinai")
D = Derivation(SYSTEM)
P = SYSTEM.resolve({})
TABLE = system_table(SYSTEM, P)


def test_registered_through_entry_point_with_its_kernel():
    reg = load()
    assert reg.origin["sinai"] == "sinai"
    assert "box-disk" in reg.direct_kernels
    assert TABLE.kernel == "box-disk"


def test_invariant_is_Ep_times_volume_and_the_force_follows():
    a, top, l0, r = (SYSTEM.symbols[n] for n in ("a", "top", "l0", "r"))
    V = 2 * sp.pi * (2 * a * (top + l0 - y) - sp.pi * r**2)
    assert sp.simplify(D.components["billiard"].J - E_p * V) == 0
    assert force_from_invariant_residual(D, "billiard") == 0


@settings(max_examples=8, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_identities_and_invariant_for_random_parameters(data):
    p = data.draw(parameters(SYSTEM))
    check_identities(SYSTEM, p, D)
    check_invariant_along_flow(SYSTEM, p, "billiard", data.draw(states(SYSTEM, p)), t_end=2.0,
                               derivation=D)


def test_table_area_is_the_description_volume_over_two_pi():
    V = sp.lambdify(y, D.components["billiard"].G.subs(
        {s.symbol: P[s.name] for s in SYSTEM.parameters}), "math")
    rng = np.random.default_rng(3)
    x0, x1, y0, y1 = TABLE.bounding_box()
    for y_b in (-0.5, 0.0, 0.6):
        assert TABLE.area_fn(y_b) == pytest.approx(V(y_b) / (2 * math.pi), rel=1e-14)
        px, py = rng.uniform(x0, x1, 200_000), rng.uniform(y0, y1, 200_000)
        mc = TABLE.inside(px, py, y_b).mean() * (x1 - x0) * (y1 - y0)
        assert mc == pytest.approx(TABLE.area_fn(y_b), rel=0.01)


def test_santalo_mean_free_path():
    """Frozen bar: mean free path pi A / P, the disk's circumference in P."""
    check_santalo(SYSTEM, y_b=-0.3, n=20_000, t_run=30.0, rel=0.005)


def test_energy_conserved_and_particle_inside():
    assert check_direct(SYSTEM, events=3e5) > 2e5


# ---------------------------------------------------------------------- the box-disk kernel
@pytest.mark.parametrize("m", [1e-3, 1e-6])
@pytest.mark.parametrize("fraction", [0.9, 0.1])
def test_kernel_makes_the_generic_kernels_events(m, fraction):
    """Same initial states: the same events of each kind, the same samples to round-off."""
    st = initial_states(TABLE, m, 1.0, fraction, 60, np.random.default_rng(4))
    a, b = both(TABLE, m, st, np.linspace(0.0, 0.3 * math.sqrt(m / 1e-3), 7))
    assert b.counters["disk_events"] > 50 and b.counters["bar_collisions"] > 50
    assert_same_run(a, b)


@pytest.mark.parametrize("m", [1e-2, 0.3])
def test_slow_particles_agree_with_generic(m):
    st = slow_states(TABLE, np.random.default_rng(9), 40)
    a, b = both(TABLE, m, st, np.array([0.0, 1.0, 2.0]))
    assert b.counters["bar_collisions"] > 5
    assert_same_run(a, b)


def test_sticking_and_frozen_bar_agree_with_generic():
    st = resting_states(TABLE, [-0.6, -0.3, -0.65], [0.3, -0.2, 0.1], [0.1, -0.2, 0.5],
                        [0.0, 0.05, 0.4])
    a, b = both(TABLE, 1e-3, st, np.linspace(0.0, 6.0, 13), check_inside=False)
    assert b.counters["sticking_episodes"] >= 2
    assert_same_run(a, b, fields=("y", "E_p"))
    assert np.abs(b.diagnostics["max_energy_drift"]).max() < 1e-12
    st = initial_states(TABLE, 1e-3, 1.0, 0.5, 40, np.random.default_rng(2))
    a, b = both(TABLE, 1e-3, st, np.array([0.0, 0.5, 1.0]), frozen=True)
    assert_same_run(a, b, fields=("E_p",), atol=1e-12)


def test_kernel_statistics_agree_with_generic():
    assert_ensembles_agree(TABLE, 1e-3, 600, np.linspace(0.0, 30.0, 4),
                           lambda s: 0.5 * s.v**2 + 0.5 * TABLE.k * s.y**2)


def test_kernel_names_what_does_not_fit():
    """The same box without its disk: the kernel says why it cannot run it."""
    no_disk = replace(TABLE, disks=())
    st = initial_states(no_disk, 1e-3, 1.0, 0.9, 2, np.random.default_rng(0))
    with pytest.raises(ParameterError, match="'box-disk'.*exactly one disk"):
        simulate(no_disk, 1e-3, 1.0, *st, np.array([0.0, 1.0]))


# ---------------------------------------------------------------------- model against direct
def test_direct_follows_the_model_as_m_goes_to_zero():
    """Same bar draws, one bar period: each member's bar follows the averaged (model)
    motion, with a deviation that shrinks like m^(1/4) (the collisions' noise), and the
    ensemble's mean bar energy agrees with the model's."""
    from slowfast.model import compile_model

    model = compile_model(SYSTEM, P)
    t = np.linspace(0.0, 2 * math.pi / math.sqrt(P["k"]), 9)
    n = 200
    rms = {}
    for m in (1e-4, 1e-6):
        d = simulate(TABLE, m, 1.0, *initial_states(TABLE, m, 1.0, 0.9, n,
                                                    np.random.default_rng(3)), t)
        mdl = model.simulate(np.random.default_rng(3), 0.9, n, t).samples
        np.testing.assert_allclose(d.y[:, 0], mdl.y[:, 0], rtol=0, atol=1e-15)
        rms[m] = float(np.sqrt(np.mean((d.y[:, -1] - mdl.y[:, -1]) ** 2)))
        eb = 0.5 * d.v**2 + 0.5 * P["k"] * d.y**2 - (0.5 * mdl.v**2 + 0.5 * P["k"] * mdl.y**2)
        se = eb.std(axis=0) / math.sqrt(n)
        assert np.all(np.abs(eb.mean(axis=0)[1:]) < 4.5 * se[1:] + 2e-3), m
    assert rms[1e-6] < 0.02  # the bar's amplitude is 0.67
    assert rms[1e-4] / rms[1e-6] > 2.0  # m^(1/4): 3.2 expected


@pytest.mark.slow
def test_compare_gives_model_and_direct_rows(tmp_path):
    """``slowfast compare`` on this plugin: model and direct rows at every mass."""
    import json

    from slowfast.cli import main

    out = tmp_path / "cmp"
    code = main(["compare", "sinai", "--masses", "1e-3,1e-4", "--ensembles", "0.9",
                 "--members", "40", "--runs", "2", "--model-members", "100", "--model-runs",
                 "2", "--t-max", "6", "--local", "--no-progress", "--out-dir", str(out)])
    assert code == 0
    rows = json.loads((out / "sinai_rates.json").read_text())["rows"]
    assert {(r["method"], r["m"]) for r in rows} == {("model", None), ("direct", 1e-3),
                                                     ("direct", 1e-4)}
