"""Long runs approach the Liouville marginals (SPEC 6); rates of the ergodic stadium."""

from __future__ import annotations

import numpy as np
import pytest

from slowfast.analysis.equilibrium import compare_equilibrium, liouville
from slowfast.analysis.rates import fit_rate
from slowfast.model import run_ensemble


def test_rob_long_run_reaches_liouville(models, registry):
    m = models("rob")
    eq = liouville(registry.get("rob"))
    t = np.arange(150.0, 250.0, 1.0)
    st = m.initial_state(np.random.default_rng(7), 0.9, 3000)
    ch = m.advance(st, t)
    chk = compare_equilibrium(ch.samples, eq)
    assert chk.expected[0] == pytest.approx(2.0 / 3.0)
    assert chk.ok, chk


@pytest.mark.slow
def test_mushroom_long_run_reaches_liouville(models, registry):
    m = models("mushroom")
    eq = liouville(registry.get("mushroom"))
    st = m.initial_state(np.random.default_rng(7), 0.1, 1500)
    m.advance(st, [25000.0])
    ch = m.advance(st, np.arange(25000.0, 30000.0, 25.0))
    chk = compare_equilibrium(ch.samples, eq)
    assert chk.ok, chk


def test_stadium_rate_is_zero(models):
    m = models("stadium")
    rs = run_ensemble(m, 0.9, 400, 4, 400.0, seed=2, sample_dt=2.0)
    assert not rs.reached.any() and np.isnan(rs.rates).all()
    # a slope over the whole window is indistinguishable from 0
    slopes = np.array([-np.polyfit(rs.t, np.log(np.abs(c)), 1)[0] for c in rs.delta_ke])
    assert abs(slopes.mean()) < 4 * slopes.std(ddof=1) / np.sqrt(len(slopes)) + 1e-5
    assert fit_rate(rs.t, rs.delta_ke[0]).reached is False
