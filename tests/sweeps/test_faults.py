"""Stores that never lie: damaged files, a full disk, Ctrl-C and a dead scheduler.

The signal and scheduler tests drive real processes (``python -m slowfast.sweeps.toy``,
which ends like the ``slowfast`` command: one line and exit 2 on a sweep error, exit
130 on Ctrl-C) with cheap toy tasks, so no compiled model is needed.
"""

from __future__ import annotations

import errno
import logging
import os
import re
import signal
import socket
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from slowfast.sweeps import Store, run_sweep, toy
from slowfast.sweeps import store as store_module
from slowfast.sweeps.runner import (
    SchedulerError,
    _no_noise,
    _silence_worker_logs,
    compute_and_store,
    local_cluster,
)
from slowfast.sweeps.store import StoreError
from slowfast.sweeps.toy import computed, values

TIMEOUT = 120  # seconds any one subprocess may take before the test fails


def wait_for(predicate, what: str, timeout: float = TIMEOUT) -> None:
    deadline = time.monotonic() + timeout
    while not predicate():
        if time.monotonic() > deadline:
            raise AssertionError(f"timed out waiting for {what}")
        time.sleep(0.05)


@pytest.fixture(scope="module")
def reference(tmp_path_factory) -> list[np.ndarray]:
    """The toy sweep's numbers, computed once in this process."""
    store = Store(tmp_path_factory.mktemp("ref"))
    tasks = toy.tasks(8)
    run_sweep(tasks, store, local=True, progress=False)
    return values(store, tasks)


# -- damaged files -----------------------------------------------------------

def test_truncated_or_flipped_file_is_recomputed_never_read(tmp_path, capfd, reference):
    log = tmp_path / "log"
    tasks = toy.tasks(8, log=str(log))
    store = Store(tmp_path / "s")
    run_sweep(tasks, store, local=True, progress=False)
    cut, flipped = store.find(tasks[2]), store.find(tasks[5])
    cut.write_bytes(cut.read_bytes()[: cut.stat().st_size // 2])
    data = bytearray(flipped.read_bytes())
    data[len(data) // 2] ^= 0x01  # one bit, same size: only a checksum can tell
    flipped.write_bytes(bytes(data))
    capfd.readouterr()

    with pytest.raises(StoreError, match="no complete file"):
        store.get(tasks[2])  # aggregation would stop here, not read half a file
    status = run_sweep(tasks, store, local=True, progress=False)

    assert [t for t in tasks if status[t.key] == "stored"] == [tasks[2], tasks[5]]
    assert computed(log)[8:] == ["7-2", "7-5"]  # the other six were not redone
    err = capfd.readouterr().err.splitlines()
    assert len(err) == 2 and all(line.startswith("slowfast: warning: store file") for line in err)
    assert any("checksum" in line for line in err)
    assert sorted(p.name for p in store.root.glob("*.corrupt")) == sorted(
        [cut.name + ".corrupt", flipped.name + ".corrupt"])
    for a, b in zip(values(store, tasks), reference, strict=True):
        np.testing.assert_array_equal(a, b)


def test_file_written_before_checksums_is_read_if_it_opens(tmp_path, capfd):
    tasks = toy.tasks(2)
    store = Store(tmp_path)
    for t in tasks:  # the old naming: <key>.nc, no checksum
        t.run().to_netcdf(tmp_path / f"{t.key}.nc", engine="h5netcdf")
    bad = tmp_path / f"{tasks[1].key}.nc"
    bad.write_bytes(bad.read_bytes()[:100])
    assert store.has(tasks[0]) and store.get(tasks[0])["x"].size == 16
    assert not store.has(tasks[1])
    assert "cannot be opened" in capfd.readouterr().err
    assert (tmp_path / f"{tasks[1].key}.nc.corrupt").exists()


# -- full disk ---------------------------------------------------------------

def disk_full_after(monkeypatch, n_ok: int) -> None:
    """Let ``n_ok`` writes succeed, then fail like a full disk: half a file, then ENOSPC."""
    real = store_module._write_file
    calls = {"n": 0}

    def writer(path, data):
        calls["n"] += 1
        if calls["n"] <= n_ok:
            return real(path, data)
        real(path, data[: len(data) // 2])
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC), str(path))

    monkeypatch.setattr(store_module, "_write_file", writer)


def test_full_disk_leaves_no_partial_file_and_one_line(tmp_path, monkeypatch, reference):
    tasks = toy.tasks(8)
    store = Store(tmp_path)
    disk_full_after(monkeypatch, 3)
    with pytest.raises(StoreError) as info:
        run_sweep(tasks, store, local=True, progress=False)
    message = str(info.value)
    assert "\n" not in message and "No space left on device" in message
    assert tasks[3].key in message
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(
        store.find(t).name for t in tasks[:3])  # three finished tasks, nothing else
    # a worker reports the error as a value, so dask does not retry a full disk
    key, error = compute_and_store(tasks[4], str(tmp_path))
    assert key == tasks[4].key and "No space left" in error
    monkeypatch.undo()
    status = run_sweep(tasks, store, local=True, progress=False)
    assert list(status.values()).count("cached") == 3
    for a, b in zip(values(store, tasks), reference, strict=True):
        np.testing.assert_array_equal(a, b)


def test_store_that_cannot_be_created_is_one_line(tmp_path):
    afile = tmp_path / "file"
    afile.write_text("not a directory")
    with pytest.raises(StoreError, match="cannot create the store directory") as info:
        Store(afile / "store")
    assert "\n" not in str(info.value)


def test_partial_files_of_dead_writers_are_removed(tmp_path):
    store = Store(tmp_path)
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    host, key = socket.gethostname(), toy.tasks(1)[0].key
    names = {"dead": f".{key}.{host}.{dead.pid}.0a1b2c3d.part",
             "alive": f".{key}.{host}.{os.getpid()}.0a1b2c3d.part",
             "other_host": f".{key}.elsewhere.example.{dead.pid}.0a1b2c3d.part"}
    for name in names.values():
        (tmp_path / name).write_bytes(b"half")
    removed = store.clean_partial()
    assert [p.name for p in removed] == [names["dead"]]
    assert {p.name for p in tmp_path.iterdir()} == {names["alive"], names["other_host"]}


# -- Ctrl-C ------------------------------------------------------------------

def toy_sweep(store: Path, log: Path, *args: str) -> subprocess.Popen:
    # a session of its own, so the test can signal the whole group as a terminal would
    return subprocess.Popen([sys.executable, "-m", "slowfast.sweeps.toy", str(store),
                             "--tasks", "8", "--delay", "0.4", "--log", str(log), *args],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=_default_sigint)


def _default_sigint() -> None:
    # a shell's background job starts with SIGINT ignored, and Python then installs no
    # KeyboardInterrupt handler: give the sweep a terminal's default disposition
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def finish(proc: subprocess.Popen) -> tuple[int, str, str]:
    try:
        out, err = proc.communicate(timeout=TIMEOUT)
    except subprocess.TimeoutExpired:
        os.killpg(proc.pid, signal.SIGKILL)
        proc.communicate()
        raise AssertionError("the sweep process did not end") from None
    return proc.returncode, out, err


@pytest.mark.slow  # a sweep run, interrupted and resumed (6 s; a cluster of two: 10 s)
@pytest.mark.parametrize("mode", [["--local"], ["--workers", "2"]], ids=["local", "cluster"])
def test_ctrl_c_keeps_finished_tasks_exits_130_and_resumes(tmp_path, mode, reference):
    root, log = tmp_path / "s", tmp_path / "log"
    proc = toy_sweep(root, log, *mode)
    wait_for(lambda: len(list(root.glob("*.nc"))) >= 2, "two finished tasks")
    os.killpg(proc.pid, signal.SIGINT)  # what Ctrl-C does: every process of the group
    rc, _, err = finish(proc)
    assert rc == 130
    assert err.splitlines() == ["toy sweep: interrupted"]  # no worker tracebacks
    kept = {p.name for p in root.glob("*.nc")}
    assert 2 <= len(kept) < 8
    assert not list(root.glob(".*.part"))
    n_before = len(computed(log))

    rc, out, err = finish(toy_sweep(root, log, "--local"))
    assert (rc, err) == (0, "")
    assert out.split() == ["stored", str(8 - len(kept)), "cached", str(len(kept))]
    assert len(computed(log)) - n_before == 8 - len(kept)  # finished tasks not redone
    tasks = toy.tasks(8, delay=0.4, log=str(log))
    for a, b in zip(values(Store(root), tasks), reference, strict=True):
        np.testing.assert_array_equal(a, b)


def test_an_interrupted_sweep_silences_its_workers_logs():
    """What the interrupted client runs on each worker before closing the cluster: a worker
    still busy when the scheduler goes would otherwise log its failed heartbeat (an ERROR
    traceback, seen once in CI under load, a second stderr line after Ctrl-C)."""
    from dask.distributed import Client

    def enabled():
        return logging.getLogger("distributed.worker").isEnabledFor(logging.ERROR)

    with local_cluster(2) as cluster, Client(cluster, set_as_default=False) as client:
        assert all(client.run(enabled).values())
        client.run(_silence_worker_logs, on_error="ignore", callback_timeout=5)
        assert not any(client.run(enabled).values())


# -- scheduler ---------------------------------------------------------------

def free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


class Cluster:
    """A dask scheduler and one worker (no nanny), as separate processes (killable)."""

    def __init__(self):
        port = free_port()
        self.address = f"tcp://127.0.0.1:{port}"
        quiet = dict(stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        self.scheduler = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_scheduler", "--host", "127.0.0.1",
             "--port", str(port), "--no-dashboard"], **quiet)
        self.worker = subprocess.Popen(
            [sys.executable, "-m", "distributed.cli.dask_worker", self.address,
             "--nthreads", "1", "--no-nanny", "--no-dashboard"], **quiet)

    def close(self):
        # killed, not terminated: a graceful close waits seconds for the dead scheduler
        for p in (self.worker, self.scheduler):
            if p.poll() is None:
                p.kill()
            p.wait(timeout=30)


@pytest.fixture
def clusters():
    made = []
    yield lambda: made.append(Cluster()) or made[-1]
    for c in made:
        c.close()


@pytest.mark.slow  # two schedulers and their workers, started and killed (9 s)
def test_dead_scheduler_is_one_line_and_sweep_resumes_on_a_new_one(tmp_path, clusters,
                                                                   reference):
    root, log = tmp_path / "s", tmp_path / "log"
    first = clusters()
    proc = toy_sweep(root, log, "--scheduler", first.address, "--connect-timeout", "60")
    wait_for(lambda: len(list(root.glob("*.nc"))) >= 2, "two finished tasks")
    first.scheduler.kill()
    rc, _, err = finish(proc)
    assert rc == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and "lost the dask scheduler" in lines[0]
    assert first.address in lines[0] and "rerun" in lines[0]
    first.close()
    kept = len(list(root.glob("*.nc")))
    assert 2 <= kept < 8

    second = clusters()
    rc, out, err = finish(toy_sweep(root, log, "--scheduler", second.address,
                                    "--connect-timeout", "60"))
    assert (rc, err) == (0, "")
    assert int(out.split()[3]) >= kept  # every task the first scheduler finished is reused
    tasks = toy.tasks(8, delay=0.4, log=str(log))
    for a, b in zip(values(Store(root), tasks), reference, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.slow  # a scheduler and its worker as processes, the worker killed (8 s)
def test_a_scheduler_without_workers_ends_the_sweep_in_one_line(tmp_path, clusters, reference):
    root, log = tmp_path / "s", tmp_path / "log"
    cluster = clusters()
    proc = toy_sweep(root, log, "--scheduler", cluster.address, "--connect-timeout", "60",
                     "--no-worker-timeout", "3")
    wait_for(lambda: len(list(root.glob("*.nc"))) >= 2, "two finished tasks")
    cluster.worker.kill()  # its only worker: the scheduler stays, waiting for another
    t0 = time.monotonic()
    rc, _, err = finish(proc)
    assert 2 <= time.monotonic() - t0 < 30, time.monotonic() - t0
    assert rc == 2, err
    lines = err.splitlines()
    assert len(lines) == 1 and "has had no worker for 3 s" in lines[0], err
    assert cluster.address in lines[0] and "rerun" in lines[0]
    kept = len(list(root.glob("*.nc")))
    assert 2 <= kept < 8
    # the client may not have heard of a task the worker stored just before it died
    finished = re.search(r"; (\d+) of 8 tasks finished and are kept", lines[0])
    assert finished and 1 <= int(finished.group(1)) <= kept

    rc, out, err = finish(toy_sweep(root, log, "--local"))
    assert (rc, err) == (0, "")
    assert out.split()[3] == str(kept)  # every finished task kept and reused
    tasks = toy.tasks(8, delay=0.4, log=str(log))
    for a, b in zip(values(Store(root), tasks), reference, strict=True):
        np.testing.assert_array_equal(a, b)


@pytest.mark.parametrize("address", ["tcp://127.0.0.1:{port}", "notanaddress", "tcp://:x"])
def test_unreachable_scheduler_is_one_line(tmp_path, address, capfd):
    address = address.format(port=free_port())  # nothing listens there
    t0 = time.monotonic()
    with pytest.raises(SchedulerError, match="cannot reach the dask scheduler") as info:
        run_sweep(toy.tasks(2), tmp_path, scheduler=address, progress=False,
                  connect_timeout=1.0)
    assert time.monotonic() - t0 < 20
    assert "\n" not in str(info.value) and repr(address) in str(info.value)
    assert not list(tmp_path.iterdir())


def test_the_event_loops_traceback_of_an_interrupted_sync_is_dropped(caplog):
    """An interrupt that lands in distributed's ``sync`` before its future exists makes the
    loop's ``cancel`` callback raise ``NameError`` for ``future``, which tornado logs as an
    ERROR traceback (seen once in a SIGTERM'd scan): a sweep drops that record, and only
    that one, and only while it runs."""
    loop_log = logging.getLogger("tornado.application")

    def log(exc):
        try:
            raise exc
        except NameError:
            loop_log.error("Exception in callback", exc_info=True)

    race = NameError("cannot access free variable 'future' where it is not associated "
                     "with a value in enclosing scope")
    with caplog.at_level(logging.ERROR, logger="tornado.application"):
        with _no_noise():
            log(race)
            log(NameError("name 'other' is not defined"))
        log(race)
    assert [str(r.exc_info[1]) for r in caplog.records] == [
        "name 'other' is not defined", str(race)]
