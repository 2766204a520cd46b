"""Delta KE, E_b histograms and Liouville marginals on hand-made samples."""

from __future__ import annotations

import numpy as np
import pytest

from slowfast.analysis.equilibrium import compare_equilibrium, liouville, total_volume_expr
from slowfast.analysis.observables import delta_ke, eb_histogram, mean_bar_energy
from slowfast.analysis.samples import Samples


def _samples(v, Ep, d, E=1.0, y=None):
    t = np.arange(v.shape[1], dtype=float)
    return Samples(t, np.zeros_like(v) if y is None else y, v, Ep, d, E)


def test_delta_ke_by_hand():
    v = np.array([[1.0, 0.0], [0.0, 2.0]])
    Ep = np.array([[0.2, 0.4], [0.6, 0.8]])
    dk = delta_ke(_samples(v, Ep, d=2))
    np.testing.assert_allclose(dk.value, [0.25 - 0.2, 1.0 - 0.3])
    x = 0.5 * v**2 - Ep / 2
    np.testing.assert_allclose(dk.se, x.std(axis=0, ddof=1) / np.sqrt(2))
    m, _ = mean_bar_energy(_samples(v, Ep, d=2))
    np.testing.assert_allclose(m, [0.6, 0.4])


def test_eb_histogram_spans_zero_to_E():
    rng = np.random.default_rng(0)
    Ep = rng.uniform(0, 1, (5000, 3))
    vals, edges = eb_histogram(_samples(np.zeros_like(Ep), Ep, d=2), bins=10)
    assert edges[0] == 0 and edges[-1] == 1.0
    np.testing.assert_allclose(vals, 1.0, atol=0.15)


def test_rob_liouville_mean_is_two_thirds(registry):
    L = liouville(registry.get("rob"))
    assert L.mean_Eb == pytest.approx(2.0 / 3.0, abs=1e-10)
    assert L.mean_y == pytest.approx(0.0, abs=1e-12)
    # <y^2> = <2 U / k> ; U and K share E_b equally: <y^2> = <E_b> / k
    assert L.mean_y2 == pytest.approx(2.0 / 3.0 / 81.0, rel=1e-9)


def _rejection_twin(system, n, rng):
    """Naive Monte Carlo of rho(y, v) ~ V(y) (E - E_b)**(d/2 - 1) (twin of liouville)."""
    import sympy as sp

    from slowfast.spec.symbols import y as ys

    p = system.resolve()
    V = sp.lambdify(ys, total_volume_expr(system).subs(
        {q.symbol: p[q.name] for q in system.parameters}), "numpy")
    k, E = p["k"], p["E"]
    lo, hi = system.reachable_range(p)
    vmax = np.sqrt(2 * E)
    y = rng.uniform(lo, hi, n)
    v = rng.uniform(-vmax, vmax, n)
    Eb = 0.5 * v**2 + 0.5 * k * y**2
    ok = Eb < E
    w = np.where(ok, np.broadcast_to(V(y), y.shape), 0.0)
    if system.d != 2:
        raise NotImplementedError
    keep = rng.uniform(0, w.max(), n) < w
    return y[keep], Eb[keep]


def test_d2_liouville_against_rejection_sampling(registry):
    system = registry.get("mushroom")
    L = liouville(system)
    y, Eb = _rejection_twin(system, 400000, np.random.default_rng(1))
    se = Eb.std() / np.sqrt(len(Eb))
    assert abs(Eb.mean() - L.mean_Eb) < 4 * se
    assert abs(y.mean() - L.mean_y) < 4 * y.std() / np.sqrt(len(y))
    edges = np.linspace(0, 1, 11)
    emp, _ = np.histogram(Eb, bins=edges, density=True)
    np.testing.assert_allclose(emp, L.Eb_histogram(edges), atol=0.03)


def test_compare_equilibrium_accepts_equilibrium_and_rejects_a_shift(registry):
    system = registry.get("mushroom")
    L = liouville(system)
    rng = np.random.default_rng(3)
    y, Eb = _rejection_twin(system, 200000, rng)
    n = 4000
    y, Eb = y[: 3 * n].reshape(n, 3), Eb[: 3 * n].reshape(n, 3)
    v = np.sqrt(2 * np.maximum(Eb - 0.5 * y**2, 0))
    s = Samples(np.arange(3.0), y, v, 1.0 - Eb, 2, 1.0)
    assert compare_equilibrium(s, L).ok
    s2 = Samples(np.arange(3.0), y, v, 1.0 - Eb - 0.05, 2, 1.0)
    assert not compare_equilibrium(s2, L).ok
