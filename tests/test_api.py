"""The Python API: one result type for both methods, the same numbers as the sweeps,
cheap imports, figures on the caller's axes, and the README's notebook example."""

from __future__ import annotations

import math
import os
import re
import subprocess
import sys
from dataclasses import astuple
from pathlib import Path

import matplotlib
import numpy as np
import pytest

import slowfast
from slowfast.errors import ParameterError

matplotlib.use("Agg")  # this test process only: the library itself never chooses

ROOT = Path(__file__).resolve().parents[1]
TINY = dict(ensemble=0.9, members=40, runs=2, t_max=12.0, seed=5)


@pytest.fixture(scope="module")
def rob():
    return slowfast.system("rob", k=81)


@pytest.fixture(scope="module")
def model(rob):
    return slowfast.model_runs(rob, **TINY)


@pytest.fixture(scope="module")
def direct(rob):
    return slowfast.direct_runs(rob, m=1e-4, **TINY)


def _python(code: str, **env: str) -> subprocess.CompletedProcess:
    full = {k: v for k, v in os.environ.items() if k != "MPLBACKEND"} | env
    return subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                          env=full, timeout=300)


# ---------------------------------------------------------------- import cost
def test_import_slowfast_and_the_cli_parser_load_no_heavy_package():
    out = _python("import sys, slowfast, slowfast.cli; slowfast.cli.build_parser(); "
                  "print(sorted(m for m in ('numba', 'sympy', 'xarray', 'dask', "
                  "'distributed', 'matplotlib', 'scipy') if m in sys.modules))")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "[]"


def test_figures_do_not_switch_the_backend():
    # was: importing slowfast.report.figures called matplotlib.use("Agg")
    out = _python("import matplotlib, slowfast, slowfast.report.figures, slowfast.api; "
                  "print(matplotlib.get_backend())", MPLBACKEND="svg")
    assert out.returncode == 0, out.stderr
    assert out.stdout.strip() == "svg"


# ---------------------------------------------------------------- systems
def test_system_binds_and_checks_parameters(rob):
    assert rob.params["k"] == 81.0 and rob.name == "rob" and rob.has_table
    assert rob.with_params(k=49).params["k"] == 49.0 and rob.params["k"] == 81.0
    assert "k=81.0" in repr(rob)
    with pytest.raises(ParameterError, match=r"parameter k = -1 is outside .* \(0, inf\)"):
        slowfast.system("rob", k=-1)
    with pytest.raises(slowfast.errors.PluginError, match="unknown system 'nope'"):
        slowfast.system("nope")
    assert {"rob", "stadium", "mushroom"} <= set(slowfast.systems())


def test_derive_text_dict_and_markdown(rob):
    d = slowfast.derive(rob)
    assert d.components["up"]["kind"] == "ergodic"
    assert d.y_f == pytest.approx(-0.023579, abs=1e-6)
    text = str(d)
    assert "rule scheduled_split" in text and "P(up)" in text
    latex = d.to_dict(latex=True)
    assert latex["components"]["up"]["J"] == r"\sqrt{E_{p}} \left(\frac{h}{2} - y\right)"
    assert "$" in d._repr_markdown_()


# ---------------------------------------------------------------- runners
def test_both_runners_return_the_same_type_with_provenance(model, direct):
    assert type(model) is type(direct) is slowfast.RunSet
    for rs, method in ((model, "model"), (direct, "direct")):
        assert rs.method == method and rs.system == "rob"
        assert rs.rates.shape == (2,) and rs.delta_ke.shape[0] == 2
        if rs.rate_status == "not reached":  # too few runs reached the threshold
            assert math.isnan(rs.rate) and rs.rate_bound > 0 and rs.rate_flag
        else:
            assert rs.rate == pytest.approx(np.nanmean(rs.rates))
        assert np.isfinite(rs.rate_logfit)
        a = rs.attrs
        assert a["seed"] == 5 and a["members"] == 40 and a["param_k"] == 81.0
        assert a["call"].startswith(f"slowfast.{method}_runs('rob'")
    assert direct.attrs["m"] == 1e-4 and direct.attrs["count_bar_collisions"] > 0
    np.testing.assert_array_equal(model.t, direct.t)  # one sample grid for both
    # the same seed starts the bars from the same draws
    assert model.mean_Eb[:, 0] == pytest.approx(direct.mean_Eb[:, 0], rel=1e-12)


def test_diagnostics_are_the_worst_over_runs(rob, model):
    from slowfast.report.runs import model_run

    per_run = [model_run("rob", 0.9, 40, r, 2, 5, 12.0, dict(rob.params)).attrs["max_J_drift"]
               for r in range(2)]
    assert model.attrs["max_J_drift"] == max(per_run)


def test_same_seed_same_numbers(rob, model):
    again = slowfast.model_runs(rob, **TINY)
    np.testing.assert_array_equal(again.delta_ke, model.delta_ke)


def test_runner_arguments_are_checked_before_any_work(rob):
    for kwargs, needle in (({"members": 0}, "members = 0 must be an integer >= 1"),
                           ({"runs": 2.5}, "runs = 2.5 must be an integer >= 1"),
                           ({"ensemble": 1.0}, "ensemble = 1.0 must lie in (0, 1)"),
                           ({"t_max": math.inf}, "t_max = inf must be a finite number"),
                           ({"seed": -1}, "seed = -1 must be an integer >= 0"),
                           ({"phase": "later"}, "phase 'later' must be one of")):
        with pytest.raises(ParameterError, match=re.escape(needle)):
            slowfast.model_runs(rob, **kwargs)
    with pytest.raises(ParameterError, match="no billiard table"):
        slowfast.direct_runs("plate", m=1e-4)


def test_lanes_are_checked_before_any_work(rob):
    for lanes, needle in ((5, "lanes = 5 must be one of 4, 8, 16"),
                          (0, "lanes = 0 must be an integer >= 1"),
                          (4.5, "lanes = 4.5 must be an integer")):
        with pytest.raises(ParameterError, match=re.escape(needle)):
            slowfast.direct_runs(rob, m=1e-4, lanes=lanes)
    with pytest.raises(ParameterError, match=re.escape(
            "lanes: system 'sinai' runs the direct kernel 'box-disk', which has no lanes "
            "version (kernels with lanes: rob, stem-cap); leave lanes out")):
        slowfast.direct_runs("sinai", m=1e-4, lanes=8)


def test_every_command_has_its_api_function_checked_before_any_work(rob, tmp_path):
    # the commands only parse, call these and print: the checks are the functions' own,
    # and name the Python argument here
    for name in ("reproduce", "scan", "stress", "replay_reproducer", "warm_cache",
                 "DriveSet", "Reproduction", "Scan"):
        assert name in slowfast.__all__ and getattr(slowfast, name) is not None
    for call, needle in (
            (lambda: slowfast.warm_cache(["no-such"]), "unknown system(s) ['no-such']"),
            (lambda: slowfast.warm_cache(["rob"], jobs=0), "jobs = 0 must be an integer >= 1"),
            (lambda: slowfast.stress(["rob"], tables=0),
             "tables = 0 must be an integer in [1, 1000]"),
            (lambda: slowfast.stress(["plate"]), "system 'plate' has no direct-simulation"),
            (lambda: slowfast.scan(rob, vary={"k": [60, 60]}), "vary k: 60 is given twice"),
            (lambda: slowfast.scan(rob, vary={"phase": ["later"]}), "vary phase=later: "),
            (lambda: slowfast.reproduce(["rob", "rob"]), "systems: rob is given twice"),
            (lambda: slowfast.reproduce(["plate"]), "no experiments declared for ['plate']"),
            (lambda: slowfast.reproduce(["rob"], members=0, out_dir=tmp_path),
             "members = 0 must be an integer >= 1"),
            (lambda: slowfast.replay_reproducer(tmp_path / "none.json"),
             f"replay {tmp_path / 'none.json'}: no such file")):
        with pytest.raises(ParameterError, match=re.escape(needle)):
            call()
    assert not list(tmp_path.iterdir())  # nothing written


def test_an_uninstalled_system_derives_but_does_not_run(rob):
    from dataclasses import replace

    mine = replace(rob.spec, summary="my own copy")
    assert slowfast.derive(slowfast.system(mine)).y_f == pytest.approx(-0.023579, abs=1e-6)
    with pytest.raises(ParameterError, match="not an installed plugin"):
        slowfast.model_runs(slowfast.system(mine))


# ---------------------------------------------------------------- result type
def test_dataset_round_trip_with_units(model, tmp_path):
    ds = model.to_dataset()
    for name in [*ds.data_vars, *ds.coords]:
        assert ds[name].attrs.get("units"), name
    assert ds["t"].attrs["units"] == "time unit" and ds["rate"].attrs["units"] == "1 / time unit"
    path = model.to_netcdf(tmp_path / "model.nc")
    back = slowfast.open_results(path)
    np.testing.assert_array_equal(back.rates, model.rates)
    np.testing.assert_array_equal(back.delta_ke, model.delta_ke)
    np.testing.assert_array_equal([astuple(f) for f in back.fits],  # NaN-aware
                                  [astuple(f) for f in model.fits])
    assert back.attrs["call"] == model.attrs["call"]
    assert back.fit_start == model.fit_start and back.threshold == model.threshold


def test_refit_moves_the_window(model):
    later = model.refit(threshold=0.5)
    assert later.threshold == 0.5
    done = np.isfinite(model.fit_T)
    assert np.all(later.fit_T[done] <= model.fit_T[done])


def test_open_results_refuses_what_it_cannot_read(tmp_path):
    with pytest.raises(slowfast.errors.SlowfastError, match="no results file"):
        slowfast.open_results(tmp_path / "missing.nc")
    bad = tmp_path / "bad.nc"
    bad.write_text("not netcdf")
    with pytest.raises(slowfast.errors.SlowfastError, match="not a slowfast results file"):
        slowfast.open_results(bad)


def test_plot_draws_on_the_given_axes_and_returns_it(model, direct):
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    assert model.plot(ax=ax) is ax
    assert direct.plot(ax=ax, label="direct") is ax
    labels = [t.get_text() for t in ax.get_legend().get_texts()]
    assert labels[0].startswith("model (") and labels[-1].startswith("direct (")
    new = model.plot()  # no ax: a new pyplot figure
    assert new is not ax and new.get_lines()
    plt.close("all")


# ---------------------------------------------------------------- compare
def test_compare_gives_the_runners_numbers(rob, model, direct, tmp_path):
    cmp = slowfast.compare(rob, masses=[1e-4], ensembles=[0.9], members=40, runs=2,
                           model_members=40, model_runs=2, t_max=12.0, model_t_max=12.0,
                           seed=5, local=True, progress=False)
    np.testing.assert_array_equal(cmp.model(0.9).rates, model.rates)
    np.testing.assert_array_equal(cmp.direct(1e-4, 0.9).rates, direct.rates)
    assert [r["method"] for r in cmp.rows()] == ["model", "direct"]
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots()
    assert cmp.plot(0.9, ax=ax) is ax and len(ax.get_lines()) >= 2
    plt.close(fig)
    files = cmp.write_report(tmp_path)
    assert files[0].name == "report.md" and all(f.exists() for f in files)


# ---------------------------------------------------------------- README
def readme_example() -> str:
    text = (ROOT / "README.md").read_text()
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert blocks, "the README has no Python example"
    return blocks[0]


def test_readme_notebook_example_is_short_and_runs_as_written(tmp_path):
    code = readme_example()
    lines = [ln for ln in code.splitlines() if ln.strip()]
    assert len(lines) <= 10
    out = subprocess.run([sys.executable, "-c", code], cwd=tmp_path, capture_output=True,
                         text=True, timeout=600,
                         env={k: v for k, v in os.environ.items() if k != "MPLBACKEND"})
    assert out.returncode == 0, out.stderr
    pngs = list(tmp_path.glob("*.png"))
    assert len(pngs) == 1 and pngs[0].read_bytes()[:4] == b"\x89PNG"
    assert "rate" in out.stdout
