"""The driven model: the theory where there is one, exact events on the prescribed path."""

import math

import numpy as np
import pytest
from scipy import integrate, optimize

from slowfast.api.runs import drive_runs
from slowfast.driven import motion
from slowfast.driven.engine import DriveConventions, compile_driven_model
from slowfast.driven.results import drive_set
from slowfast.driven.theory import theory
from slowfast.model import _kernels as K  # noqa: N812
from slowfast.report.runs import drive_model_run

ROB = "0.1*sin(9*t)"


def within(rs, expected, k):
    err = rs.log_energy_rate_err
    assert abs(rs.log_energy_rate - expected) < k * err, (rs.log_energy_rate, err, expected)


def test_rob_model_matches_theory(registry):
    th = theory(registry.get("rob"), motion(ROB))
    rs = drive_runs("rob", motion=ROB, members=1000, runs=4, t_max=150.0, seed=3)
    within(rs, th.log_energy_rate, 3)
    assert rs.variance_rate == pytest.approx(th.variance_rate, rel=0.1)
    assert rs.attrs["count_captures"] == 0 and rs.attrs["count_splits"] > 0
    assert rs.curves["members_in_average"].min() == 1000


def ratio_and_error(a, b):
    r = b.log_energy_rate / a.log_energy_rate
    return r, r * math.hypot(a.log_energy_rate_err / a.log_energy_rate,
                             b.log_energy_rate_err / b.log_energy_rate)


@pytest.mark.slow  # two model ensembles (4 s); test_rob_model_matches_theory stays fast
def test_rob_small_amplitude_scaling_of_the_model():
    lo = drive_runs("rob", motion="0.05*sin(9*t)", members=2000, runs=4, t_max=150.0, seed=5)
    hi = drive_runs("rob", motion="0.1*sin(9*t)", members=2000, runs=4, t_max=150.0, seed=5)
    r, se = ratio_and_error(lo, hi)
    assert se < 0.5 and abs(r - 4.0) < 3 * se, (r, se)


@pytest.mark.slow
def test_rob_model_10_runs_of_2000_within_two_standard_errors(registry):
    """Issue 12: 10 runs x 2000 members within 2 standard errors of SPEC 9's rate, and
    the ratio of the rates at A = 0.05 and 0.1 near 4 (theory: 4.008)."""
    th = theory(registry.get("rob"), motion(ROB))
    hi = drive_runs("rob", motion=ROB, members=2000, runs=10, t_max=200.0)
    within(hi, th.log_energy_rate, 2)
    lo = drive_runs("rob", motion="0.05*sin(9*t)", members=2000, runs=10, t_max=200.0)
    r, se = ratio_and_error(lo, hi)
    assert abs(r - 4.0) < 2 * se and se < 0.3, (r, se)


@pytest.mark.slow
def test_toy_schedule_model_matches_its_theory(toy_schedule):
    m = motion("0.3*sin(2*t) + 0.1*cos(5*t)")
    th = theory(toy_schedule, m)
    rs = drive_set([drive_model_run(toy_schedule, m, 1000, r, 4, 11, 150.0) for r in range(4)])
    within(rs, th.log_energy_rate, 3)
    assert rs.variance_rate == pytest.approx(th.variance_rate, rel=0.1)


@pytest.mark.slow  # the stadium's driven model compiles for 4 s
def test_stadium_model_does_not_grow():
    rs = drive_runs("stadium", motion="sin(t)", members=50, runs=2, t_max=60.0)
    assert abs(rs.log_energy_rate) < 1e-12 and abs(rs.variance_rate) < 1e-12
    # E_p follows V(y(t))**(-2/d): the curve moves, the stroboscopic fit sees no trend
    assert np.ptp(rs.curves["mean_log_energy"][0]) > 0.1


@pytest.fixture(scope="module")
def mushroom(registry):
    return compile_driven_model(registry.get("mushroom"), motion("sin(t)"))


@pytest.mark.slow  # the mushroom's driven model (4 s cold, 10 s for the three)
def test_mushroom_events_are_exact_on_the_path(mushroom):
    """The first capture where the closed-form hazard integrated along y(t) reaches the
    threshold; the release where w(y(t)) first returns to its capture value; E_p frozen
    while trapped and J = E_p G(y_release) after it."""
    laws, mot = mushroom.laws, mushroom.motion
    st = mushroom.initial_state(np.random.default_rng(7), 1, DriveConventions(initial="chaotic"))
    theta = st.floats[0, K.THETA]

    def rate(s):
        return max(0.0, laws.capture_density(0, float(mot.y(s))) * float(mot.dy(s)))

    grid = np.arange(0.0, 200.0, 0.01)
    cells = [integrate.quad(rate, a, b, epsabs=1e-14, limit=200)[0]
             for a, b in zip(grid[:-1], grid[1:], strict=True)]
    H = np.concatenate([[0.0], np.cumsum(cells)])
    k = int(np.argmax(theta <= H)) - 1
    assert k >= 0, "no capture within t = 200"
    t_c = optimize.brentq(lambda s: H[k] + integrate.quad(rate, grid[k], s, epsabs=1e-15)[0]
                          - theta, grid[k], grid[k + 1], xtol=1e-14)
    label = laws.control(0, float(mot.y(t_c)))
    w = np.array([laws.control(0, float(mot.y(s))) for s in grid])
    after = np.nonzero((grid > t_c + 1e-9) & (w >= label))[0][0]
    t_r = optimize.brentq(lambda s: laws.control(0, float(mot.y(s))) - label,
                          grid[after - 1], grid[after], xtol=1e-14)
    t_s = t_r + 1e-3
    ch = mushroom.advance(st, [0.0, 0.5 * (t_c + t_r), t_s])
    assert st.diag[0, K.D_FIRST_CAPTURE] == pytest.approx(t_c, rel=1e-8, abs=1e-8)
    assert st.diag[0, K.D_FIRST_RELEASE] == pytest.approx(t_r, rel=1e-8, abs=1e-8)
    assert ch.counters["captures"] == 1 and ch.counters["releases"] == 1
    lg = lambda s: laws.logG(0, float(mot.y(s)))  # noqa: E731
    frozen = lg(0.0) - lg(t_c)  # d = 2: ln E_p = ln J - ln G
    assert ch.log_energy[0, 1] == pytest.approx(frozen, abs=1e-9)
    assert ch.components[0, 1] == laws.index("cap")
    assert ch.log_energy[0, 2] == pytest.approx(frozen + lg(t_r) - lg(t_s), abs=1e-8)


@pytest.mark.slow  # the mushroom's driven model (4 s cold, 10 s for the three)
def test_mushroom_results_do_not_depend_on_the_sample_grid(mushroom):
    P = 2 * math.pi
    out = []
    for k in (8, 5):
        st = mushroom.initial_state(np.random.default_rng(3), 200)
        t = np.arange(0, 40 * k + 1) * (P / k)
        ch = mushroom.advance(st, t)
        out.append(ch.log_energy[:, ::k])
        assert ch.counters["captures"] > 50 and ch.counters["releases"] > 50
        assert ch.counters["unbracketed_events"] == 0
        assert st.diag[:, K.D_CAPTURE_MISMATCH].max() < 1e-9
        assert st.diag[:, K.D_RELEASE_MISMATCH].max() < 1e-12
    np.testing.assert_allclose(out[0], out[1], rtol=0, atol=1e-9)


@pytest.mark.slow  # the mushroom's driven model (4 s cold, 10 s for the three)
def test_mushroom_grows(mushroom):
    """The leaky system gains energy (a short run: positive within its errors)."""
    from slowfast.driven.results import reduce_log_energy

    st = mushroom.initial_state(np.random.default_rng(1), 2000)
    t = np.arange(0, 201) * 2 * math.pi
    ch = mushroom.advance(st, t)
    red = reduce_log_energy(ch.log_energy)
    slope = np.polyfit(t, red["mean_log_energy"], 1)[0]
    se = math.sqrt(red["var_log_energy"][-1] / 2000) / t[-1]
    assert slope > 3 * se, (slope, se)
