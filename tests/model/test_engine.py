"""The model engine against the properties SPEC 3 asks for."""

from __future__ import annotations

import math

import numba
import numpy as np
import pytest

from slowfast.errors import ParameterError
from slowfast.model import Conventions
from slowfast.model import _kernels as K  # noqa: N812 - column constants

from .naive import averaged_flow_with_hazard


def log_J(laws, comps, y, Ep):
    f = np.vectorize(lambda c, s: laws.logG(int(c), float(s)))
    return 0.5 * laws.d * np.log(Ep) + f(comps, y)


# ---------------------------------------------------------------- invariants

def test_stadium_every_member_keeps_its_J(models):
    m = models("stadium")
    ch = m.simulate(np.random.default_rng(5), 0.9, 300, np.linspace(0, 200, 101))
    s = ch.samples
    lj = log_J(m.laws, ch.components, s.y, s.E_p)
    assert np.max(np.abs(np.expm1(lj - lj[:, :1]))) <= 1e-8
    assert np.max(np.abs(0.5 * s.v**2 + np.vectorize(m.laws.U)(s.y) + s.E_p - s.E)) < 1e-12


def test_rob_J_constant_within_a_stage(models):
    m = models("rob")
    P = m.laws.period
    stage = m.laws.stage_fractions[0] * P
    # stage 0 of cycles 0..5, sampled inside the stage only
    for j in range(6):
        st = m.initial_state(np.random.default_rng(j), 0.9, 400)
        t0 = j * P
        if j:
            m.advance(st, [t0])
        t = t0 + np.linspace(0.0, stage * 0.999, 25)
        ch = m.advance(st, t)
        s = ch.samples
        assert np.all(ch.components == ch.components[:, :1])
        lj = log_J(m.laws, ch.components, s.y, s.E_p)
        rel = np.abs(np.expm1(lj - lj[:, :1]))
        # relative precision of J is limited to ~1e-16 E / E_p where E_p is tiny
        assert np.all(rel <= 1e-8 + 1e-15 / s.E_p.min(axis=1, keepdims=True))


def test_mushroom_J_constant_until_first_capture(models):
    m = models("mushroom")
    st = m.initial_state(np.random.default_rng(2), 0.5, 300, Conventions(initial="chaotic"))
    t = np.linspace(0.0, 60.0, 121)
    ch = m.advance(st, t)
    s = ch.samples
    first = s.diagnostics["first_capture_t"]
    first = np.where(first < 0, np.inf, first)
    lj = log_J(m.laws, np.zeros_like(ch.components), s.y, s.E_p)
    before = t[None, :] < first[:, None]
    rel = np.abs(np.expm1(lj - lj[:, :1]))[before]
    assert before.sum() > 1000
    assert rel.max() <= 1e-8
    assert s.diagnostics["J_drift"].max() <= 1e-8
    assert s.diagnostics["energy_drift"].max() <= 1e-12


def test_bare_rk4_drift_is_fourth_order(models):
    """Without the projection the J drift is RK4's numerical damping: ~dt**5 per unit time.

    (For an oscillation RK4's amplification is ``1 - (w dt)**6 / 72`` per step, so the
    energy error per unit time is of order ``dt**5``; with the projection it is zero.)
    """
    m = models("stadium")
    drift = []
    for spp in (80, 160):
        c = Conventions(steps_per_period=spp, project=False)
        ch = m.simulate(np.random.default_rng(1), 0.9, 50, np.linspace(0, 30, 4), c)
        drift.append(ch.samples.diagnostics["J_drift"].max())
    order = math.log2(drift[0] / drift[1])
    assert 4.5 < order < 5.5, (drift, order)


def test_phase_error_converges_at_fourth_order(models):
    """With projection only the phase errs; y(t) converges like dt**4."""
    m = models("rob")
    t = np.array([0.0, 0.2])  # inside the first stage: one deterministic segment
    ys = []
    for spp in (20, 40, 320):
        ch = m.simulate(np.random.default_rng(4), 0.5, 20, t, Conventions(steps_per_period=spp))
        ys.append(ch.samples.y[:, -1])
    e1 = np.max(np.abs(ys[0] - ys[2]))
    e2 = np.max(np.abs(ys[1] - ys[2]))
    assert 3.3 < math.log2(e1 / e2) < 4.7, (e1, e2)


# ---------------------------------------------------------------- switching rules

def test_split_probabilities_match_volumes(models):
    m = models("rob")
    laws = m.laws
    P = laws.period
    t = np.arange(0, 40) * P  # stage-0 starts: the sample shows the split's outcome
    ch = m.simulate(np.random.default_rng(11), 0.5, 1500, t)
    up, down = laws.index("up"), laws.index("down")
    comp = ch.components[:, 1:].ravel()
    y = ch.samples.y[:, 1:].ravel()
    assert set(np.unique(comp)) <= {up, down}
    vol = np.vectorize(lambda c, s: laws.volume(int(c), float(s)))
    p = vol(up, y) / (vol(up, y) + vol(down, y))
    np.testing.assert_allclose(p, (1 - y) / 2, rtol=1e-12)
    hit = (comp == up).astype(float)
    z = (hit - p).sum() / np.sqrt((p * (1 - p)).sum())
    assert abs(z) < 4
    # and within bins of y
    bins = np.quantile(y, np.linspace(0, 1, 6))
    for lo, hi in zip(bins[:-1], bins[1:], strict=True):
        sel = (y >= lo) & (y < hi)
        zb = (hit[sel] - p[sel]).sum() / np.sqrt((p[sel] * (1 - p[sel])).sum())
        assert abs(zb) < 4.5
    # the free stage has only one component
    mid = m.simulate(np.random.default_rng(12), 0.5, 50, (np.arange(1, 5) + 0.75) * P)
    assert np.all(mid.components == laws.index("free"))


def test_capture_survival_matches_the_hazard(models):
    m = models("mushroom")
    laws = m.laws
    n = 4000
    st = m.initial_state(np.random.default_rng(21), 0.5, n, Conventions(initial="chaotic"))
    y0, v0 = 0.9, -0.7
    Ep0 = laws.E - 0.5 * v0**2 - laws.U(y0)
    st.floats[:, K.Y], st.floats[:, K.V], st.floats[:, K.EP] = y0, v0, Ep0
    st.floats[:, K.LOGJ] = 0.5 * laws.d * math.log(Ep0) + laws.logG(0, y0)
    t = np.linspace(0.0, 12.0, 13)
    ch = m.advance(st, t)
    first = ch.samples.diagnostics["first_capture_t"]
    first = np.where(first < 0, np.inf, first)
    ys, vs, lam = averaged_flow_with_hazard(laws, 0, 0, y0, v0, t)
    # before the first capture the member follows the deterministic flow
    alive = ~np.isinf(first)
    assert alive.sum() > 500
    S_exp = np.exp(-lam)
    S_emp = (first[:, None] > t[None, :]).mean(axis=0)
    se = np.sqrt(np.maximum(S_exp * (1 - S_exp), 1e-12) / n)
    assert lam[-1] > 0.2
    assert np.all(np.abs(S_emp - S_exp) <= 4 * se + 1e-12), (S_emp, S_exp)
    assert ch.samples.diagnostics["capture_mismatch"].max() < 1e-10


@pytest.mark.parametrize("spp", [16, 40, 160])
def test_integrated_hazard_does_not_depend_on_the_step(models, spp):
    """Along one chaotic-zone orbit, H(t) from the kernel's steps equals the DOP853 twin.

    The hazard lives where the throat opens, a band of y the bar crosses in about one
    step at the default step; it is integrated along the path in y, so even 16 steps
    per bar period give it to the table's precision.
    """
    m = models("mushroom")
    laws = m.laws
    y0, v0 = 0.9, -0.7
    Ep0 = laws.E - 0.5 * v0**2 - laws.U(y0)
    logJ = 0.5 * laws.d * math.log(Ep0) + laws.logG(0, y0)
    T = 12.0
    n = int(round(T / (m.bar_period / spp)))
    h = T / n
    y, v, haz = y0, v0, 0.0
    for _ in range(n):
        y, v, haz = m.kernel.law.step(0, 0, logJ, Ep0, y, v, haz, h, True)
    _, _, lam = averaged_flow_with_hazard(laws, 0, 0, y0, v0, np.array([0.0, T]))
    assert lam[-1] > 0.2
    assert haz == pytest.approx(lam[-1], rel=1e-7)  # measured: 1.1e-9 at every step size


def test_turning_point_of_a_cubic_path(models):
    m = models("mushroom")
    # y(t) = 1 - (t - 0.3)**2 + 0.1 (t - 0.3)**3 on [0, 1]: a cubic, reproduced exactly
    f = lambda t: 1 - (t - 0.3) ** 2 + 0.1 * (t - 0.3) ** 3  # noqa: E731
    df = lambda t: -2 * (t - 0.3) + 0.3 * (t - 0.3) ** 2  # noqa: E731
    s, yt = m.kernel.law.turning_point(f(0.0), df(0.0), f(1.0), df(1.0), 1.0)
    # df = 0 at t - 0.3 = 0 (the other root, 2/0.3 + 0.3, lies outside the step)
    assert s == pytest.approx(0.3, abs=1e-12)
    assert yt == pytest.approx(1.0, abs=1e-12)


def test_release_where_control_returns(models):
    m = models("mushroom")
    laws = m.laws
    st = m.initial_state(np.random.default_rng(3), 0.5, 500)
    trapped = st.components == laws.index("cap")
    assert trapped.any()
    w0 = np.array([laws.control(0, s) for s in st.floats[trapped, K.Y]])
    labels = st.floats[trapped, K.LABEL]
    assert np.all(labels > w0) and np.all(labels <= 1.0 + 1e-12)
    ch = m.advance(st, np.linspace(0, 100, 11))
    c = ch.samples.counters
    assert c["captures"] > 100 and c["releases"] > 100
    # captures located right at the narrowest throat are released at once (no later root)
    assert c["unbracketed_events"] <= 0.03 * c["captures"]
    assert ch.samples.diagnostics["release_mismatch"].max() < 1e-12
    # trapped members keep E_p and E_b separately
    assert np.all(np.isfinite(ch.samples.E_p))


def test_release_at_the_turning_point_on_the_first_pass(models):
    """Labels just below the largest w of a trapped orbit: released where the bar turns.

    The free bar y = -0.5 sin(t + 0.6435) turns at y = -0.5 (t = 0.9273), where w has
    its largest value along the way, 0.7394; w exceeds labels 1e-5..1e-6 below it for
    0.007..0.023 time units, far less than a step (0.157), so only the check at the
    step's turning point can see it on this pass (a step end falls inside all five
    windows with a chance of about 1e-4). Gaps much below 1e-6 stay below the
    accuracy of the step's cubic path and may wait for a later pass.
    """
    m = models("mushroom")
    laws = m.laws
    cap = laws.index("cap")
    gaps = np.array([1e-5, 5e-6, 3e-6, 2e-6, 1e-6])
    n = len(gaps)
    st = m.initial_state(np.random.default_rng(4), 0.5, n)
    y0, v0 = -0.3, -0.4
    st.floats[:, K.Y], st.floats[:, K.V] = y0, v0
    st.floats[:, K.EP] = laws.E - 0.5 * v0**2 - laws.U(y0)
    st.ints[:, K.COMP] = cap
    w_turn = laws.control(0, -0.5)
    st.floats[:, K.LABEL] = w_turn - gaps
    st.floats[:, K.THETA] = 50.0  # no capture right after the release
    ch = m.advance(st, np.array([0.5, 1.0]))
    assert ch.samples.counters["releases"] == n
    assert ch.samples.counters["turning_returns"] >= n - 1
    assert np.all(ch.components[:, 0] == cap) and np.all(ch.components[:, 1] != cap)
    assert ch.samples.diagnostics["release_mismatch"].max() < 1e-12


def test_initial_trapped_fraction_is_the_lost_volume_share(models):
    m = models("mushroom")
    laws = m.laws
    n = 20000
    st = m.initial_state(np.random.default_rng(8), 0.9, n)
    y = st.floats[:, K.Y]
    e = m._leaky[laws.index("cap")]
    p = np.array([e["V_ell"](s) / e["V"](s) for s in y])
    hit = (st.components == laws.index("cap")).astype(float)
    assert p.sum() > 50
    z = (hit - p).sum() / np.sqrt((p * (1 - p)).sum())
    assert abs(z) < 4


def test_initial_split_at_time_zero_and_phases(models):
    m = models("rob")
    laws = m.laws
    st = m.initial_state(np.random.default_rng(1), 0.5, 4000)
    assert set(np.unique(st.components)) == {laws.index("up"), laws.index("down")}
    st = m.initial_state(np.random.default_rng(1), 0.5, 4000, Conventions(phase=0.75))
    assert np.all(st.components == laws.index("free"))
    st = m.initial_state(np.random.default_rng(1), 0.5, 4000, Conventions(phase="random"))
    free = (st.components == laws.index("free")).mean()
    assert abs(free - 0.5) < 0.04


# ---------------------------------------------------------------- reproducibility, errors

def test_same_seed_same_numbers_whatever_the_threads(models):
    m = models("mushroom")
    t = np.linspace(0, 40, 9)
    before = numba.get_num_threads()
    out = []
    try:
        for threads in (1, min(2, numba.config.NUMBA_NUM_THREADS)):
            numba.set_num_threads(threads)
            ch = m.simulate(np.random.default_rng(99), 0.9, 257, t)
            out.append((ch.samples.y, ch.samples.v, ch.components, ch.samples.counters))
    finally:
        numba.set_num_threads(before)
    np.testing.assert_array_equal(out[0][0], out[1][0])
    np.testing.assert_array_equal(out[0][1], out[1][1])
    np.testing.assert_array_equal(out[0][2], out[1][2])
    assert out[0][3] == out[1][3]


def _splitmix_reference(s, n):
    """Plain-numpy splitmix64 (the twin of the jitted one)."""
    out = np.empty(n)
    s = np.uint64(s)
    with np.errstate(over="ignore"):
        for i in range(n):
            s = s + np.uint64(0x9E3779B97F4A7C15)
            z = s
            z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
            z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
            z = z ^ (z >> np.uint64(31))
            out[i] = float(z >> np.uint64(11)) / 2.0**53
    return out


@numba.njit
def _splitmix_many(seed, n):
    s = seed[0]
    out = np.empty(n)
    for i in range(n):
        s, out[i] = K.splitmix_next(s)
    return out


def test_splitmix_uniforms():
    u = _splitmix_many(np.array([12345], dtype=np.uint64), 20000)
    np.testing.assert_array_equal(u[:200], _splitmix_reference(12345, 200))
    assert u.min() >= 0.0 and u.max() < 1.0
    assert abs(u.mean() - 0.5) < 0.01


@pytest.mark.parametrize("kw", [{"phase": "sometimes"}, {"phase": 1.5}, {"initial": "x"},
                                {"dt": -1.0}])
def test_bad_conventions(kw):
    with pytest.raises(ParameterError):
        Conventions(**kw)


def test_bad_members_and_times(models):
    m = models("stadium")
    with pytest.raises(ParameterError):
        m.initial_state(np.random.default_rng(0), 0.5, 0)
    with pytest.raises(ParameterError):
        m.initial_state(np.random.default_rng(0), 1.5, 10)
    st = m.initial_state(np.random.default_rng(0), 0.5, 3)
    with pytest.raises(ParameterError):
        m.advance(st, [1.0, 0.5])


def test_trajectory_matches_the_scipy_twin(models):
    """A stem member that is never captured follows the averaged equation (DOP853 twin).

    The remaining difference is phase error, dominated by the kinks of ``w(y)`` (where
    ``w`` reaches ``h`` the force has a square-root singularity in its derivative).
    """
    m = models("mushroom")
    laws = m.laws
    st = m.initial_state(np.random.default_rng(0), 0.5, 3, Conventions(initial="chaotic"))
    st.floats[:, K.THETA] = 1e300
    y0, v0 = st.floats[:, K.Y].copy(), st.floats[:, K.V].copy()
    t = np.linspace(0.0, 20.0, 11)
    ch = m.advance(st, t, Conventions(steps_per_period=160))
    for i in range(3):
        ys, vs, _ = averaged_flow_with_hazard(laws, 0, 0, y0[i], v0[i], t)
        np.testing.assert_allclose(ch.samples.y[i], ys, atol=2e-6)
        np.testing.assert_allclose(ch.samples.v[i], vs, atol=2e-6)
