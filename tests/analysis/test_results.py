"""RunSet summaries and the netCDF layout shared by the model and the direct simulation."""

from __future__ import annotations

import json

import numpy as np
import pytest
import xarray as xr

from slowfast.analysis.ensembles import run_generators
from slowfast.analysis.results import RunSet, param_attrs
from slowfast.analysis.samples import Samples


def _fake_runs(rates, n=400, seed=0):
    out = []
    t = np.linspace(0, 30, 301)
    for r, rng in zip(rates, run_generators(seed, len(rates)), strict=True):
        dke = 0.35 * np.exp(-r * t)
        # members whose v**2/2 - E_p averages to dke
        Ep = np.full((n, len(t)), 0.2)
        v = np.sqrt(2 * (dke + 0.2))[None, :] * np.ones((n, 1))
        v = v + rng.normal(0, 1e-6, v.shape)
        out.append(Samples(t, np.zeros_like(v), v, Ep, 1, 1.0))
    return out


def test_runset_rates_and_summary():
    rs = RunSet.from_samples(_fake_runs([0.1, 0.12, 0.11]),
                             {"system": "rob", "method": "direct", "m": 1e-7, "seed": 4,
                              **param_attrs({"k": 81.0})})
    np.testing.assert_allclose(rs.rates, [0.1, 0.12, 0.11], rtol=1e-4)
    assert rs.rate_mean == pytest.approx(0.11, rel=1e-4)
    assert rs.rate_std == pytest.approx(0.01, rel=1e-3)
    s = rs.summary()
    json.dumps(s)
    assert s["method"] == "direct" and s["m"] == 1e-7 and s["param_k"] == 81.0
    assert len(s["rates"]) == 3 and len(s["fit_T"]) == 3


def test_netcdf_roundtrip(tmp_path):
    rs = RunSet.from_samples(_fake_runs([0.2, 0.3]), {"system": "rob", "method": "model",
                                                     "until_fit": True, "note": None,
                                                     "conventions": {"phase": "random"}})
    path = tmp_path / "r.nc"
    rs.to_netcdf(str(path))
    ds = xr.open_dataset(path, engine="h5netcdf")
    assert ds.sizes == {"run": 2, "t": 301}
    np.testing.assert_allclose(ds["rate"].values, rs.rates)
    np.testing.assert_allclose(ds["delta_ke"].values, rs.delta_ke)
    assert ds.attrs["method"] == "model" and ds.attrs["until_fit"] == 1
    assert json.loads(ds.attrs["conventions"]) == {"phase": "random"}
    assert set(ds.data_vars) == {"delta_ke", "delta_ke_se", "mean_Eb", "rate", "rate_slope_se",
                                 "fit_T", "fit_reached", "fit_points", "fit_intercept"}
    assert all(ds[v].attrs["units"] for v in [*ds.data_vars, *ds.coords])
    ds.close()


def test_unreached_runs_are_nan_not_dropped():
    rs = RunSet.from_samples(_fake_runs([0.1, 0.001]))
    assert np.isnan(rs.rates[1]) and not rs.reached[1]
    assert rs.rates[0] == pytest.approx(0.1, rel=1e-4)
    # one run of two is too few for a rate: a flag and a bound instead
    assert np.isnan(rs.rate_mean) and rs.rate_status == "not reached"
    assert rs.rate_bound == pytest.approx(1.0 / 30.0)
    assert rs.summary()["rates"][1] is None
    three = RunSet.from_samples(_fake_runs([0.1, 0.001, 0.12]))
    assert three.rate_status == "partial" and three.rate_mean == pytest.approx(0.11, rel=1e-3)


def test_add_units_marks_a_stored_single_run():
    from slowfast.analysis.results import add_units

    one = xr.Dataset({"delta_ke": ("t", np.zeros(3)), "delta_ke_se": ("t", np.zeros(3)),
                      "mean_Eb": ("t", np.ones(3)), "other": ("t", np.ones(3))},
                     coords={"t": np.arange(3.0)})
    add_units(one)
    assert one["t"].attrs["units"] == "time unit"
    assert one["mean_Eb"].attrs["units"] == "energy unit"
    assert "units" not in one["other"].attrs  # unknown variables are left alone


DATA = __import__("pathlib").Path(__file__).parent / "data"


@pytest.mark.parametrize("name, kind", [("runset_before_kind.nc", "RunSet"),
                                        ("driveset_before_kind.nc", "DriveSet")])
def test_files_written_before_the_kind_attribute_still_open(name, kind, tmp_path):
    # written by the code before results carried a kind: a springy file had none
    from slowfast.analysis.results import open_results

    with xr.open_dataset(DATA / name, engine="h5netcdf") as ds:
        stored = ds.load()
    back = open_results(DATA / name)
    assert type(back).__name__ == kind
    assert back.attrs["system"] == "rob" and "kind" not in back.attrs
    if kind == "RunSet":
        np.testing.assert_array_equal(back.delta_ke, stored["delta_ke"].values)
        assert back.rate_logfit == pytest.approx(float(stored.attrs["rate_logfit"]), rel=1e-15)
    else:
        np.testing.assert_array_equal(back.rates_of("log_energy_rate"),
                                      stored["log_energy_rate"].values)
        assert back.snapshots.shape == stored["snapshot_log_energy"].shape
    again = open_results(back.to_netcdf(tmp_path / name))
    assert type(again) is type(back) and again.summary() == back.summary()


def test_open_results_dispatches_on_kind_not_on_variables(tmp_path):
    from slowfast.analysis.results import open_results
    from slowfast.driven.results import open_drive_results
    from slowfast.errors import SlowfastError

    rs = RunSet.from_samples(_fake_runs([0.1, 0.12]), {"system": "rob", "method": "model"})
    ds = rs.to_dataset()
    assert ds.attrs["kind"] == "slowfast runs"
    path = rs.to_netcdf(tmp_path / "runs.nc")
    assert type(open_results(path)) is RunSet
    with pytest.raises(SlowfastError, match="not a slowfast driven results file"):
        open_drive_results(path)
