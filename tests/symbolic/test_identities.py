"""SPEC section 3 identities for random parameters and states (hypothesis)."""

import numpy as np
import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slowfast.spec import Ergodic, Leaky, Parameter, System, Trapped
from slowfast.spec.rules import LeakyCapture, ReturnRelease
from slowfast.spec.symbols import E_p, J, w, y
from slowfast.symbolic.derive import Derivation
from slowfast.testing import check_identities, check_invariant_along_flow, parameters, states

SETTINGS = dict(deadline=None, suppress_health_check=[HealthCheck.too_slow,
                                                       HealthCheck.function_scoped_fixture])


@settings(max_examples=15, **SETTINGS)
@given(data=st.data())
def test_rob_identities_random_parameters(registry, derivations, data):
    s = registry.get("rob")
    p = data.draw(parameters(s))
    check_identities(s, p, derivations["rob"])
    y0, v0 = data.draw(states(s, p))
    for comp in ("up", "down", "free"):
        check_invariant_along_flow(s, p, comp, (y0, v0), t_end=1.0, derivation=derivations["rob"])


@settings(max_examples=10, **SETTINGS)
@given(data=st.data())
def test_stadium_invariant_random(registry, derivations, data):
    s = registry.get("stadium")
    p = data.draw(parameters(s, spread=0.15))
    state = data.draw(states(s, p))
    check_invariant_along_flow(s, p, "billiard", state, t_end=10.0,
                               derivation=derivations["stadium"])


@pytest.mark.slow  # four flows integrated to t = 8 (9 s); rob and stadium stay in the fast tier
@settings(max_examples=4, **SETTINGS)
@given(data=st.data())
def test_mushroom_invariant_random(registry, derivations, data):
    s = registry.get("mushroom")
    p = data.draw(parameters(s, spread=0.1))
    check_identities(s, p, derivations["mushroom"])
    state = data.draw(states(s, p))
    check_invariant_along_flow(s, p, "stem", state, t_end=8.0, derivation=derivations["mushroom"])


def test_leaky_law_reduces_to_ergodic_without_loss():
    a, E = sp.symbols("a E", real=True)
    params = (Parameter("a", 3.0, 1.5, 5), Parameter("E", 1.0, 0.1, 2))
    V = a + y + y**2 / 4
    common = dict(summary="s", d=2, parameters=params, potential=y**2 / 2, energy=E)
    erg = Derivation(System(name="erg", components=(Ergodic("c", V),), **common))
    leak = Derivation(System(
        name="leak", components=(Leaky("c", V, 0 * w, 1 + 0 * y), Trapped("t")),
        rules=(LeakyCapture("c", "t"), ReturnRelease("t", "c")), **common))
    le, lk = erg.components["c"], leak.components["c"]
    assert sp.simplify(le.force - lk.force) == 0
    assert sp.simplify(sp.diff(le.J / lk.J, y)) == 0  # J differs by the constant V(0)
    assert lk.G_closed
    assert sp.simplify(leak.captures[0].rate_density) == 0
    assert sp.simplify(le.U_eff.subs(J, E_p * V) - lk.U_eff.subs(J, E_p * lk.G)) == 0


@settings(max_examples=30, **SETTINGS)
@given(yy=st.floats(-0.15, 0.15), hh=st.floats(1.0, 4.0))
def test_split_probabilities_sum_to_one(derivations, registry, yy, hh):
    h = registry.get("rob").symbols["h"]
    probs = [float(p.subs({h: hh, y: yy})) for p in derivations["rob"].splits[0].probabilities]
    assert all(0.0 <= q <= 1.0 for q in probs)
    assert np.isclose(sum(probs), 1.0, atol=1e-14)
