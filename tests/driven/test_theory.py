"""Closed-form growth rates: SPEC 9's ROB numbers, derived from the description."""

import math

import numpy as np
import pytest
from scipy import integrate

from slowfast.driven import motion
from slowfast.driven.theory import NoClosedFormError, theory
from slowfast.errors import ParameterError

U_P = 18 / math.sqrt(5)


def spec9_rate(A, Omega=9.0, L=2.0, lam=1.0, u_p=U_P):
    """SPEC 9's formula, typed in by hand (the theory derives it from the description)."""
    T_p = 2 * L / u_p
    Delta = Omega * (lam / L) * T_p

    def f(th):
        a, b = A * math.sin(th), A * math.sin(th + Delta)
        return (1 - a) * math.log((1 - a) / (1 - b)) + (1 + a) * math.log((1 + a) / (1 + b))

    return integrate.quad(f, 0, 2 * math.pi, epsabs=1e-15)[0] / (2 * math.pi) / T_p


def test_rob_rate_is_spec9(registry):
    th = theory(registry.get("rob"), motion("0.1*sin(9*t)"))
    assert abs(th.log_energy_rate - 0.03263) < 1e-4
    assert th.log_energy_rate == pytest.approx(spec9_rate(0.1), rel=1e-10)
    assert th.quadrature_error < 1e-12
    # small-amplitude form A**2 (1 - cos Delta) / T_p = 0.03255
    T_p = 4 / (18 / math.sqrt(5))
    assert th.small_amplitude["log_energy_rate"] == pytest.approx(
        0.01 * (1 - math.cos(math.sqrt(5))) / T_p, rel=1e-9)
    assert abs(th.small_amplitude["log_energy_rate"] - 0.03255) < 1e-5
    # ln <E_p> grows faster by about sigma**2 / 2
    assert th.mean_energy_rate - th.log_energy_rate == pytest.approx(th.variance_rate / 2,
                                                                     rel=0.05)


def test_rob_small_amplitude_scaling(registry):
    lo, hi = (theory(registry.get("rob"), motion(f"{A}*sin(9*t)")).log_energy_rate
              for A in (0.05, 0.1))
    assert hi / lo == pytest.approx(4.0, rel=0.01)
    for A in (0.05, 0.149):
        assert theory(registry.get("rob"), motion(f"{A}*sin(9*t)")).log_energy_rate == \
            pytest.approx(spec9_rate(A), rel=1e-10)


def test_rob_other_parameters_follow_the_description(registry):
    """A different bar length changes the stage fractions and Delta; SPEC 9's formula with
    the same numbers agrees."""
    from slowfast.api import system

    rob = system("rob", lam=0.5)
    th = theory(rob.spec, motion("0.1*sin(9*t)"), rob.params)
    assert th.log_energy_rate == pytest.approx(spec9_rate(0.1, lam=0.5), rel=1e-10)


def test_stadium_is_zero_and_mushroom_has_no_closed_form(registry):
    th = theory(registry.get("stadium"), motion("sin(t)"))
    assert th.log_energy_rate == th.mean_energy_rate == th.variance_rate == 0.0
    with pytest.raises(NoClosedFormError, match="no closed-form growth rate") as err:
        theory(registry.get("mushroom"), motion("sin(t)"))
    assert "\n" not in str(err.value)


def test_theory_needs_a_period_and_the_range(registry):
    with pytest.raises(ParameterError, match="needs a period"):
        theory(registry.get("rob"), motion("0.1*sin(t**2)"))
    with pytest.raises(ParameterError, match="outside the allowed range"):
        theory(registry.get("rob"), motion("0.2*sin(9*t)"))


def test_toy_schedule_small_amplitude_is_second_order(toy_schedule):
    m = motion("0.3*sin(2*t) + 0.1*cos(5*t)")
    th = theory(toy_schedule, m)
    for s in (0.1, 0.03):
        small = theory(toy_schedule, m.scaled(s, m.mean()))
        for key in ("log_energy_rate", "variance_rate", "mean_energy_rate"):
            exact = getattr(small, key)
            approx = th.small_amplitude[key] * s**2
            assert exact == pytest.approx(approx, rel=3 * s), key
    assert np.isfinite(th.log_energy_rate) and th.variance_rate > 0
