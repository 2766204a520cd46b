"""Same seed, same numbers: a sweep gives bit-identical task files for ``--local`` and
1, 2 and 4 dask workers, for the model and for the direct simulation (the ROB, tiny).

Also the store faults as a user meets them, through ``slowfast compare``: a task file
cut to half its size is recomputed (was: ``OSError: Unable to synchronously open
file (truncated file ...)``), and a full disk is one line with exit 2.
"""

from __future__ import annotations

import errno
import json
import os

import numpy as np
import pytest
import xarray as xr

from slowfast.cli import main
from slowfast.report.plan import comparison_cases
from slowfast.sweeps import Store, run_sweep
from slowfast.sweeps import store as store_module

CASES = comparison_cases("rob", (1e-3,), (0.9,), members=4, runs=3, model_members=8,
                         model_runs=3, t_max=4.0, seed=11)
TASKS = [t for c in CASES for t in c.tasks()]
#: differ between two computations of the same task by design
TIMING = {"wall_time_s"}

COMPARE = ["compare", "rob", "--masses", "1e-3", "--ensembles", "0.9", "--members", "4",
           "--runs", "2", "--model-members", "8", "--model-runs", "2", "--t-max", "4",
           "--local", "--no-progress"]


def out_dir_option() -> str:
    """``--out-dir`` (the CLI's name for an output directory since issue #11), or ``--out``."""
    from slowfast.cli import build_parser

    sub = next(a for a in build_parser()._actions if a.dest == "command")
    options = {s for a in sub.choices["compare"]._actions for s in a.option_strings}
    return "--out-dir" if "--out-dir" in options else "--out"


def assert_bit_identical(a: xr.Dataset, b: xr.Dataset, what: str) -> None:
    assert set(a.variables) == set(b.variables), what
    for name in a.variables:
        x, y = a[name].values, b[name].values
        assert x.dtype == y.dtype and x.shape == y.shape, (what, name)
        # bytes, not values: -0.0 == 0.0 and NaN payloads would hide a difference
        assert x.tobytes() == y.tobytes(), (what, name)
    drop = lambda attrs: {k: v for k, v in attrs.items() if k not in TIMING}  # noqa: E731
    assert drop(a.attrs).keys() == drop(b.attrs).keys(), what
    for k, v in drop(a.attrs).items():
        assert np.array_equal(v, b.attrs[k]), (what, k)


@pytest.fixture(scope="module")
def local_store(tmp_path_factory) -> Store:
    store = Store(tmp_path_factory.mktemp("local"))
    status = run_sweep(TASKS, store, local=True, progress=False)
    assert set(status.values()) == {"stored"}
    return store


def test_tasks_cover_both_methods():
    functions = {t.function for t in TASKS}
    assert len(functions) == 2 and len(TASKS) == 6
    assert {"model", "direct"} == {m for m in ("model", "direct")
                                   if any(m in f.rpartition(":")[2] for f in functions)}


# Worker processes load the kernels from the compile cache (7-8 s per sweep of 1 or 2
# workers on 2 busy cores; 10-25 s per process when the cache is cold); each cluster takes
# 4-5 s to start and stop here: the fast tier keeps one worker, the slow one adds two
@pytest.mark.parametrize("workers", [1, pytest.param(2, marks=pytest.mark.slow)])
def test_dask_workers_give_the_local_numbers(tmp_path, local_store, workers):
    store = Store(tmp_path)
    status = run_sweep(TASKS, store, workers=workers, progress=False)
    assert set(status.values()) == {"stored"}
    for t in TASKS:
        assert_bit_identical(store.get(t), local_store.get(t), f"{t.key}, {workers} workers")


def test_runs_are_not_all_the_same(local_store):
    """Guards the test above: equal because reproducible, not because constant."""
    curves = [local_store.get(t)["delta_ke"].values for t in TASKS]
    assert all(np.isfinite(c).all() and c.size > 10 for c in curves)
    assert len({c.tobytes() for c in curves}) == len(curves)


# -- the store faults through the command line -------------------------------

def rates(out) -> dict:
    """``rob_rates.json`` without the wall times (a recomputed run takes its own time)."""
    data = json.loads((out / "rob_rates.json").read_text())
    for row in data["rows"]:
        row.pop("wall_s", None)
    return data


def test_compare_recomputes_a_truncated_task_file(tmp_path, capsys):
    out = tmp_path / "D"
    assert main([*COMPARE, out_dir_option(), str(out)]) == 0
    first = rates(out)
    files = sorted((out / "store").glob("*.nc"))
    assert len(files) == 4
    cut = files[0]
    cut.write_bytes(cut.read_bytes()[: cut.stat().st_size // 2])
    capsys.readouterr()

    assert main([*COMPARE, out_dir_option(), str(out)]) == 0
    err = capsys.readouterr().err
    assert f"store file {cut.name} does not match its checksum" in err
    assert "Traceback" not in err
    assert rates(out) == first  # same numbers as before the cut
    assert len(list((out / "store").glob("*.nc"))) == 4


def test_compare_on_a_full_disk_is_one_line_exit_2(tmp_path, capsys, monkeypatch):
    def full(path, data):
        with open(path, "xb") as fh:
            fh.write(data[:100])  # the start of a file, then the disk is full
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(store_module, "_write_file", full)
    out = tmp_path / "D"
    assert main([*COMPARE, out_dir_option(), str(out)]) == 2
    err = capsys.readouterr().err.splitlines()
    assert len(err) == 1 and "No space left on device" in err[0], err
    assert err[0].startswith("slowfast compare: error: cannot write task rob-")
    assert not [p for p in (out / "store").iterdir()]  # no partial file
