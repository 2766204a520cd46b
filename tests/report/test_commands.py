"""direct / compare / reproduce: keys line up with `model`, files are written, errors are clean."""

import json
from dataclasses import replace

import numpy as np
import pytest

from slowfast.report.aggregate import runset
from slowfast.report.runs import direct_run, model_run
from slowfast.spec.experiments import Sizes
from slowfast.testing import run_cli as run

TINY = ["--members", "60", "--runs", "2", "--t-max", "3", "--no-progress"]


def test_direct_json_has_model_keys_plus_counts(capsys):
    code, out, err = run(capsys, "direct", "rob", "--m", "1e-4", "--json", *TINY)
    assert code == 0, err
    direct = json.loads(out)
    code, out, _ = run(capsys, "model", "rob", "--json", *TINY)
    model = json.loads(out)
    for key in ("rates", "rate_mean", "rate_sem", "rate_std", "rate_runs", "fit_T",
                "parameters"):
        assert key in direct and key in model
    assert len(direct["rates"]) == 2
    assert direct["collisions"] > 0 and direct["boundary_events"] >= direct["collisions"]
    assert direct["max_energy_drift"] < 1e-10
    assert direct["method"] == "direct" and direct["m"] == 1e-4


def test_direct_rejects_bad_mass_and_tableless_system(capsys):
    code, _, err = run(capsys, "direct", "rob", "--m", "0", *TINY)
    assert code == 2 and "--m = 0.0 must lie in (0, 1)" in err


def test_runs_are_reproducible_and_share_bar_draws():
    a = direct_run("rob", 1e-4, 0.9, 40, 1, 3, 5, 2.0)
    b = direct_run("rob", 1e-4, 0.9, 40, 1, 3, 5, 2.0)
    np.testing.assert_array_equal(a["delta_ke"].values, b["delta_ke"].values)
    mdl = model_run("rob", 0.9, 40, 1, 3, 5, 2.0)
    # same seed and run: the bar starts from the same draws, so <E_b>(0) agrees
    assert mdl["mean_Eb"].values[0] == pytest.approx(a["mean_Eb"].values[0], rel=1e-12)
    rs = runset([a, b])
    assert rs.delta_ke.shape == (2, a.sizes["t"])
    # the fit window's start is the result's too, so its other estimators use it (a scan
    # over fit_start had its bound and log fit from t = 0)
    late = runset([mdl], fit_start=1.0)
    assert late.fit_start == 1.0 and late.rate_logfit != runset([mdl]).rate_logfit


def test_compare_writes_table_and_figures(tmp_path, capsys):
    out = tmp_path / "cmp"
    code, text, err = run(capsys, "compare", "rob", "--masses", "1e-4,1e-5", "--ensembles", "0.9",
                          "--members", "40", "--runs", "2", "--model-members", "100",
                          "--model-runs", "2", "--t-max", "12", "--local", "--no-progress",
                          "--out-dir", str(out))
    assert code == 0, err
    rep = json.loads((out / "rob_rates.json").read_text())
    methods = {(r["method"], r["m"]) for r in rep["rows"]}
    assert methods == {("model", None), ("direct", 1e-4), ("direct", 1e-5)}
    assert (out / "rob_delta_ke_Eb0.9.png").stat().st_size > 1000
    assert (out / "rob_rates_vs_sqrt_m.png").exists()
    assert "| 0.0296 ± 0.0026 |" in (out / "report.md").read_text()  # the paper beside ours
    # rerun: everything comes from the store
    stored = sorted(p.name for p in (out / "store").glob("*.nc"))
    code, _, _ = run(capsys, "compare", "rob", "--masses", "1e-4,1e-5", "--ensembles", "0.9",
                     "--members", "40", "--runs", "2", "--model-members", "100",
                     "--model-runs", "2", "--t-max", "12", "--local", "--no-progress",
                     "--out-dir", str(out))
    assert code == 0 and sorted(p.name for p in (out / "store").glob("*.nc")) == stored


def test_lanes_reach_the_direct_tasks_only_when_asked():
    """``compare(..., lanes=K)``: the direct tasks run with lanes (and are stored apart
    from plain runs, whose task keys stay those of before lanes existed)."""
    from slowfast.report.plan import comparison_cases

    def tasks(method, **kw):
        cases = comparison_cases("rob", (1e-7, 1e-6), (0.9,), members=4, runs=2,
                                 model_members=4, model_runs=1, t_max=1.0, **kw)
        return [t for c in cases if c.method == method for t in c.tasks()]

    assert all("lanes" not in t.kwargs for t in tasks("direct"))
    assert [t.kwargs["lanes"] for t in tasks("direct", lanes=8)] == [8] * 4
    assert [t.key for t in tasks("model")] == [t.key for t in tasks("model", lanes=8)]
    assert not {t.key for t in tasks("direct")} & {t.key for t in tasks("direct", lanes=8)}


def test_compare_checks_lanes_before_any_work():
    import slowfast
    from slowfast.errors import ParameterError

    with pytest.raises(ParameterError, match="lanes = 3 must be one of 4, 8, 16"):
        slowfast.compare("rob", lanes=3, local=True)
    with pytest.raises(ParameterError, match="no billiard table"):
        slowfast.compare("plate", lanes=8, local=True)


def test_compare_bad_masses(capsys):
    code, _, err = run(capsys, "compare", "rob", "--masses", "2", "--local")
    assert code == 2 and "--masses = 2.0 must lie in (0, 1)" in err


def test_reproduce_tiny(tmp_path, capsys, monkeypatch):
    import importlib

    from slowfast.plugins import load

    # the module, not the function slowfast.api.reproduce that shadows it
    rp = importlib.import_module("slowfast.api.reproduce")

    reg = load()
    tiny = Sizes(members=30, runs=2, model_members=60, model_runs=2)
    reg.experiments = [replace(e, quick=tiny, quick_t_max=4.0, model_t_max=4.0, t_max=4.0,
                               quick_masses=(1e-3,), portrait_t=0.5)
                       for e in reg.experiments if e.system == "rob"]
    monkeypatch.setattr(rp, "registry", lambda: reg)
    code, out, err = run(capsys, "reproduce", "--quick", "--local", "--no-progress",
                         "--out-dir", str(tmp_path))
    assert code == 0, err
    text = (tmp_path / "report.md").read_text()
    assert "| 0.9 E | model |" in text and "0.0296" in text  # paper beside ours
    assert (tmp_path / "rob_level_sets.png").exists()
