"""Command-line conventions: help and defaults, one meaning for --out, -q/-v, progress
bars, units in saved files, one-line errors, and dask schedulers as users meet them."""

from __future__ import annotations

import argparse
import json
import time

import pytest
import xarray as xr

from slowfast.cli import build_parser
from slowfast.testing import one_line
from slowfast.testing import run_cli as run

TINY = ["--members", "20", "--runs", "1", "--t-max", "2"]
COMPARE_TINY = ["compare", "rob", "--masses", "1e-4", "--ensembles", "0.9", "--members", "10",
                "--runs", "1", "--model-members", "10", "--model-runs", "1", "--t-max", "2",
                "--model-t-max", "2"]


def subcommands() -> dict[str, argparse.ArgumentParser]:
    parser = build_parser()
    sub = next(a for a in parser._actions if isinstance(a, argparse._SubParsersAction))
    return dict(sub.choices)


# ---------------------------------------------------------------- help and defaults
def test_every_option_has_help_and_states_its_default():
    flags = (argparse._StoreTrueAction, argparse._HelpAction, argparse._CountAction,
             argparse._VersionAction)
    for name, p in subcommands().items():
        formatter = p._get_formatter()
        for action in p._actions:
            if not action.option_strings or action.help == argparse.SUPPRESS:
                continue
            where = f"slowfast {name} {action.option_strings[0]}"
            assert action.help and len(action.help) > 8, where
            # required options have no default; repeatable ones start empty
            if (not isinstance(action, flags) and not action.required
                    and not (isinstance(action, argparse._AppendAction) and not action.default)):
                text = formatter._get_help_string(action) % {"default": action.default}
                assert "default" in text.lower(), where


def test_defaults_come_from_the_python_api():
    from slowfast.api.runs import defaults
    from slowfast.api.runs import direct_runs as api_direct

    p = subcommands()["direct"]
    d = {a.dest: a.default for a in p._actions}
    for key in ("ensemble", "members", "runs", "t_max", "seed", "m", "batch", "threshold"):
        assert d[key] == defaults(api_direct)[key], key


# ---------------------------------------------------------------- --out
@pytest.mark.parametrize("command", [["compare", "rob"], ["reproduce"], ["scan", "rob"]])
def test_out_is_a_file_option_and_directories_are_out_dir(capsys, command, tmp_path):
    code, _, err = run(capsys, *command, "--out", str(tmp_path))
    assert code == 2 and one_line(err)
    assert "--out names a file" in err and f"--out-dir {tmp_path}" in err


def test_out_file_is_checked_before_running(capsys, tmp_path):
    code, _, err = run(capsys, "model", "rob", *TINY, "--out", str(tmp_path / "no" / "x.nc"))
    assert code == 2 and one_line(err) and "does not exist" in err
    code, _, err = run(capsys, "model", "rob", *TINY, "--out", str(tmp_path))
    assert code == 2 and "is a directory" in err
    # a name that does not exist yet but ends in a slash means a directory, not a file
    code, _, err = run(capsys, "direct", "rob", *TINY, "--out", f"{tmp_path / 'new'}/")
    assert code == 2 and "is a directory" in err and not (tmp_path / "new").exists()


def test_saved_results_have_units_on_everything(capsys, tmp_path):
    out = tmp_path / "rob.nc"
    code, _, err = run(capsys, "direct", "rob", "--m", "1e-4", *TINY, "--out", str(out))
    assert code == 0, err
    with xr.open_dataset(out, engine="h5netcdf") as ds:
        for name in [*ds.data_vars, *ds.coords]:
            assert ds[name].attrs.get("units"), name
        assert ds["t"].attrs["units"] == "time unit"


# ---------------------------------------------------------------- argparse errors
@pytest.mark.parametrize("argv", [["model", "rob", "--members", "abc"],
                                  ["model", "rob", "--initial", "nope"],
                                  ["derive"], ["nosuchcommand"]])
def test_malformed_command_lines_are_one_line_exit_2(capsys, argv):
    code, _, err = run(capsys, *argv)
    assert code == 2 and one_line(err) and "--help" in err


# ---------------------------------------------------------------- -q, -v, progress
def test_progress_bars_only_on_a_terminal_unless_asked(capsys):
    code, _, err = run(capsys, "model", "rob", *TINY)  # capsys: stderr is not a terminal
    assert code == 0 and "\r" not in err and "it/s" not in err and "run/s" not in err
    code, _, err = run(capsys, "model", "rob", *TINY, "--progress")
    assert code == 0 and "model rob" in err and "1/1" in err
    code, _, err = run(capsys, "model", "rob", *TINY, "--progress", "-q")
    assert code == 0 and "1/1" in err  # asked for explicitly: -q does not override it


def test_quiet_and_verbose(capsys, monkeypatch):
    import slowfast.api
    from slowfast.plugins import load

    reg = load()
    reg.failures["sf_broken"] = "RuntimeError: broken on purpose"
    monkeypatch.setattr(slowfast.api, "registry", lambda: reg)
    code, _, err = run(capsys, "list")
    assert code == 0 and "warning: plugin 'sf_broken' skipped" in err
    code, _, err = run(capsys, "list", "-q")
    assert code == 0 and err == ""
    code, _, err = run(capsys, "model", "rob", *TINY, "-v")
    assert code == 0 and "slowfast.model_runs('rob'" in err and " s" in err


def test_json_output_is_unchanged_by_verbosity(capsys):
    code, out, _ = run(capsys, "model", "rob", *TINY, "--json", "-v")
    assert code == 0 and json.loads(out)["method"] == "model"


# ---------------------------------------------------------------- dask
@pytest.mark.parametrize("address, needle", [
    ("notanaddress", "--scheduler 'notanaddress' is not a dask scheduler address"),
    ("tcp://127.0.0.1:9", "--scheduler tcp://127.0.0.1:9: no dask scheduler answered within "
                          "1 s (--connect-timeout)"),
])
def test_bad_or_unreachable_scheduler_is_one_line_within_the_timeout(capsys, address, needle):
    t0 = time.perf_counter()
    code, _, err = run(capsys, *COMPARE_TINY, "--scheduler", address, "--connect-timeout", "1")
    assert code == 2 and one_line(err) and needle in err
    assert time.perf_counter() - t0 < 20  # was: 30 s and a 63-line traceback


@pytest.mark.parametrize("command", [["reproduce", "--systems", "rob"],
                                     ["scan", "rob", "--runs", "1", "--members", "10"]])
def test_every_sweep_command_checks_its_scheduler_first(capsys, command, tmp_path):
    code, _, err = run(capsys, *command, "--scheduler", "notanaddress",
                       "--out-dir", str(tmp_path))
    assert code == 2 and one_line(err) and "'notanaddress' is not a dask scheduler" in err
    assert not (tmp_path / "store").exists()  # nothing ran


def test_dashboard_link_of_an_existing_scheduler(capsys, tmp_path):
    from dask.distributed import LocalCluster

    with LocalCluster(n_workers=1, threads_per_worker=1, processes=False,
                      dashboard_address="127.0.0.1:0") as cluster:
        code, _, err = run(capsys, *COMPARE_TINY, "--scheduler", cluster.scheduler_address,
                           "--out-dir", str(tmp_path))
    assert code == 0, err
    assert f"dask dashboard of {cluster.scheduler_address}: http://" in err


@pytest.mark.slow  # starts and stops a local cluster (4 s)
def test_dashboard_link_of_the_local_cluster(capsys, tmp_path):
    code, _, err = run(capsys, *COMPARE_TINY, "--dashboard", "--workers", "1",
                       "--out-dir", str(tmp_path))
    assert code == 0, err
    assert "dask dashboard of the local cluster: http://" in err
    code, _, err = run(capsys, *COMPARE_TINY, "--workers", "1", "--out-dir", str(tmp_path))
    assert code == 0 and "dashboard" not in err  # not asked for: none started
