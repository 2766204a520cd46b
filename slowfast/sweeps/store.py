"""A directory of finished tasks: one netCDF file per task key.

Files are written to a temporary name and renamed into place, so a file that
exists is complete: a process killed mid-write leaves no half task behind, and
two workers finishing the same task (after a retry) leave one file.
"""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import xarray as xr

from .tasks import Task


class Store:
    def __init__(self, root: str | os.PathLike):
        self.root = Path(root)
        self.root.mkdir(parents=True, exist_ok=True)

    def path(self, task: Task) -> Path:
        return self.root / f"{task.key}.nc"

    def has(self, task: Task) -> bool:
        return self.path(task).exists()

    def put(self, task: Task, ds: xr.Dataset) -> Path:
        target = self.path(task)
        fd, tmp = tempfile.mkstemp(dir=self.root, suffix=".nc.part")
        os.close(fd)
        try:
            ds.to_netcdf(tmp, engine="h5netcdf")
            os.replace(tmp, target)
        finally:
            if os.path.exists(tmp):
                os.unlink(tmp)
        return target

    def get(self, task: Task) -> xr.Dataset:
        with xr.open_dataset(self.path(task), engine="h5netcdf") as ds:
            return ds.load()

    def pending(self, tasks: list[Task]) -> list[Task]:
        return [t for t in tasks if not self.has(t)]
