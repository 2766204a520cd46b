"""A directory of finished tasks: one netCDF file per task, named by its checksum.

A task's file is ``<key>.<sha>.nc``, ``sha`` the start of the SHA-256 of its bytes. A
file whose bytes no longer hash to its name is never read: it is moved aside to
``*.corrupt`` (one warning) and the task computed again. The checksum is in the name,
not a second file, so that storing a task stays one atomic rename.

A file must also be this task's, computed by this code: its attributes hold its task
key, resolved parameters and the code's version and numerics fingerprint
(:mod:`.provenance`). A file holding another task goes to ``*.corrupt``. A file from
other code, or under a task's key from before keys held resolved defaults, is *stale*:
moved aside to ``*.stale`` and recomputed, or with ``accept_stale`` (``--accept-stale``)
kept and reported; one warning line sums up a sweep's stale files.

Writes go to a ``.part`` file renamed into place; a failed write removes it and raises
:class:`StoreError`. :meth:`Store.clean_partial` removes those of killed processes.
Files named ``<key>.nc`` (written before checksums) are accepted if they check out. A
read-only store can still serve finished tasks.
"""

from __future__ import annotations

import contextlib
import contextvars
import glob
import hashlib
import io
import json
import os
import re
import stat
import sys
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import dask
import xarray as xr

from ..errors import SlowfastError
from ..io.atomic import _one_line, _part_name, _why, abandoned_parts
from .tasks import Task

_DIGITS = 16  # hex digits of the SHA-256 kept in the name: 64 bits
_HEX = re.compile(f"[0-9a-f]{{{_DIGITS}}}")

# accept_stale for a Store made without one: set for a whole command (--accept-stale)
_ACCEPT_STALE: contextvars.ContextVar[bool] = contextvars.ContextVar("accept_stale",
                                                                      default=False)


@contextlib.contextmanager
def accepting_stale(accept: bool = True) -> Iterator[None]:
    """Stores opened inside keep stale files (see the module docstring) if ``accept``."""
    token = _ACCEPT_STALE.set(bool(accept))
    try:
        yield
    finally:
        _ACCEPT_STALE.reset(token)


class StoreError(SlowfastError):
    """A store directory cannot be created, written or read."""


def _write_file(path: Path, data: bytes) -> None:
    """Create ``path`` holding ``data``: the one place the store writes bytes."""
    with open(path, "xb") as fh:
        fh.write(data)


def _writable(path: Path) -> bool:
    # os.access: a read-only mount says no even to root
    return os.access(path, os.W_OK | os.X_OK)


def _root_attrs(data: bytes) -> dict[str, Any]:
    """A netCDF file's global attributes, read with h5py alone: checking every file
    of a sweep before it starts should not cost an xarray open each."""
    import h5py

    with h5py.File(io.BytesIO(data), "r") as f:
        return {k: (v.decode() if isinstance(v, bytes) else v) for k, v in f.attrs.items()}


def _code(attrs: dict[str, Any]) -> str:
    return (f"slowfast {attrs.get('slowfast_version') or attrs.get('version') or '?'}, "
            f"numerics {attrs.get('slowfast_numerics') or 'unrecorded'}")


class Store:
    """The task files of one sweep directory (see the module docstring).

    ``accept_stale``: keep and use files from other code or other defaults (reported
    as stale) instead of moving them aside; ``None`` follows :func:`accepting_stale`.
    """

    def __init__(self, root: str | os.PathLike, *, accept_stale: bool | None = None):
        # absolute, because workers started elsewhere (``--scheduler``) may run in
        # another directory
        self.root = Path(root).absolute()
        try:
            self.root.mkdir(parents=True, exist_ok=True)
        except OSError as exc:
            if not self.root.is_dir():  # an existing store under a read-only parent is fine
                raise StoreError(f"cannot create the store directory {self.root}: "
                                 f"{_why(exc)}") from None
        if not os.access(self.root, os.R_OK | os.X_OK):
            raise StoreError(f"the store directory {self.root} is not readable")
        #: False for a read-only store: it can serve finished tasks, not compute new ones
        self.writable = _writable(self.root)
        self.accept_stale = _ACCEPT_STALE.get() if accept_stale is None else accept_stale
        #: task key -> why, for every stale file this store kept (``accept_stale``)
        self.stale: dict[str, str] = {}
        self._noted: set[str] = set()  # stale file names already in a warning
        self._notes: list[tuple[str, bool]] = []  # (why, kept) not yet warned about
        self._batch = 0

    def require_writable(self, left: int, total: int) -> None:
        """Refuse, in one line, to compute into a store that cannot be written."""
        if not self.writable:
            raise StoreError(f"the store directory {self.root} is not writable, and {left} "
                             f"of its {total} tasks are left to compute")

    # -- finding -------------------------------------------------------------

    def _candidates(self, task: Task) -> list[tuple[Path, str]]:
        """The files that may hold ``task``, each with the key its name gives."""
        out: list[tuple[Path, str]] = []
        # the legacy key second: files an earlier slowfast stored, found to be reported
        for key in dict.fromkeys((task.key, task.legacy_key)):
            found = [p for p in self.root.glob(f"{glob.escape(key)}.*.nc")
                     if _HEX.fullmatch(p.name[len(key) + 1: -len(".nc")])]
            legacy = self.root / f"{key}.nc"
            out += [(p, key) for p in sorted(found) + ([legacy] if legacy.exists() else [])]
        return out

    def _move_aside(self, path: Path, suffix: str) -> str | None:
        """Rename ``path`` to ``path + suffix``; the new name, or None if it could not be."""
        aside = path.with_name(path.name + suffix)
        try:
            os.replace(path, aside)
        except FileNotFoundError:  # another process moved it first
            return aside.name
        except OSError:  # a read-only store: the file stays, and is never read
            return None
        return aside.name

    def _quarantine(self, path: Path, why: str) -> None:
        aside = self._move_aside(path, ".corrupt")
        where = (f"moved to {aside}" if aside else
                 "left in place (the store is read-only) and not used")
        print(f"slowfast: warning: store file {path.name} {why}: {where}, "
              "the task will be computed again", file=sys.stderr)

    def _verify(self, task: Task, name_key: str, attrs: dict[str, Any]
                ) -> tuple[str, str] | None:
        """None if the file is this task's, computed by this code; else ``(kind, why)``,
        ``kind`` "wrong" (another task's contents) or "stale" (other code or defaults)."""
        from .provenance import numerics_fingerprint

        held = attrs.get("task_key")
        if held is not None and held != name_key:
            return "wrong", f"holds task {held}, not {name_key} (copied or renamed?)"
        if held is None:
            return "stale", f"records no task key ({_code(attrs)})"
        if name_key != task.key:
            return "stale", f"is stored under the key of an earlier slowfast ({_code(attrs)})"
        params = attrs.get("task_params")
        if params is not None:
            try:
                same = json.loads(params) == task.params
            except (TypeError, ValueError):
                same = False
            if not same:
                return "wrong", "holds other parameters than its key says"
        if attrs.get("slowfast_numerics") != numerics_fingerprint():
            return "stale", f"was computed by other code ({_code(attrs)})"
        return None

    def _stale(self, task: Task, path: Path, why: str) -> bool:
        """Handle a stale file: True if it is kept (``accept_stale``)."""
        if self.accept_stale:
            self.stale[task.key] = why
            if path.name not in self._noted:
                self._noted.add(path.name)
                self._notes.append((why, True))
            return True
        left = self._move_aside(path, ".stale") is None  # read-only: left, not used
        self._notes.append((why + (", left in place (read-only store)" if left else ""), False))
        return False

    def _warn(self) -> None:
        """One line for the stale files met since the last warning."""
        notes, self._notes = self._notes, []
        for kept in (False, True):
            whys = [w for w, k in notes if k is kept]
            if not whys:
                continue
            n = len(whys)
            what = whys[0] + (f"; and {n - 1} more" if n > 1 else "")
            files = "1 store file" if n == 1 else f"{n} store files"
            done = ("kept as stale (accept_stale / --accept-stale)" if kept else
                    "moved aside to *.stale, to be computed again (--accept-stale keeps them)")
            print(f"slowfast: warning: {files} in {self.root} from other code or defaults "
                  f"{done}: {what}", file=sys.stderr)

    def _load(self, task: Task, *, keep: bool) -> tuple[Path, xr.Dataset | None] | None:
        """The first of the task's files that checks out (opened if ``keep``)."""
        try:
            return self._first(task, keep)
        finally:
            if not self._batch:
                self._warn()

    def _first(self, task: Task, keep: bool) -> tuple[Path, xr.Dataset | None] | None:
        for path, name_key in self._candidates(task):
            try:
                # a FIFO (or device) with a task's name would block the read forever
                if not stat.S_ISREG(path.stat().st_mode):
                    self._quarantine(path, "is not a regular file")
                    continue
                data = path.read_bytes()
            except FileNotFoundError:  # moved aside by another process meanwhile
                continue
            except OSError as exc:
                self._quarantine(path, f"cannot be read ({_why(exc)})")
                continue
            legacy = path.name == f"{name_key}.nc"
            if not legacy and hashlib.sha256(data).hexdigest()[:_DIGITS] != path.name[-19:-3]:
                self._quarantine(path, "does not match its checksum (truncated or damaged)")
                continue
            ds = None
            try:
                # from the bytes just checked, not the path, which may change meanwhile
                if keep:
                    with xr.open_dataset(io.BytesIO(data), engine="h5netcdf") as opened:
                        ds = opened.load()
                    attrs = dict(ds.attrs)
                else:
                    attrs = _root_attrs(data)
            except Exception as exc:  # noqa: BLE001 - any failure to open is damage
                self._quarantine(path, f"cannot be opened ({_one_line(exc)})")
                continue
            kind, why = self._verify(task, name_key, attrs) or (None, "")
            if kind == "wrong":
                self._quarantine(path, why)
            elif kind is None or self._stale(task, path, why):
                return path, ds
        return None

    def find(self, task: Task) -> Path | None:
        """The task's verified file, or None; damaged and stale files are moved aside."""
        hit = self._load(task, keep=False)
        return None if hit is None else hit[0]

    def has(self, task: Task) -> bool:
        return self.find(task) is not None

    def pending(self, tasks: list[Task]) -> list[Task]:
        """The tasks without a usable file (one warning line for all stale files)."""
        self._batch += 1
        try:
            return [t for t in tasks if not self.has(t)]
        finally:
            self._batch -= 1
            if not self._batch:
                self._warn()

    # -- reading and writing -------------------------------------------------

    def get(self, task: Task) -> xr.Dataset:
        """The task's dataset, from a file that passed every check."""
        hit = self._load(task, keep=True)
        if hit is None:
            raise StoreError(f"task {task.key} has no complete file in {self.root}; "
                             "rerun the sweep to compute it")
        return hit[1]

    def put(self, task: Task, ds: xr.Dataset) -> Path:
        """Write atomically under the checksum's name; a failed write leaves nothing."""
        key = task.key
        tmp = _part_name(self.root / key)
        # Serialised in memory, so the checksum needs no second read; synchronously,
        # as on a dask worker xarray would take its write lock from the scheduler (a
        # round trip per file, and a hang if the scheduler has gone).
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
            tmp.unlink(missing_ok=True)
        return target

    def clean_partial(self) -> list[Path]:
        """Remove ``.part`` files left by processes of this host that no longer run."""
        if not self.writable:  # nothing this process could remove
            return []
        removed = []
        for part in abandoned_parts(self.root, ".*.part"):
            with contextlib.suppress(FileNotFoundError):
                part.unlink()
                removed.append(part)
        return removed
