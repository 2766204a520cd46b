"""The prescribed motion: parsing, period, and the one-line checks (no numba)."""

import math

import numpy as np
import pytest
import sympy as sp

from slowfast.driven import motion
from slowfast.errors import ParameterError


def test_period_derived_and_values_substituted():
    m = motion("A*sin(Omega*t)", A=0.1, Omega=9)
    assert m.period == pytest.approx(2 * math.pi / 9, rel=1e-15)
    assert m.period_source == "derived"
    assert m.max_speed() == pytest.approx(0.9, rel=1e-12)
    np.testing.assert_allclose(m.turning_times(), [math.pi / 18, 3 * math.pi / 18], rtol=1e-13)
    assert m.mean() == 0.0


def test_turning_point_at_zero_is_found_once():
    m = motion("0.1*cos(9*t)")
    np.testing.assert_allclose(m.turning_times(), [0.0, math.pi / 9], atol=1e-14)


def test_given_period_is_checked():
    assert motion("0.1*sin(t)**2", period=math.pi).period == pytest.approx(math.pi)
    with pytest.raises(ParameterError, match=r"is not periodic with the given period 1"):
        motion("0.1*sin(9*t)", period=1.0)


def test_structure_shares_modules_across_float_constants():
    a, b = motion("0.05*sin(9*t)"), motion("0.1*sin(9*t)")
    assert a.structure[0] == b.structure[0]
    np.testing.assert_array_equal(a.constants, [0.05])


@pytest.mark.parametrize("text, values, match", [
    ("A*sin(9*t)", {}, r"uses unknown symbol\(s\) A; a motion is a function of t alone"),
    ("0.1*sin(9*x)", {}, r"unknown symbol\(s\) x"),
    ("0.1*sin(9*t)", {"B": 1.0}, r"value\(s\) given for B, which the expression does not use"),
    ("0.1", {}, "does not depend on t"),
    ("sin(", {}, "is not an expression in t"),
    ("no_such_function(t)", {}, r"uses unknown function\(s\) no_such_function"),
    ("", {}, "must be an expression in t"),
])
def test_bad_motions_are_one_line(text, values, match):
    with pytest.raises(ParameterError, match=match) as err:
        motion(text, **values)
    assert "\n" not in str(err.value)


def test_range_and_finiteness_checks():
    with pytest.raises(ParameterError, match=r"reaches y = 0.5 at t = 0.174533, outside the "
                                             r"allowed range \(-0.157, 0.157\) of rob"):
        motion("0.5*sin(9*t)").check(-0.157, 0.157, "rob")
    with pytest.raises(ParameterError, match=r"y\(t\) is not a finite real number at t = 0"):
        motion("log(t)").check(-1, 1, "rob", t_max=10)
    with pytest.raises(ParameterError, match="is not a finite real number"):
        motion("sqrt(t - 1)/10").check(-1, 1, "rob", t_max=10)


def test_aperiodic_motion_needs_a_period_only_where_asked():
    m = motion("0.1*sin(t**2)")
    assert m.period is None
    m.check(-0.157, 0.157, "rob", t_max=20.0)  # fine over [0, t_max]
    with pytest.raises(ParameterError, match="is not periodic .* but the theory needs a period"):
        m.need_period("the theory")
    with pytest.raises(ParameterError, match="give a period, or a t_max"):
        m.check(-0.157, 0.157, "rob")


def test_sympy_expression_and_plain_symbol_t():
    m = motion(sp.Rational(1, 10) * sp.sin(9 * sp.Symbol("t")))
    assert m.period == pytest.approx(2 * math.pi / 9)


def test_derivative_bounds_and_module():
    m = motion("0.1*sin(9*t)")
    for k, want in ((0, 0.1), (1, 0.9), (2, 8.1), (3, 72.9)):
        assert m.derivative_bound(k) == pytest.approx(want, rel=1e-10)
    mod = m.module()
    assert mod.d3y_of_t(0.0, m.constants) == pytest.approx(-72.9, rel=1e-12)
    assert mod.y_of_t(0.1, m.constants) == pytest.approx(0.1 * math.sin(0.9), rel=1e-14)
