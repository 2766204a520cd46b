"""``slowfast model``: JSON output, netCDF output, and clean errors for bad input."""

from __future__ import annotations

import argparse
import json

import pytest
import xarray as xr

from slowfast.cli import main
from slowfast.cli import model as cli_model
from slowfast.errors import ParameterError


def test_model_json_and_netcdf(capsys, tmp_path):
    out = tmp_path / "rob.nc"
    code = main(["model", "rob", "--members", "60", "--runs", "2", "--t-max", "12", "--seed",
                 "3", "--json", "--out", str(out), "--param", "k=81"])
    cap = capsys.readouterr()
    assert code == 0, cap.err
    rep = json.loads(cap.out)
    for key in ("rates", "rate_mean", "rate_std", "fit_T", "parameters", "seed", "method"):
        assert key in rep
    assert len(rep["rates"]) == 2 and len(rep["fit_T"]) == 2
    assert rep["method"] == "model" and rep["parameters"]["k"] == 81.0
    ds = xr.open_dataset(out, engine="h5netcdf")
    assert ds.sizes["run"] == 2 and ds.attrs["system"] == "rob"
    ds.close()
    # same seed, same numbers
    main(["model", "rob", "--members", "60", "--runs", "2", "--t-max", "12", "--seed", "3",
          "--json", "--no-progress"])
    assert json.loads(capsys.readouterr().out)["rates"] == rep["rates"]


@pytest.mark.parametrize("argv, needle", [
    (["--members", "0"], "--members"),
    (["--runs", "0"], "--runs"),
    (["--t-max", "-1"], "--t-max"),
    (["--ensemble", "1.2"], "--ensemble"),
    (["--phase", "later"], "phase"),
    (["--param", "k=-1"], "k"),
])
def test_bad_input_is_a_user_error(capsys, argv, needle):
    code = main(["model", "rob", "--no-progress", *argv])
    err = capsys.readouterr().err
    assert code == 2
    assert needle in err and "Traceback" not in err


def test_run_with_a_namespace():
    ns = argparse.Namespace(name="rob", param=[], ensemble=0.0, members=10, runs=1, t_max=1.0,
                            seed=1, phase="synchronised", initial="volume", dt=None,
                            sample_dt=None, threshold=1.0, fit_start=0.0, json=True, out=None,
                            no_progress=True, until_fit=False)
    with pytest.raises(ParameterError, match=r"\(0, 1\)"):
        cli_model.run(ns)
