"""Sweeps that outgrow one process: tasks, a resumable store, and a dask runner.

A sweep (systems x ensembles x masses x runs) is a list of :class:`Task`; each
names the function that computes it (``"module:function"``, so any worker can
import it) and the keyword arguments it takes. :class:`Store` keeps one netCDF
file per finished task, written atomically the moment the task finishes, so an
interrupted sweep resumes where it stopped. :func:`run_sweep` runs the pending
tasks on dask.distributed (a local cluster by default, or an existing scheduler).
"""

from .runner import run_sweep
from .store import Store
from .tasks import Task

__all__ = ["Store", "Task", "run_sweep"]
