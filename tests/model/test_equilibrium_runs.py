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
    st = m.initial_state(np.random.default_rng(7), 0.1, 800)  # (the z-test's errors scale)
    m.advance(st, [25000.0])
    ch = m.advance(st, np.arange(25000.0, 30000.0, 25.0))
    chk = compare_equilibrium(ch.samples, eq)
    assert chk.ok, chk


@pytest.mark.parametrize("fraction", [0.9, 0.1])
def test_stadium_does_not_equilibrate(models, fraction):
    """Ergodic fast part: J is conserved, Delta KE never falls by a factor e.

    SPEC's estimator is then undefined (NaN, flagged). ``Delta KE`` wobbles while the
    ensemble dephases but shows no decay: the whole-window slope of ``ln|Delta KE|``
    is tiny (benchmarks/bench_model.py stadium: of order 1e-5 per unit time over
    t <= 2000, against 1e-4 for the mushroom and 0.1 for the ROB).
    """
    m = models("stadium")
    rs = run_ensemble(m, fraction, 800, 3, 400.0, seed=2, sample_dt=2.0)
    assert not rs.reached.any() and np.isnan(rs.rates).all()
    slopes = np.array([-np.polyfit(rs.t, np.log(np.abs(c)), 1)[0] for c in rs.delta_ke])
    assert np.abs(slopes).max() < 1e-3
    assert fit_rate(rs.t, rs.delta_ke[0]).reached is False
