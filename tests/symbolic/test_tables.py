"""Shared cubic tables (``slowfast.symbolic.tables``) against the closed forms they replace."""

from __future__ import annotations

import numpy as np
import pytest
import sympy as sp

from slowfast.errors import ParameterError
from slowfast.spec.symbols import y
from slowfast.symbolic import codegen
from slowfast.symbolic.numeric import compile_laws, component_table
from slowfast.symbolic.tables import build_table, reader_njit


def test_kinks_slope_jumps_and_sqrt_are_honoured():
    """``|x|`` (slope jump) and ``sqrt(max(0, x))`` (infinite slope) at a breakpoint."""
    funcs = [np.abs, lambda x: np.sqrt(np.maximum(0.0, x)), np.cos]
    T = build_table(("abs", "sqrt", "cos"), funcs, -1.0, 2.0, breakpoints=[0.0],
                    integrals=[("sin", 2, 0.0, None), ("exp_sin", 2, 0.0, 0.5)], cells=2048)
    err = T.max_rel_error
    assert err["abs"] < 1e-14 and err["cos"] < 1e-12
    # next to the sqrt kink the error ends near sqrt(min_width) (y carries no more digits)
    assert err["sqrt"] < 1e-7
    xs = np.random.default_rng(0).uniform(-1.0, 2.0, 20000)
    np.testing.assert_allclose(T(2, xs), np.cos(xs), atol=1e-12)
    np.testing.assert_allclose(T(3, xs), np.sin(xs), atol=1e-12)
    np.testing.assert_allclose(T(4, xs), np.exp(0.5 * np.sin(xs)), rtol=1e-12)
    away = np.abs(xs) > 1e-6
    np.testing.assert_allclose(T(1, xs[away]), np.sqrt(np.maximum(0, xs[away])), atol=1e-12)
    # the jitted reader is the same table (fast cells and refined cells alike)
    read = reader_njit(T, (0, 1, 3))
    got = np.array([read(x) for x in xs[:3000]])
    for m, k in enumerate((0, 1, 3)):
        np.testing.assert_allclose(got[:, m], T(k, xs[:3000]), rtol=1e-13, atol=1e-15)
    assert (T.count > 1).any() and (T.count == 1).any()


def test_mushroom_stem_table_errors(derivations, registry):
    """Measured errors of the stem's table, and a check at random points."""
    system = registry.get("mushroom")
    p = system.resolve(None)
    D = derivations["mushroom"]
    T = component_table(D, "stem", D.captures[0].rate_density, p)
    err = T.max_rel_error
    assert err["g"] < 1e-12 and err["logG"] < 1e-12 and err["Q"] < 1e-12
    assert err["rho"] < 1e-7  # within ~1e-15 of where w reaches h (sqrt of the distance)
    g = codegen.lambdify(D.components["stem"].dlogG, (y,), p)
    rho = codegen.lambdify(D.captures[0].rate_density, (y,), p)
    lo, hi = system.reachable_range(p)
    ys = np.random.default_rng(1).uniform(lo, hi, 5000)
    gs = np.array([g(s) for s in ys])
    rs = np.array([rho(s) for s in ys])
    assert np.max(np.abs(T(0, ys) - gs)) < 1e-12 * np.abs(gs).max()
    assert np.max(np.abs(T(1, ys) - rs)) < 1e-10 * np.abs(rs).max()
    # log G agrees with the quadrature table it replaces in the kernel
    old = D.logG_table("stem", p)
    assert np.max(np.abs(T(2, ys) - old(ys))) < 1e-10
    np.testing.assert_allclose(T(3, ys), np.exp(-T(2, ys)), rtol=1e-12)


@pytest.mark.slow  # the mushroom's closed-form laws compile for 16 s
def test_compile_laws_table_option(registry):
    system = registry.get("mushroom")
    auto = compile_laws(system)
    closed = compile_laws(system, tables="none")
    assert auto.tables[auto.index("stem")] is not None
    assert all(t is None for t in closed.tables)
    for s in np.linspace(-1.4, 1.4, 301):
        ga, ra = auto.force_terms(0, s)
        gc, rc = closed.force_terms(0, s)
        assert abs(ga - gc) < 1e-12 and abs(ra - rc) < 1e-9
        assert abs(ga - closed.dlogG(0, s)) < 1e-12
        qa, dqa = auto.level_terms(0, s)
        qc, dqc = closed.level_terms(0, s)
        assert abs(qa / qc - 1) < 1e-10 and abs(dqa - dqc) < 1e-10
    # components without a force have no table; closed-form systems stay closed under "auto"
    assert auto.tables[auto.index("cap")] is None
    rob = compile_laws(registry.get("rob"))
    assert all(t is None for t in rob.tables)
    with pytest.raises(ParameterError):
        compile_laws(system, tables="sometimes")


def test_joint_closed_form_shares_subexpressions():
    f = codegen.njit_tuple([sp.sin(y) ** 2 + 1, 3 * sp.sin(y)], (y,))
    a, b = f(0.3)
    assert a == pytest.approx(np.sin(0.3) ** 2 + 1) and b == pytest.approx(3 * np.sin(0.3))


def test_kept_panel_values_are_those_of_the_final_panels():
    """``build_table`` keeps each panel's values across its refinement rounds (only new
    panels are evaluated); after every reordering they must still be what a fresh
    evaluation on the final panels gives, bit for bit."""
    from slowfast.symbolic.tables import _integral_column, _panel_data, build_table

    funcs = [lambda x: np.sqrt(np.abs(x - 0.3)), lambda x: np.where(x < 0.1, x**2, np.sin(x))]
    integrals = [("I", 0, 0.0, None), ("Q", 1, -1.0, -1.0)]
    T = build_table(("f", "g"), funcs, -1.0, 1.0, breakpoints=[0.1, 0.3], integrals=integrals,
                    cells=16, tol=1e-10)
    assert T.panels > 100  # refined over many rounds, near the sqrt's kink

    def F(k, x):
        with np.errstate(all="ignore"):
            return np.broadcast_to(np.asarray(funcs[k](x), dtype=float), np.shape(x))

    a, b = T.nodes[:-1], T.nodes[1:]
    fresh = _panel_data(F, 2, integrals, a, b)
    for k in range(2):
        np.testing.assert_array_equal(T.coef[:, k], fresh[f"c{k}"])
    for i, (_name, k, anchor, power) in enumerate(integrals):
        c, _, _ = _integral_column(F, k, a, b, anchor, power, fresh[f"panel{i}"],
                                   fresh[f"q{i}"], fresh[f"da{i}"], fresh[f"db{i}"])
        np.testing.assert_array_equal(T.coef[:, 2 + i], c)
