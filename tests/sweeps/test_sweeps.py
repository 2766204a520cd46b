"""Sweeps: resumable store, dask runs equal to local runs, lost workers, interrupted sweeps."""

import os
import signal
import subprocess
import sys
import textwrap
import time

import numpy as np
import pytest

from slowfast.sweeps import Store, Task, run_sweep


def toy_tasks(log, n_tasks=6, delay=0.0):
    return [Task("slowfast.sweeps.toy:draw",
                 dict(seed=7, run=i, runs=n_tasks, n=16, delay=delay, log=str(log)),
                 label=f"toy{i}") for i in range(n_tasks)]


def results(store, tasks):
    return [store.get(t)["x"].values for t in tasks]


def test_store_is_atomic_and_resumes(tmp_path):
    log = tmp_path / "log.txt"
    tasks = toy_tasks(log)
    store = Store(tmp_path / "s")
    first = run_sweep(tasks[:3], store, local=True, progress=False)
    assert set(first.values()) == {"stored"}
    second = run_sweep(tasks, store, local=True, progress=False)
    assert [second[t.key] for t in tasks] == ["cached"] * 3 + ["stored"] * 3
    assert len(log.read_text().splitlines()) == 6  # nothing computed twice
    assert not list((tmp_path / "s").glob("*.part"))
    ds = store.get(tasks[0])
    assert ds.attrs["slowfast_version"] and ds.attrs["wall_time_s"] >= 0
    assert '"seed": 7' in ds.attrs["task_kwargs"]


@pytest.mark.slow
def test_two_workers_with_one_killed_equal_one_worker(tmp_path):
    from dask.distributed import Client, LocalCluster

    log = tmp_path / "log.txt"
    tasks = toy_tasks(log, n_tasks=8, delay=1.0)
    ref_store = Store(tmp_path / "ref")
    run_sweep(tasks, ref_store, workers=1, progress=False)

    store = Store(tmp_path / "two")
    # no HTTP server on the default port, which another test's cluster may hold
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=True,
                      dashboard_address=None,
                      scheduler_kwargs={"dashboard": False, "dashboard_address": ":0"}
                      ) as cluster, Client(cluster) as client:
        pids = list(client.run(os.getpid).values())
        import threading

        def killer():
            # wait until the first task is stored, then kill a worker mid-task
            while not list(store.root.glob("*.nc")):
                time.sleep(0.05)
            os.kill(pids[0], signal.SIGKILL)

        th = threading.Thread(target=killer, daemon=True)
        th.start()
        status = run_sweep(tasks, store, scheduler=cluster.scheduler_address, progress=False)
        th.join(timeout=30)
    assert set(status) == {t.key for t in tasks}
    assert len(list(store.root.glob("*.nc"))) == len(tasks)
    for a, b in zip(results(store, tasks), results(ref_store, tasks), strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.slow  # a sweep run twice in fresh processes (4 s)
def test_interrupted_sweep_resumes_without_recomputing(tmp_path):
    log = tmp_path / "log.txt"
    root = tmp_path / "s"
    script = textwrap.dedent(f"""
        from slowfast.sweeps import Store, Task, run_sweep
        tasks = [Task("slowfast.sweeps.toy:draw",
                      dict(seed=7, run=i, runs=6, n=16, delay=0.5, log={str(log)!r}),
                      label=f"toy{{i}}") for i in range(6)]
        run_sweep(tasks, Store({str(root)!r}), local=True, progress=False)
    """)
    proc = subprocess.Popen([sys.executable, "-c", script])
    deadline = time.time() + 120
    while len(list(root.glob("*.nc"))) < 2 and time.time() < deadline:
        time.sleep(0.05)
    proc.send_signal(signal.SIGKILL)
    proc.wait()
    done_before = {p.name for p in root.glob("*.nc")}
    assert 2 <= len(done_before) < 6
    computed_before = len(log.read_text().splitlines())
    tasks = toy_tasks(log, delay=0.5)
    status = run_sweep(tasks, Store(root), local=True, progress=False)
    assert sum(v == "cached" for v in status.values()) == len(done_before)
    computed = log.read_text().splitlines()
    # only the tasks without a file were computed again
    assert len(computed) - computed_before == 6 - len(done_before)
    assert len(list(root.glob("*.nc"))) == 6


@pytest.mark.slow  # two dask clusters at once (4 s)
def test_two_local_clusters_at_once_do_not_warn_about_a_port():
    """A cluster without a dashboard still serves HTTP routes; on dask's default port a
    second one (another command's, a notebook's) warned on stderr that it was taken."""
    import warnings

    from slowfast.sweeps.runner import local_cluster

    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        with local_cluster(1), local_cluster(1):
            pass
    assert not [str(w.message) for w in seen if "already in use" in str(w.message)]


@pytest.mark.slow  # a dask cluster of two workers and two sweeps on it (6 s)
def test_two_sweeps_into_two_stores_on_one_scheduler_both_complete(tmp_path):
    """Equal tasks of two sweeps get equal task keys; were the dask keys only those, dask
    would merge the second sweep's submissions into the first's, stored in its directory."""
    import threading

    from slowfast.sweeps.runner import local_cluster

    log = tmp_path / "log.txt"
    tasks = toy_tasks(log, n_tasks=6, delay=0.3)
    ref = Store(tmp_path / "ref")
    run_sweep(tasks, ref, local=True, progress=False)

    stores = [Store(tmp_path / "a"), Store(tmp_path / "b")]
    status, errors = {}, []

    def sweep(store):
        try:
            status[store.root.name] = run_sweep(tasks, store, scheduler=address,
                                                progress=False)
        except Exception as exc:  # noqa: BLE001 - reported by the assertion below
            errors.append(exc)

    with local_cluster(2) as cluster:
        address = cluster.scheduler_address
        threads = [threading.Thread(target=sweep, args=(s,)) for s in stores]
        for th in threads:
            th.start()
        for th in threads:
            th.join(timeout=120)
    assert not errors
    assert {k: set(v.values()) for k, v in status.items()} == {"a": {"stored"},
                                                               "b": {"stored"}}
    for store in stores:
        assert len(list(store.root.glob("*.nc"))) == len(tasks)
        for a, b in zip(results(store, tasks), results(ref, tasks), strict=True):
            np.testing.assert_array_equal(a, b)
    assert len(log.read_text().splitlines()) == 3 * len(tasks)  # each sweep its own runs
