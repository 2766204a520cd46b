"""Sweeps that outgrow one process: tasks, a resumable store, and a dask runner.

A sweep is a list of :class:`Task`, each naming the function that computes it
(``"module:function"``, so any worker can import it) and its keyword arguments.
:class:`Store` keeps one checksummed netCDF file per finished task, so an interrupted
sweep resumes where it stopped. :func:`run_sweep` runs the pending tasks on
dask.distributed (a local cluster by default, or an existing scheduler); a full disk, a
lost scheduler or Ctrl-C end it with one line and keep every finished task (see
``docs/reliability.md``).
"""

from .runner import NO_WORKER_TIMEOUT_S, SchedulerError, run_sweep
from .store import Store, StoreError, accepting_stale
from .tasks import Task

__all__ = ["NO_WORKER_TIMEOUT_S", "SchedulerError", "Store", "StoreError", "Task",
           "accepting_stale", "run_sweep"]
