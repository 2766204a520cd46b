"""One meaning for ±: the standard error of the mean over runs, the same number in the
API, the command-line text and JSON, the netCDF attributes and the report tables.

Results are built from known per-run rates (no simulation, no kernel compile); the
commands run in-process with their runner replaced by one that returns those results.
"""

from __future__ import annotations

import functools
import json
import math
import re

import numpy as np
import pytest

from slowfast.analysis.rates import RateFit
from slowfast.analysis.results import RunSet
from slowfast.analysis.uncertainty import plus_minus
from slowfast.cli import main
from slowfast.driven.results import RATES, DriveSet, SlopeFit

RATES_5 = [0.0051, 0.0049, 0.0062, 0.0055, 0.0060]


def _runset(rates, method: str = "model", **attrs) -> RunSet:
    t = np.linspace(0.0, 10.0, 11)
    curves = np.exp(-np.outer(np.nan_to_num(rates, nan=0.0), t))
    fits = [RateFit(float(r), 5.0 if r == r else float("nan"), r == r, 6, 1e-4, 0.0)
            for r in rates]
    return RunSet(t, curves, np.full_like(curves, 1e-3), np.full_like(curves, 0.5), fits,
                  {"system": "rob", "method": method, "members": 100, "wall_time_s": 1.0,
                   **attrs})


def _driveset(rates) -> DriveSet:
    t = np.linspace(0.0, 10.0, 11)
    n = len(rates)
    curves = {k: np.zeros((n, len(t))) for k in ("mean_log_energy", "log_mean_energy",
                                                  "var_log_energy", "skew_log_energy",
                                                  "kurt_log_energy")}
    curves["members_in_average"] = np.full((n, len(t)), 100, dtype=np.int64)
    fits = {k: [SlopeFit(float(r) * (i + 1), 1e-4, 6) for r in rates]
            for i, k in enumerate(RATES)}
    windows = np.tile([0.0, 10.0, 10.0], (n, 1))
    return DriveSet(t, curves, attrs={"system": "rob", "method": "model", "members": 100,
                                      "motion": "0.1*sin(9*t)"},
                    fits=fits, windows=windows)


def test_sem_is_spread_over_sqrt_runs_and_spread_is_std_ddof1():
    r = np.array(RATES_5)
    rs = _runset([*RATES_5, float("nan")])  # a run without a rate is left out, not zero
    assert rs.rate_runs == 5
    assert rs.rate == pytest.approx(r.mean(), rel=1e-12)
    assert rs.rate_std == pytest.approx(r.std(ddof=1), rel=1e-12)
    assert rs.rate_sem == pytest.approx(r.std(ddof=1) / math.sqrt(5), rel=1e-12)
    assert rs.rate_err == rs.rate_sem  # the older name reads the same number
    s = rs.summary()
    assert s["rate_sem"] == pytest.approx(rs.rate_sem) and s["rate_runs"] == 5
    assert s["rate_std"] == pytest.approx(rs.rate_std)
    ds = rs.to_dataset()
    assert ds.attrs["rate_sem"] == pytest.approx(rs.rate_sem)
    assert "standard error of the mean" in ds.attrs["uncertainty_convention"]
    # derived, so not read back as provenance
    assert "rate_sem" not in RunSet.from_dataset(ds).attrs


def test_one_run_has_no_error_not_zero(capsys):
    rs = _runset([0.0055])
    assert math.isnan(rs.rate_sem) and math.isnan(rs.rate_std) and rs.rate_runs == 1
    assert rs.summary()["rate_sem"] is None and rs.summary()["rate_std"] is None
    assert "1 run: no error" in repr(rs)
    assert plus_minus(0.0055, float("nan"), 1) == "0.0055 (1 run: no error)"
    from slowfast.cli.common import print_rates

    print_rates("one run", rs, None)
    out = capsys.readouterr().out
    assert "1 run: no error" in out and "+-" not in out


@pytest.fixture
def fake_model_runs(monkeypatch):
    from slowfast.api import runs as api_runs

    rs = _runset(RATES_5, dt=0.01)
    # the same signature: the command reads its option defaults from the runner's
    monkeypatch.setattr(api_runs, "model_runs",
                        functools.wraps(api_runs.model_runs)(lambda *a, **k: rs))
    return rs


def test_cli_text_and_json_print_the_apis_sem(capsys, fake_model_runs):
    rs = fake_model_runs
    assert main(["model", "rob", "--runs", "5", "--no-progress"]) == 0
    text = capsys.readouterr().out
    pm = re.search(r"rate = (\S+) \+- (\S+) per unit time \(s\.e\.m\. over (\d+) runs, "
                   r"spread ([0-9.e+-]+)", text)
    assert pm, text
    assert float(pm[2]) == pytest.approx(rs.rate_sem, rel=0.05)  # printed to 2 digits
    assert float(pm[2]) != pytest.approx(rs.rate_std, rel=0.05)  # not the spread
    assert float(pm[4]) == pytest.approx(rs.rate_std, rel=0.05) and pm[3] == "5"
    assert main(["model", "rob", "--runs", "5", "--json", "--no-progress"]) == 0
    d = json.loads(capsys.readouterr().out)
    assert d["rate_sem"] == pytest.approx(rs.rate_sem, rel=1e-12)
    assert d["rate_std"] == pytest.approx(rs.rate_std, rel=1e-12)
    assert d["rate_mean"] == pytest.approx(rs.rate, rel=1e-12)


def test_report_table_prints_the_sem(tmp_path):
    from slowfast.api import registry
    from slowfast.report.compare import system_report
    from slowfast.report.markdown import RATES_NOTE, fits, table
    from slowfast.report.plan import Case

    cases = {Case("rob", "model", 0.9, 100, 5, 10.0): _runset(RATES_5),
             Case("rob", "direct", 0.9, 100, 5, 10.0, m=1e-4):
                 _runset([0.010, 0.012, 0.011, 0.013, 0.009], "direct", m=1e-4),
             Case("rob", "direct", 0.9, 100, 1, 10.0, m=1e-5):
                 _runset([0.008], "direct", m=1e-5)}
    rep = system_report(registry().get("rob"), cases, tmp_path, extrapolate=True)
    lines = table(rep)
    assert "rate ± s.e.m." in lines[0] and RATES_NOTE in lines
    model = next(ln for ln in lines if "| model |" in ln)
    rs = cases[next(iter(cases))]
    assert f"| {rs.rate:.4g} ± {rs.rate_sem:.2g} |" in model
    assert f"{rs.rate_std:.2g}" not in model
    one = next(ln for ln in lines if "| 1e-05 |" in ln)
    assert "(1 run: no error)" in one
    row = json.loads((tmp_path / "rob_rates.json").read_text())["rows"]
    assert {r["method"]: r["sem"] for r in row if r["m"] != 1e-5}["model"] == pytest.approx(
        rs.rate_sem)
    assert "fit's standard error" in "\n".join(fits(rep))


def test_driveset_sem_and_its_cli_text(capsys, monkeypatch):
    rates = [0.030, 0.034, 0.031, 0.036]
    ds = _driveset(rates)
    r = np.array(rates)
    assert ds.log_energy_rate_sem == pytest.approx(r.std(ddof=1) / 2, rel=1e-12)
    assert ds.log_energy_rate_std == pytest.approx(r.std(ddof=1), rel=1e-12)
    assert ds.log_energy_rate_err == ds.log_energy_rate_sem == ds.rate_sem
    s = ds.summary()
    for key in RATES:
        assert s[f"{key}_sem"] == pytest.approx(getattr(ds, f"{key}_sem"))
        assert s[f"{key}_err"] == s[f"{key}_sem"] and s[f"{key}_runs"] == 4
    from slowfast.api import runs as api_runs

    monkeypatch.setattr(api_runs, "drive_runs",
                        functools.wraps(api_runs.drive_runs)(lambda *a, **k: ds))
    assert main(["drive", "rob", "--motion", "0.1*sin(9*t)", "--runs", "4",
                 "--no-progress"]) == 0
    text = capsys.readouterr().out
    pm = re.search(r"log_energy_rate\s+= \S+ \+- (\S+) per unit time \(s\.e\.m\. over 4", text)
    assert pm and float(pm[1]) == pytest.approx(ds.log_energy_rate_sem, rel=0.05), text
    one = _driveset([0.03])
    assert math.isnan(one.log_energy_rate_sem) and "1 run: no error" in repr(one)
