"""Output files are written atomically, and unwritable ones are refused before any work.

A full disk is simulated in this process: the one function that writes an output's
bytes (``slowfast.io.atomic._write_all``) writes half of them and raises ENOSPC. The
slow tier repeats the case on a real 64 KB tmpfs, and a read-only mount, where the
platform lets the tests mount one.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import signal
import subprocess
import sys
import textwrap
import time
from pathlib import Path

import pytest

from slowfast.errors import ParameterError
from slowfast.io import OutputError, atomic, check_writable, write_bytes, write_json, write_text
from slowfast.testing import one_line
from slowfast.testing import run_cli as run

MODEL = ["model", "rob", "--members", "2", "--runs", "1", "--t-max", "0.5", "-q"]
COMPARE = ["compare", "rob", "--masses", "1e-4,1e-5", "--ensembles", "0.9", "--members", "2",
           "--runs", "2", "--model-members", "2", "--model-runs", "2", "--t-max", "0.5",
           "--local", "-q"]


def sha(path: Path) -> str:
    return hashlib.sha256(Path(path).read_bytes()).hexdigest()


def disk_full(monkeypatch, suffix: str = "") -> list[Path]:
    """Every output write (of a file ending in ``suffix``) stops half way with ENOSPC;
    returns the list of the temporary files it was writing."""
    import socket

    real, seen = atomic._write_all, []
    mark = f"{suffix}.{socket.gethostname()}.{os.getpid()}."  # .NAME.HOST.PID.TOKEN.part

    def half_then_enospc(fh, data):
        name = Path(str(fh.name)).name
        if mark not in name and not name.endswith(suffix or name):  # (or written in place)
            return real(fh, data)
        seen.append(Path(fh.name))
        fh.write(data[: len(data) // 2])
        fh.flush()
        raise OSError(errno.ENOSPC, os.strerror(errno.ENOSPC))

    monkeypatch.setattr(atomic, "_write_all", half_then_enospc)
    return seen


def no_parts(directory: Path) -> bool:
    return not list(Path(directory).rglob("*.part"))


# --------------------------------------------------------------------- the helper
def test_a_failed_write_keeps_the_previous_file(tmp_path, monkeypatch):
    target = tmp_path / "a.txt"
    write_text(target, "first\n")
    before = sha(target)
    seen = disk_full(monkeypatch)
    with pytest.raises(OutputError) as exc:
        write_text(target, "second, longer than the first\n" * 100)
    assert seen and not seen[0].exists() and no_parts(tmp_path)  # it did start, then cleaned
    assert sha(target) == before
    msg = str(exc.value)
    assert str(target) in msg and "No space left on device" in msg and "\n" not in msg
    assert exc.value.exit_status == 1


def test_a_file_that_does_not_read_back_is_not_renamed(tmp_path):
    target = tmp_path / "a.json"
    write_json(target, {"x": 1})
    before = sha(target)

    def bad(tmp):
        raise ValueError("garbled")

    with pytest.raises(OutputError, match="does not read back"):
        write_bytes(target, b"{}", check=bad)
    assert sha(target) == before and no_parts(tmp_path)


def test_a_replaced_file_keeps_its_permissions_and_links_stay_links(tmp_path):
    target = tmp_path / "a.txt"
    write_text(target, "one")
    target.chmod(0o640)
    link = tmp_path / "link.txt"
    link.symlink_to(target)
    write_text(link, "two")
    assert link.is_symlink() and target.read_text() == "two"
    assert target.stat().st_mode & 0o777 == 0o640


def test_a_name_near_the_limit_still_gets_a_temporary_file(tmp_path):
    target = tmp_path / ("y" * 250)  # the temporary name would be longer than 255 bytes
    check_writable(target)
    write_text(target, "fits")
    assert target.read_text() == "fits" and no_parts(tmp_path)


def test_stale_temporary_files_of_dead_processes_are_removed(tmp_path):
    dead = subprocess.Popen([sys.executable, "-c", "pass"])
    dead.wait()
    import socket

    stale = tmp_path / f".a.txt.{socket.gethostname()}.{dead.pid}.0123abcd.part"
    stale.write_bytes(b"half")
    mine = tmp_path / f".a.txt.{socket.gethostname()}.{os.getpid()}.0123abcd.part"
    mine.write_bytes(b"in progress")
    write_text(tmp_path / "a.txt", "whole")
    assert not stale.exists() and mine.exists()


@pytest.mark.parametrize("case", ["dev-full", "directory", "missing-dir", "read-only",
                                  "fifo", "no-create", "trailing-slash", "name-too-long"])
def test_unwritable_paths_are_refused(tmp_path, monkeypatch, case):
    path = {"dev-full": "/dev/full", "directory": str(tmp_path),
            "missing-dir": str(tmp_path / "no" / "x.nc"), "read-only": str(tmp_path / "ro.nc"),
            "fifo": str(tmp_path / "fifo"), "no-create": str(tmp_path / "x.nc"),
            "trailing-slash": str(tmp_path / "new") + "/",
            "name-too-long": str(tmp_path / ("x" * 300))}[case]
    if case == "dev-full" and not Path(path).exists():
        pytest.skip("no /dev/full here")
    if case == "read-only":
        Path(path).write_bytes(b"keep")
        Path(path).chmod(0o444)
    if case == "fifo":
        os.mkfifo(path)
    if case == "no-create":  # a directory where nothing can be created (EROFS), even by root
        real = os.open

        def erofs(p, *a, **k):
            if ".slowfast-probe" in str(p):
                raise OSError(errno.EROFS, os.strerror(errno.EROFS), str(p))
            return real(p, *a, **k)

        monkeypatch.setattr(atomic.os, "open", erofs)
    with pytest.raises(ParameterError) as exc:
        check_writable(path, "--out")
    assert str(exc.value).startswith(f"--out {path}") and "\n" not in str(exc.value)
    if case == "read-only":
        assert Path(path).read_bytes() == b"keep"
    assert no_parts(tmp_path) and not list(tmp_path.glob(".slowfast-probe*"))


# --------------------------------------------------------------------- --out of the commands
def test_model_out_on_a_full_disk(tmp_path, capsys, monkeypatch):
    out = tmp_path / "x.nc"
    code, _, err = run(capsys, *MODEL, "--out", str(out))
    assert code == 0, err
    before = sha(out)
    disk_full(monkeypatch)
    code, text, err = run(capsys, *MODEL, "--members", "3", "--out", str(out))
    assert code == 1 and one_line(err), err
    assert f"cannot write {out}: No space left on device" in err
    assert "rate = " in text and "run 0: rate" in text  # the computed numbers are not lost
    assert "wrote" not in text
    assert sha(out) == before and no_parts(tmp_path)
    import slowfast

    assert slowfast.open_results(out).delta_ke.shape[0] == 1  # still the first, whole file


def test_model_json_is_printed_before_a_failed_write(tmp_path, capsys, monkeypatch):
    disk_full(monkeypatch)
    code, text, err = run(capsys, *MODEL, "--json", "--out", str(tmp_path / "x.nc"))
    assert code == 1 and one_line(err)
    assert json.loads(text)["rates"] and not (tmp_path / "x.nc").exists()


@pytest.mark.parametrize("command", ["model", "direct", "drive"])
def test_unwritable_out_is_refused_before_any_work(tmp_path, capsys, monkeypatch, command):
    import importlib

    def no_work(*a, **k):
        raise AssertionError("the work started")

    # the system is bound, and its laws loaded, only after the check (every run command
    # goes through slowfast.cli.common.run_command)
    monkeypatch.setattr(importlib.import_module("slowfast.cli.common"), "bound_system", no_work)
    argv = {"model": MODEL, "direct": ["direct", "rob", "--m", "1e-4", "-q"],
            "drive": ["drive", "rob", "--motion", "0.1*sin(9*t)", "-q"]}[command]
    ro = tmp_path / "ro.nc"
    ro.write_bytes(b"keep")
    ro.chmod(0o444)
    for path in ("/dev/full", str(tmp_path), str(tmp_path / "no" / "x.nc"), str(ro)):
        code, text, err = run(capsys, *argv, "--out", path)
        assert code == 2 and one_line(err) and f"--out {path}" in err and not text, err


def test_drive_theory_json_on_a_full_disk(tmp_path, capsys, monkeypatch):
    out = tmp_path / "theory.json"
    out.write_text('{"previous": true}\n')
    before = sha(out)
    disk_full(monkeypatch)
    code, text, err = run(capsys, "drive", "rob", "--motion", "0.1*sin(9*t)", "--method",
                          "theory", "-q", "--out", str(out))
    assert code == 1 and one_line(err) and str(out) in err, err
    assert "log_energy_rate" in text and sha(out) == before


# --------------------------------------------------------------------- reports and figures
@pytest.fixture
def compared(tmp_path, capsys):
    out = tmp_path / "cmp"
    code, _, err = run(capsys, *COMPARE, "--out-dir", str(out))
    assert code == 0, err
    return out


def _store(out: Path) -> dict[str, float]:
    return {p.name: p.stat().st_mtime_ns for p in (out / "store").iterdir()}


@pytest.mark.parametrize("suffix", [".png", "report.md", "_rates.json"])
def test_a_report_or_figure_that_cannot_be_written(compared, capsys, monkeypatch, suffix):
    import slowfast.sweeps.runner as runner

    out = compared
    files = {p.name: sha(p) for p in out.iterdir() if p.is_file()}
    stored = _store(out)
    disk_full(monkeypatch, suffix)

    def no_compute(*a, **k):
        raise AssertionError("a stored task was computed again")

    monkeypatch.setattr(runner, "compute_and_store", no_compute)
    code, text, err = run(capsys, *COMPARE, "--out-dir", str(out))
    assert code == 1 and one_line(err), err
    assert "No space left on device" in err and f"kept in {out / 'store'}" in err
    assert "rerun the same command" in err
    failed = next(n for n in files if n.endswith(suffix))
    assert f"{out / failed}" in err or str(out) in err
    assert "model, E_b(0) = 0.9 E" in text and "direct, m = 0.0001" in text  # rates on stdout
    assert sha(out / failed) == files[failed] and no_parts(out)  # the previous file is intact
    assert _store(out) == stored
    # the rerun only redraws: nothing is computed (compute_and_store still refuses)
    monkeypatch.setattr(atomic, "_write_all", lambda fh, data: fh.write(data))
    code, text, err = run(capsys, *COMPARE, "--out-dir", str(out))
    assert code == 0, err
    assert _store(out) == stored and "wrote" in text


def test_sweep_outputs_refused_before_any_work(tmp_path, capsys):
    out = tmp_path / "cmp"
    out.mkdir()
    (out / "report.md").mkdir()  # a directory in its place
    code, text, err = run(capsys, *COMPARE, "--out-dir", str(out))
    assert code == 2 and one_line(err) and "report.md: is a directory" in err and not text
    assert not (out / "store").exists()  # nothing ran
    (out / "report.md").rmdir()
    (out / "rob_delta_ke_Eb0.9.png").write_bytes(b"old")
    (out / "rob_delta_ke_Eb0.9.png").chmod(0o444)
    code, text, err = run(capsys, *COMPARE, "--out-dir", str(out))
    assert code == 2 and one_line(err) and "rob_delta_ke_Eb0.9.png: is read-only" in err
    assert not (out / "store").exists()


def test_scan_json_on_a_full_disk(tmp_path, capsys, monkeypatch):
    argv = ["scan", "rob", "--ensembles", "0.9", "--members", "2", "--runs", "1", "--t-max",
            "0.5", "--local", "-q", "--out-dir", str(tmp_path)]
    disk_full(monkeypatch)
    code, text, err = run(capsys, *argv)
    assert code == 1 and one_line(err) and "rob_scan.json" in err, err
    assert "baseline" in text or "rate" in text
    assert not (tmp_path / "rob_scan.json").exists() and no_parts(tmp_path)


# --------------------------------------------------------------------- SIGTERM
def test_sigterm_unwinds_like_ctrl_c(capsys, monkeypatch):
    """In this process: the command's own SIGTERM is one line and status 143, and the
    handler it installed is put back afterwards."""
    import slowfast.cli.model as model_cli

    def terminated(args):
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)  # the handler raises before this ends
        raise AssertionError("SIGTERM did not stop the command")

    monkeypatch.setattr(model_cli, "run", terminated)
    before = signal.getsignal(signal.SIGTERM)
    code, text, err = run(capsys, *MODEL)
    assert code == 143 and err.strip() == "slowfast model: terminated (SIGTERM)"
    assert signal.getsignal(signal.SIGTERM) is before


def test_a_sigterm_taken_inside_a_finaliser_still_ends_the_command(capsys, monkeypatch):
    """Python drops an exception raised in a finaliser or weakref callback: a SIGTERM whose
    handler runs there is delivered again, and the command still ends in one line, 143."""
    import slowfast.cli.model as model_cli

    class TakesTheSignal:
        def __del__(self):
            os.kill(os.getpid(), signal.SIGTERM)
            for _ in range(10_000):  # the handler runs here, inside the finaliser
                pass

    def terminated(args):
        TakesTheSignal()
        time.sleep(5)  # the signal delivered again raises before this ends
        raise AssertionError("a SIGTERM taken in a finaliser was lost")

    monkeypatch.setattr(model_cli, "run", terminated)
    hook = sys.unraisablehook
    code, text, err = run(capsys, *MODEL)
    assert code == 143 and err.strip() == "slowfast model: terminated (SIGTERM)", err
    assert sys.unraisablehook is hook


_UNAWAITED_COMMAND = textwrap.dedent("""
    import argparse, os, signal, sys, time
    from slowfast.cli import _run

    async def pending():
        pass

    def command(args):
        waiting = pending()  # a blocking dask call holds one while it waits
        os.kill(os.getpid(), signal.SIGTERM)
        time.sleep(5)
        return 0
    sys.exit(_run(argparse.Namespace(command="toy", func=command, quiet=True, verbose=0)))
""")


def test_a_sigterm_while_a_coroutine_is_pending_is_one_line():
    proc = subprocess.run([sys.executable, "-c", _UNAWAITED_COMMAND], capture_output=True,
                          text=True, timeout=60)
    assert proc.returncode == 143, proc.stderr
    assert proc.stderr.splitlines() == ["slowfast toy: terminated (SIGTERM)"], proc.stderr


_TOY_COMMAND = textwrap.dedent("""
    import argparse, sys
    from slowfast.cli import _run
    from slowfast.sweeps import run_sweep, toy

    def sweep(args):
        run_sweep(toy.tasks(8, delay=0.5, log=sys.argv[2]), sys.argv[1], workers=2,
                  progress=False)
        return 0
    sys.exit(_run(argparse.Namespace(command="toy", func=sweep, quiet=True, verbose=0)))
""")


@pytest.mark.slow  # a local dask cluster of two workers, terminated mid-sweep (~10 s)
def test_sigterm_mid_sweep_keeps_finished_tasks_exits_143(tmp_path):
    store, log = tmp_path / "store", tmp_path / "log"
    proc = subprocess.Popen([sys.executable, "-c", _TOY_COMMAND, str(store), str(log)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 90
    while time.time() < deadline and len(list(store.glob("*.nc"))) < 2:
        time.sleep(0.1)
    proc.send_signal(signal.SIGTERM)
    out, err = proc.communicate(timeout=60)
    assert proc.returncode == 143, err
    assert err.splitlines() == ["slowfast toy: terminated (SIGTERM)"], err  # no semaphores
    kept = len(list(store.glob("*.nc")))
    assert 2 <= kept < 8
    from slowfast.sweeps import run_sweep, toy

    status = run_sweep(toy.tasks(8, delay=0.5, log=str(log)), store, local=True,
                       progress=False)
    assert sum(v == "cached" for v in status.values()) >= kept


# --------------------------------------------------------------------- real file systems
def _mount(target: Path, *options: str) -> None:
    target.mkdir()
    try:
        subprocess.run(["mount", "-t", "tmpfs", "-o", ",".join(options), "tmpfs", str(target)],
                       check=True, capture_output=True, timeout=10)
    except (OSError, subprocess.SubprocessError):
        pytest.skip("mounting a tmpfs is not permitted here")


def _umount(target: Path) -> None:
    subprocess.run(["umount", str(target)], check=False, capture_output=True, timeout=10)


@pytest.mark.slow  # mounts a tmpfs and runs `slowfast model` as a process twice (~6 s)
@pytest.mark.skipif(sys.platform != "linux", reason="tmpfs")
def test_model_out_on_a_real_full_disk(tmp_path):
    disk = tmp_path / "disk"
    _mount(disk, "size=64k")
    try:
        out = disk / "x.nc"
        first = subprocess.run(["slowfast", *MODEL, "--out", str(out)], capture_output=True,
                               text=True, timeout=120)
        assert first.returncode == 0, first.stderr
        before = sha(out)
        with open(disk / "fill", "wb", buffering=0) as fh, pytest.raises(OSError):
            while True:  # the rest of the disk
                fh.write(b"\0" * 4096)
        second = subprocess.run(["slowfast", "model", "rob", "--members", "200", "--runs", "6",
                                 "--t-max", "10", "-q", "--out", str(out)],
                                capture_output=True, text=True, timeout=120)
        assert second.returncode == 1 and one_line(second.stderr), second.stderr
        assert "No space left on device" in second.stderr and str(out) in second.stderr
        assert second.stdout.count("run ") == 6 and "rate = " in second.stdout
        assert sha(out) == before and no_parts(disk)
    finally:
        _umount(disk)


@pytest.mark.slow  # mounts a read-only tmpfs (~1 s)
@pytest.mark.skipif(sys.platform != "linux", reason="tmpfs")
def test_a_read_only_file_system_is_refused_before_any_work(tmp_path, capsys):
    disk = tmp_path / "ro"
    _mount(disk, "size=64k", "ro")
    try:
        code, text, err = run(capsys, *MODEL, "--out", str(disk / "x.nc"))
        assert code == 2 and one_line(err) and "Read-only file system" in err and not text
        code, text, err = run(capsys, *COMPARE, "--out-dir", str(disk / "cmp"))
        assert code == 2 and one_line(err) and "Read-only file system" in err and not text
    finally:
        _umount(disk)


def test_reproduce_report_on_a_full_disk(tmp_path, capsys, monkeypatch):
    """reproduce: the report cannot be written after the sweep; the rates go to stdout, the
    previous report is intact, and the rerun computes nothing."""
    import importlib
    from dataclasses import replace

    import slowfast.sweeps.runner as runner
    from slowfast.plugins import load
    from slowfast.spec.experiments import Sizes

    # the module, not the function slowfast.api.reproduce that shadows it
    rp = importlib.import_module("slowfast.api.reproduce")

    reg = load()
    tiny = Sizes(members=2, runs=2, model_members=2, model_runs=2)
    reg.experiments = [replace(e, quick=tiny, quick_t_max=0.5, model_t_max=0.5, t_max=0.5,
                               quick_masses=(1e-4,)) for e in reg.experiments
                       if e.system == "rob"]
    monkeypatch.setattr(rp, "registry", lambda: reg)
    argv = ["reproduce", "--local", "-q", "--no-portraits", "--no-driven", "--out-dir",
            str(tmp_path)]
    (tmp_path / "report.md").write_text("the previous report\n")
    before = sha(tmp_path / "report.md")
    disk_full(monkeypatch, "report.md")
    code, text, err = run(capsys, *argv)
    assert code == 1 and one_line(err) and str(tmp_path / "report.md") in err, err
    assert "rob model, E_b(0) = 0.9 E" in text and sha(tmp_path / "report.md") == before
    monkeypatch.setattr(atomic, "_write_all", lambda fh, data: fh.write(data))
    monkeypatch.setattr(runner, "compute_and_store", None)  # a rerun computes nothing
    code, text, err = run(capsys, *argv)
    assert code == 0, err
    assert "| 0.9 E | model |" in (tmp_path / "report.md").read_text()
