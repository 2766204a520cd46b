"""A directory of finished tasks: one netCDF file per task, named by its checksum.

A task's file is ``<key>.<sha>.nc``, where ``sha`` is the start of the SHA-256 of the
file's bytes, computed when it was written. A file counts as finished only if its
bytes still hash to its name, so a truncated or otherwise damaged file is never
read back: it is moved aside to ``*.corrupt`` (with a warning) and the task is
computed again. The checksum sits in the name rather than in a second file so
that a task is still one atomic rename: two workers that finish the same task
(after a retry) each leave a complete, self-checking file, never a mismatched pair.

Files are written under a temporary ``.part`` name and renamed into place; a
write that fails (a full disk) removes its partial file and raises
:class:`StoreError`, one line. ``.part`` files of processes that died mid-write
(killed, not interrupted) are removed by :meth:`Store.clean_partial`.

Files named ``<key>.nc`` (stores written before checksums) are accepted if they
open and load; one that does not is treated like a checksum mismatch.
"""

from __future__ import annotations

import glob
import hashlib
import io
import os
import re
import secrets
import socket
import sys
from pathlib import Path

import dask
import xarray as xr

from ..errors import SlowfastError
from .tasks import Task

_DIGITS = 16  # hex digits of the SHA-256 kept in the name: 64 bits
_HEX = re.compile(f"[0-9a-f]{{{_DIGITS}}}")


class StoreError(SlowfastError):
    """A store directory cannot be created, written or read."""


def _write_file(path: Path, data: bytes) -> None:
    """Create ``path`` holding ``data``: the one place the store writes bytes."""
    with open(path, "xb") as fh:
        fh.write(data)


def _one_line(exc: BaseException) -> str:
    return (str(exc) or type(exc).__name__).strip().splitlines()[0]


def _why(exc: OSError) -> str:
    """The one-line reason of an OS error (h5py's messages run over several lines)."""
    return exc.strerror or _one_line(exc)


class Store:
    def __init__(self, root: str | os.PathLike):
        # absolute, because workers started elsewhere (``--scheduler``) may run in
        # another directory
        self.root = Path(root).absolute()
        try:
            self.root.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            raise StoreError(f"cannot create the store directory {self.root}: "
                             f"{_why(exc)}") from None
        if not os.access(self.root, os.W_OK | os.X_OK):
            raise StoreError(f"the store directory {self.root} is not writable")

    # -- finding -------------------------------------------------------------

    def _candidates(self, task: Task) -> list[Path]:
        key = task.key
        found = [p for p in self.root.glob(f"{glob.escape(key)}.*.nc")
                 if _HEX.fullmatch(p.name[len(key) + 1: -len(".nc")])]
        legacy = self.root / f"{key}.nc"
        return sorted(found) + ([legacy] if legacy.exists() else [])

    def _quarantine(self, path: Path, why: str) -> None:
        aside = path.with_name(path.name + ".corrupt")
        try:
            os.replace(path, aside)
        except FileNotFoundError:  # another process moved it first
            return
        print(f"slowfast: warning: store file {path.name} {why}: moved to {aside.name}, "
              "the task will be computed again", file=sys.stderr)

    def _load(self, task: Task, *, keep: bool) -> tuple[Path, xr.Dataset | None] | None:
        """The first of the task's files whose bytes check out (opened if ``keep``)."""
        for path in self._candidates(task):
            try:
                data = path.read_bytes()
            except FileNotFoundError:  # moved aside by another process meanwhile
                continue
            except OSError as exc:
                self._quarantine(path, f"cannot be read ({_why(exc)})")
                continue
            legacy = path.name == f"{task.key}.nc"
            if not legacy and hashlib.sha256(data).hexdigest()[:_DIGITS] != path.name[-19:-3]:
                self._quarantine(path, "does not match its checksum (truncated or damaged)")
                continue
            if keep or legacy:  # a file without a checksum must at least open
                try:
                    # from the bytes just checked, not the path, which may change meanwhile
                    with xr.open_dataset(io.BytesIO(data), engine="h5netcdf") as ds:
                        ds = ds.load()
                except Exception as exc:  # noqa: BLE001 - any failure to open is damage
                    self._quarantine(path, f"cannot be opened ({_one_line(exc)})")
                    continue
                return path, ds
            return path, None
        return None

    def find(self, task: Task) -> Path | None:
        """The task's verified file, or None; damaged files are moved aside."""
        hit = self._load(task, keep=False)
        return None if hit is None else hit[0]

    def has(self, task: Task) -> bool:
        return self.find(task) is not None

    def pending(self, tasks: list[Task]) -> list[Task]:
        return [t for t in tasks if not self.has(t)]

    # -- reading and writing -------------------------------------------------

    def get(self, task: Task) -> xr.Dataset:
        """The task's dataset, from a file that passed its checksum."""
        hit = self._load(task, keep=True)
        if hit is None:
            raise StoreError(f"task {task.key} has no complete file in {self.root}; "
                             "rerun the sweep to compute it")
        return hit[1]

    def put(self, task: Task, ds: xr.Dataset) -> Path:
        """Write atomically under the checksum's name; a failed write leaves nothing."""
        key = task.key
        tmp = self.root / f".{key}.{socket.gethostname()}.{os.getpid()}.{secrets.token_hex(4)}.part"
        # Serialised in memory, so the checksum needs no second read. Under a
        # synchronous dask scheduler, because on a dask worker xarray would take its
        # write lock from the scheduler: a round trip per file, and a hang or an
        # error when the scheduler has gone away.
        with dask.config.set(scheduler="synchronous"):
            data = bytes(ds.to_netcdf(engine="h5netcdf"))
        target = self.root / f"{key}.{hashlib.sha256(data).hexdigest()[:_DIGITS]}.nc"
        try:
            _write_file(tmp, data)
            os.replace(tmp, target)
        except OSError as exc:
            raise StoreError(f"cannot write task {key} to {self.root}: {_why(exc)} "
                             "(finished tasks are kept; rerun to resume)") from None
        finally:
            if tmp.exists():
                tmp.unlink()
        return target

    def clean_partial(self) -> list[Path]:
        """Remove ``.part`` files left by processes of this host that no longer run."""
        host, removed = socket.gethostname(), []
        for part in self.root.glob(".*.part"):
            # .<key>.<host>.<pid>.<token>.part, read from the right: keys and host
            # names may both contain dots
            head, _, rest = part.name[1:-len(".part")].rpartition(".")[0].rpartition(".")
            if not (rest.isdigit() and head.endswith(f".{host}")) or _alive(int(rest)):
                continue
            try:
                part.unlink()
                removed.append(part)
            except FileNotFoundError:
                pass
        return removed


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:  # someone else's process
        return True
    return True
