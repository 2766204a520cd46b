"""The rate estimator of SPEC 6 on synthetic curves with known answers."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from slowfast.analysis.rates import fit_rate, fit_window_end


@given(rate=st.floats(0.001, 5.0), amp=st.floats(-3.0, 3.0).filter(lambda a: abs(a) > 1e-3))
@settings(max_examples=60, deadline=None)
def test_pure_exponential_gives_its_rate(rate, amp):
    t = np.linspace(0.0, 3.0 / rate, 3001)
    fit = fit_rate(t, amp * np.exp(-rate * t))
    assert fit.reached
    assert fit.rate == pytest.approx(rate, rel=1e-9)
    # T: the first sample where the level reaches 1, i.e. at 1/rate up to one sample
    assert 1.0 / rate - 1e-9 / rate <= fit.T <= 1.0 / rate + (t[1] - t[0]) * (1 + 1e-9)


def test_window_ends_at_first_crossing():
    t = np.arange(0.0, 10.0, 0.5)
    dke = np.exp(-t)
    dke[3] = np.exp(-1.5)  # exactly reaches ln ratio 1.5 at t = 1.5
    assert fit_window_end(t, dke) == 1.0
    assert fit_window_end(t, dke, threshold=1.2) == 1.5


def test_fit_uses_only_the_window():
    t = np.linspace(0, 20, 2001)
    dke = np.where(t < 2.0, np.exp(-0.5 * t), np.exp(-1.0) * np.exp(-3.0 * (t - 2.0)))
    fit = fit_rate(t, dke)
    assert abs(fit.T - 2.0) <= 0.011
    assert fit.rate == pytest.approx(0.5, rel=1e-3)
    assert fit_rate(t, dke, threshold=3.0).rate > 0.8  # the window now includes the fast part


def test_never_reached_is_nan_and_flagged():
    t = np.linspace(0, 10, 101)
    fit = fit_rate(t, 0.3 * np.exp(-0.01 * t))
    assert not fit.reached and np.isnan(fit.rate) and np.isnan(fit.T)


def test_noisy_curve_recovers_the_rate():
    rng = np.random.default_rng(0)
    t = np.linspace(0, 60, 601)
    dke = 0.35 * np.exp(-0.1 * t) + rng.normal(0, 0.002, t.size)
    fit = fit_rate(t, dke)
    assert fit.rate == pytest.approx(0.1, abs=4 * fit.slope_se + 1e-3)


def test_sign_changes_use_the_modulus():
    t = np.linspace(0, 5, 501)
    fit = fit_rate(t, -0.2 * np.exp(-1.3 * t))
    assert fit.rate == pytest.approx(1.3, rel=1e-9)


def test_fit_start_option():
    t = np.linspace(0, 30, 3001)
    dke = 0.4 * np.exp(-0.2 * t)
    fit = fit_rate(t, dke, t_start=5.0)
    assert fit.rate == pytest.approx(0.2, rel=1e-9)
    assert abs(fit.T - 10.0) <= 0.011
