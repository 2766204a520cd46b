"""The reachable range, the bar's period and its initial states for any confining U(y)."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import sympy as sp

from slowfast import hookimpl
from slowfast.analysis.ensembles import bar_states
from slowfast.errors import DescriptionError
from slowfast.plugins import load
from slowfast.spec import BarPotential, Ergodic, Parameter, Schedule, Stage, System, y
from slowfast.testing import one_line

k, g, h, E = sp.symbols("k g h E", real=True)


def chambers(potential, name="box", extra=()):
    """The ROB's three fast components around a bar on ``potential``."""
    return System(
        name=name, summary="a bar between two chambers", d=1,
        parameters=(Parameter("k", 81.0, 0.0, 1e4, low_open=True),
                    Parameter("h", 2.0, 0.0, 10.0, low_open=True),
                    Parameter("E", 1.0, 0.0, 10.0, low_open=True), *extra),
        potential=potential, energy=E,
        components=(Ergodic("free", h), Ergodic("up", h / 2 - y), Ergodic("down", h / 2 + y)),
        rules=(Schedule(1, (Stage(sp.Rational(1, 2), ("up", "down")),
                            Stage(sp.Rational(1, 2), ("free",)))),),
    )


def piston(potential=g * y):
    """A piston of weight g held up by the gas below it (volume y)."""
    return System(
        name="piston", summary="a weighted piston on a gas", d=1,
        parameters=(Parameter("g", 1.0, 0.0, 10.0, low_open=True),
                    Parameter("E", 1.0, 0.0, 10.0, low_open=True)),
        potential=potential, energy=E, components=(Ergodic("gas", y),),
    )


# ---------------------------------------------------------------- reachable range
@pytest.mark.parametrize("potential, lo, hi", [
    (k * y**2 / 2, -math.sqrt(2 / 81), math.sqrt(2 / 81)),
    (k * y**4 / 4, -(4 / 81) ** 0.25, (4 / 81) ** 0.25),
    (2 * y**2 + y**4, -math.sqrt(math.sqrt(2) - 1), math.sqrt(math.sqrt(2) - 1)),
    (k * (y - sp.Rational(1, 2)) ** 2 / 2, 0.5 - math.sqrt(2 / 81), 0.5 + math.sqrt(2 / 81)),
])
def test_the_range_is_where_U_reaches_E(potential, lo, hi):
    # the shifted spring was a scipy "Bracketing values" error from a fixed bracket
    s = chambers(potential)
    p = s.resolve()
    a, b = s.reachable_range(p)
    assert a == pytest.approx(lo, rel=1e-14) and b == pytest.approx(hi, rel=1e-14)
    assert s.bar_potential(p).walls == (False, False)


def test_an_off_centre_anharmonic_minimum_is_refined_to_rounding():
    s = chambers(k * (y - sp.Rational(3, 10)) ** 4 / 4 + y)
    bar = s.bar_potential(s.resolve())
    assert bar.y_min == pytest.approx(0.3 - (1 / 81) ** (1 / 3), abs=1e-15)
    for end in bar.y_range:
        assert float(bar.U(np.float64(end))) == pytest.approx(1.0, rel=1e-14)


def test_the_spring_range_is_unchanged_bit_for_bit():
    # the paper systems' tables are built over this range: a changed last bit would
    # change the seeded runs
    for kk, EE in ((81.0, 1.0), (25.0, 0.7), (3.7, 1.0), (123.456, 1.0)):
        s = chambers(k * y**2 / 2)
        a, b = s.reachable_range(s.resolve({"k": kk, "E": EE}))
        from scipy import optimize  # today's construction, written out

        def edge(d, kk=kk, EE=EE):
            step = 1e-3
            while kk * (d * step) ** 2 / 2 <= EE:
                step *= 2
            return optimize.brentq(lambda q: kk * (d * q) ** 2 / 2 - EE, 0.0, step, xtol=1e-15)

        assert (a, b) == (0.0 - edge(-1.0), 0.0 + edge(1.0))


def test_a_gas_confines_a_piston_that_U_does_not():
    s = piston()
    p = s.resolve({"g": 2.0, "E": 3.0})
    bar = s.bar_potential(p)
    lo, hi = bar.y_range
    assert bar.walls == (True, False)
    assert 0.0 < lo <= 5e-324 and hi == pytest.approx(1.5, rel=1e-15)  # U = E at g y = E
    assert bar.y_min == lo
    # the bar bounces on the gas: up and down at constant deceleration g
    assert bar.period(1.0) == pytest.approx(2 * math.sqrt(2 * 1.0) / 2.0, rel=1e-12)
    yy, vv = bar_states(np.random.default_rng(0), 3.0, bar, 0.5, 500)
    assert np.all((yy >= lo) & (yy <= 0.75)) and np.all(np.abs(0.5 * vv**2 + 2 * yy - 1.5) < 1e-14)


def test_a_gas_closes_the_side_that_an_interior_well_leaves_open():
    # U = y^2 exp(-y) has its minimum at 0 but never again reaches E = 1 for y > 0
    s = System(name="shoulder", summary="a well open to the right", d=1,
               parameters=(Parameter("E", 1.0, 0.0, 10.0, low_open=True),),
               potential=y**2 * sp.exp(-y), energy=E, components=(Ergodic("gas", 3 - y),))
    bar = s.bar_potential(s.resolve())
    lo, hi = bar.y_range
    assert bar.walls == (False, True) and bar.y_min == 0.0
    assert lo == pytest.approx(-0.7034674224983917, rel=1e-14)  # y^2 e^-y = 1
    assert hi < 3.0 and hi == pytest.approx(3.0, rel=1e-15)


def test_where_U_confines_a_vanishing_volume_is_still_an_error():
    # U reaches E beyond the walls of the chambers: the range is not cut short
    s = chambers(k * y**4 / 4)
    with pytest.raises(Exception, match="volume V_up"):
        s.resolve({"k": 0.5, "E": 1.0})


@pytest.mark.parametrize("potential, side", [
    (-y**2, "-inf"), (sp.Integer(0), "-inf"), (y**3, "-inf"), (-y, "+inf"),
])
def test_a_potential_that_confines_on_neither_count_names_the_system(potential, side):
    s = System(name="loose", summary="nothing holds the bar", d=1,
               parameters=(Parameter("E", 1.0, 0.0, 10.0, low_open=True),),
               potential=potential, energy=E, components=(Ergodic("gas", sp.Integer(1)),))
    with pytest.raises(DescriptionError) as info:
        s.resolve()
    msg = str(info.value)
    assert one_line(msg) and msg.startswith("loose: the potential U(y) = ")
    assert f"does not confine the slow variable towards y = {side}" in msg


# ---------------------------------------------------------------- the period
def test_the_period_by_quadrature_is_the_harmonic_one():
    spring = BarPotential.harmonic_spring(81.0)
    quad = dataclasses.replace(spring, harmonic=None)  # the general path, same U
    for E_b in (1.0, 0.5, 1e-3, 1e-6):
        assert quad.period(E_b) == pytest.approx(2 * math.pi / 9.0, rel=1e-12)
    assert spring.period(0.5) == 2 * math.pi / 9.0 and spring.frequency() == 9.0


def test_the_quartic_period_matches_its_closed_form():
    # U = k y^4/4: T = 4 sqrt(2/k) / A * Gamma(1/4)^2 / (4 sqrt(2 pi)), A the amplitude
    s = chambers(k * y**4 / 4)
    p = s.resolve()
    bar = s.bar_potential(p)
    for E_b in (1.0, 0.5, 0.01):
        A = (4 * E_b / 81.0) ** 0.25
        T = 4 * math.sqrt(2 / 81.0) / A * math.gamma(0.25) ** 2 / (4 * math.sqrt(2 * math.pi))
        assert bar.period(E_b) == pytest.approx(T, rel=1e-12)
    # the model's step resolves the fastest orbit: the hardening spring at E
    assert s.bar_period(p) == pytest.approx(bar.period(1.0), rel=1e-15)


# ---------------------------------------------------------------- initial bar states
def test_a_quadratic_U_draws_todays_numbers_bit_for_bit():
    rng = np.random.default_rng(5)
    yy, vv = bar_states(rng, 1.0, chambers(k * y**2 / 2).bar_potential({"k": 81.0, "h": 2.0,
                                                                       "E": 1.0}), 0.3, 200)
    phi = np.random.default_rng(5).uniform(0.0, 2.0 * np.pi, 200)
    assert np.array_equal(yy, np.sqrt(2.0 * 0.3 / 81.0) * np.cos(phi))
    assert np.array_equal(vv, -np.sqrt(2.0 * 0.3) * np.sin(phi))
    y2, v2 = bar_states(np.random.default_rng(5), 1.0, 81.0, 0.3, 200)  # a bare spring
    assert np.array_equal(y2, yy) and np.array_equal(v2, vv)


def test_the_general_construction_is_uniform_in_time():
    # on the harmonic spring the quadrature path must give the ellipse at the same phases
    quad = dataclasses.replace(BarPotential.harmonic_spring(81.0), harmonic=None)
    phi = np.random.default_rng(1).uniform(0.0, 2.0 * np.pi, 2000)
    yy, vv = quad.states(0.5, phi)
    assert np.max(np.abs(yy - math.sqrt(1 / 81) * np.cos(phi))) < 1e-13
    assert np.max(np.abs(0.5 * vv**2 + 40.5 * yy**2 - 0.5)) < 1e-15
    assert np.all(np.sign(vv[(phi > 0.1) & (phi < np.pi - 0.1)]) < 0)


@pytest.mark.parametrize("potential", [k * y**4 / 4, 2 * y**2 + y**4])
def test_members_start_on_the_level(potential):
    # was: the harmonic ellipse for every U (E_b(0) = 0.523 E asked 0.5 E for 2y^2 + y^4;
    # a math domain error for the quartic)
    s = chambers(potential)
    bar = s.bar_potential(s.resolve())
    yy, vv = bar_states(np.random.default_rng(2), 1.0, bar, 0.5, 4000)
    E_b = 0.5 * vv**2 + bar.U(yy)
    assert np.max(np.abs(E_b - 0.5)) < 1e-12
    a, b = bar.turning_points(0.5)
    assert a <= yy.min() < a + 0.05 and b - 0.05 < yy.max() <= b
    # uniform time: the fraction of the period spent below y = 0 is one half
    assert abs(np.mean(yy < 0) - 0.5) < 0.03


def test_states_at_regular_phases_keep_the_virial_theorem():
    # U ~ y^4: the time average of v^2/2 is 2/3 of E_b; regular phases average a periodic
    # function spectrally, so a phase that is not proportional to time shows at once
    s = chambers(k * y**4 / 4)
    bar = s.bar_potential(s.resolve())
    yy, vv = bar.states(0.5, np.linspace(0.0, 2 * np.pi, 512, endpoint=False))
    assert np.mean(0.5 * vv**2) == pytest.approx(0.5 * 2 / 3, rel=1e-11)
    assert np.mean(yy) == pytest.approx(0.0, abs=1e-13)


# ---------------------------------------------------------------- plugins
class _Plugin:
    @hookimpl
    def slowfast_systems(self, register):
        register(System(name="loose", summary="nothing holds the bar", d=1,
                        parameters=(Parameter("E", 1.0, 0.0, 10.0, low_open=True),),
                        potential=-y**2, energy=E, components=(Ergodic("gas", sp.Integer(1)),)))
        register(piston())
        register(chambers(k * (y - sp.Rational(1, 2)) ** 2 / 2, name="shifted"))


def test_a_system_that_does_not_confine_is_reported_and_the_next_ones_load():
    reg = load(extra={"sf_any_potential": _Plugin()})
    assert {"piston", "shifted", "rob"} <= set(reg.systems)
    assert "loose" not in reg.systems
    why = reg.failures["sf_any_potential"]
    assert one_line(why) and why.startswith("system 'loose': DescriptionError: loose: the "
                                            "potential U(y) = -y**2 does not confine")
