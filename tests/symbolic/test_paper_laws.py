"""The derivations reproduce SPEC section 4 symbolically (differences simplify to 0)."""

import numpy as np
import pytest
import sympy as sp

from slowfast.spec.symbols import E_p, J, v, y
from slowfast.testing import force_from_invariant_residual

h, l0, tan_theta = sp.symbols("h l0 tan_theta", real=True)


def zero(expr):
    """``expr`` is identically 0: every piece of it, once its piecewise parts are folded
    into one ``Piecewise``, cancels or simplifies to 0 (simplifying the mushroom's
    piecewise hazard whole took 10 s, piece by piece 0.06 s)."""
    folded = sp.piecewise_fold(expr)
    pieces = [e for e, _ in folded.args] if isinstance(folded, sp.Piecewise) else [folded]
    return all(sp.cancel(sp.together(e)) == 0 or sp.simplify(e) == 0 for e in pieces)


def test_rob_laws(derivations):
    D = derivations["rob"]
    up = D.components["up"]
    two = {h: 2}
    assert zero(up.J.subs(two) - sp.sqrt(E_p) * (1 - y))
    Ep_of_J = J**2 / (1 - y) ** 2
    assert zero(up.force.subs(two).subs(E_p, Ep_of_J) + 2 * J**2 / (1 - y) ** 3)
    down = D.components["down"]
    assert zero(down.force.subs(two).subs(E_p, J**2 / (1 + y) ** 2) - 2 * J**2 / (1 + y) ** 3)
    split = D.splits[0]
    assert split.components == ("up", "down")
    assert zero(split.probabilities[0].subs(two) - (1 - y) / 2)
    assert D.components["free"].force == 0


def test_stadium_invariant_is_Ep_times_area_volume(derivations):
    D = derivations["stadium"]
    l = l0 - y  # noqa: E741
    V = sp.pi**2 * h**2 + 2 * sp.pi * (2 * h * l - l**2 * tan_theta)
    assert zero(D.components["billiard"].J - E_p * V)


def test_mushroom_hazard_is_dlog_G_over_Vc(derivations, registry):
    D = derivations["mushroom"]
    stem = D.components["stem"]
    cap = D.captures[0]
    Vc = stem.volume
    # d/dt ln(G/V_c) = v (G'/G - V_c'/V_c), with G'/G = g by definition of G
    dlog = v * (stem.dlogG - sp.diff(Vc, y) / Vc)
    assert zero(cap.rate_density * v - dlog)
    assert not zero(cap.rate_density * v - dlog + v * y**2)  # the check is live
    # numerically too, at random points of the reachable range (piecewise throat)
    s = registry.get("mushroom")
    p = s.resolve()
    sub = {q.symbol: p[q.name] for q in s.parameters}
    f1 = sp.lambdify((y, v), (cap.rate_density * v).subs(sub), "math")
    f2 = sp.lambdify((y, v), dlog.subs(sub), "math")
    checked = 0
    for yy in np.random.default_rng(0).uniform(-1.4, 1.4, 200):
        assert np.isfinite(f1(yy, 0.3))
        # the unsimplified d ln V_c/dy is 0/0 where the throat is fully open (w = h);
        # the derived hazard uses the simplified dV_ell/dw and stays finite there
        if np.isfinite(f2(yy, 0.3)):
            assert f1(yy, 0.3) == pytest.approx(f2(yy, 0.3), rel=1e-10, abs=1e-14)
            checked += 1
    assert checked > 20


@pytest.mark.parametrize("name", ["rob", "stadium", "mushroom"])
def test_force_is_minus_dEp_dy_at_fixed_J(derivations, name):
    D = derivations[name]
    for comp in D.components:
        assert force_from_invariant_residual(D, comp) == 0, comp


def test_equilibria_reported(derivations, registry):
    """y_f of the stadium and mushroom (compare the paper's -0.2436)."""
    st = derivations["stadium"].equilibrium("billiard", registry.get("stadium").resolve())
    mu = derivations["mushroom"].equilibrium("stem", registry.get("mushroom").resolve())
    assert st[0] == pytest.approx(-0.23268, abs=1e-4)
    assert mu[0] == pytest.approx(-0.24449, abs=1e-4)  # SPEC: "near -0.2445"
    # the maximiser really maximises J = (E - U) G
    p = registry.get("mushroom").resolve()
    logG = derivations["mushroom"].log_G("stem", p)
    ys = np.linspace(-1.3, 1.3, 2001)
    logJ = np.log(1 - ys**2 / 2) + logG(ys)
    assert abs(ys[np.argmax(logJ)] - mu[0]) < 2e-3
    assert np.exp(logJ.max()) == pytest.approx(mu[1], rel=1e-5)


def test_G_table_accuracy(derivations, registry):
    p = registry.get("mushroom").resolve()
    tab = derivations["mushroom"].logG_table("stem", p)
    assert tab.max_rel_error <= 1e-10
    assert not derivations["mushroom"].components["stem"].G_closed
