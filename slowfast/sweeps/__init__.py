"""Sweeps that outgrow one process: tasks, a resumable store, and a dask runner.

A sweep (systems x ensembles x masses x runs) is a list of :class:`Task`; each
names the function that computes it (``"module:function"``, so any worker can
import it) and the keyword arguments it takes. :class:`Store` keeps one netCDF
file per finished task, written atomically the moment the task finishes and named
by its checksum, so an interrupted sweep resumes where it stopped and a damaged
file is recomputed, never read. :func:`run_sweep` runs the pending tasks on
dask.distributed (a local cluster by default, or an existing scheduler); a full
disk, a lost scheduler or Ctrl-C end it with one line and keep every finished task
(see ``docs/reliability.md``).
"""

from .runner import SchedulerError, run_sweep
from .store import Store, StoreError
from .tasks import Task

__all__ = ["SchedulerError", "Store", "StoreError", "Task", "run_sweep"]
