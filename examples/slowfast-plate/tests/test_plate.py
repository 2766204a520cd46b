"""The plate plugin's tests, written with slowfast.testing only."""

import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from slowfast.plugins import load
from slowfast.spec import E_p, y
from slowfast.symbolic import Derivation
from slowfast.testing import (
    check_identities,
    check_invariant_along_flow,
    force_from_invariant_residual,
    parameters,
    states,
)

SYSTEM = load().get("plate")
D = Derivation(SYSTEM)


def test_registered_through_entry_point():
    assert load().origin["plate"] == "plate"


def test_invariant_is_Ep_to_three_halves_times_volume():
    h = SYSTEM.symbols["h"]
    assert sp.simplify(D.components["up"].J - E_p ** sp.Rational(3, 2) * (h / 2 - y)) == 0


def test_force_is_minus_dEp_dy():
    for name in D.components:
        assert force_from_invariant_residual(D, name) == 0


@settings(max_examples=10, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(data=st.data())
def test_identities_and_invariant_for_random_parameters(data):
    p = data.draw(parameters(SYSTEM))
    check_identities(SYSTEM, p, D)
    state = data.draw(states(SYSTEM, p))
    for name in ("up", "down"):
        check_invariant_along_flow(SYSTEM, p, name, state, t_end=2.0, derivation=D)
