"""Run a sweep's pending tasks on dask.distributed and store each as it finishes.

Workers compute *and* store (the store is a directory every worker can reach),
so a finished task is on disk even if the client dies a moment later. A worker
that dies mid-task is replaced by its nanny and the scheduler reruns the task
elsewhere; because every task is deterministic (its seed is in its kwargs), the
rerun writes the same file. One tqdm bar tracks the whole sweep.
"""

from __future__ import annotations

import contextlib
import os
from collections.abc import Iterator

from tqdm.auto import tqdm

from .store import Store
from .tasks import Task


def compute_and_store(task: Task, root: str) -> str:
    store = Store(root)
    if not store.has(task):  # a rerun after a lost worker may find it done
        store.put(task, task.run())
    return task.key


@contextlib.contextmanager
def _client(scheduler: str | None, workers: int) -> Iterator:
    from dask.distributed import Client, LocalCluster

    if scheduler:
        with Client(scheduler) as client:
            yield client
        return
    # one task at a time per worker process, and one numba thread each, so that
    # `workers` processes share the cores without oversubscribing them
    env = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    with LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                      dashboard_address=None, env=env) as cluster, Client(cluster) as client:
        yield client


def run_sweep(
    tasks: list[Task],
    store: Store | str | os.PathLike,
    *,
    scheduler: str | None = None,
    workers: int = 2,
    progress: bool = True,
    retries: int = 3,
    local: bool = False,
) -> dict[str, str]:
    """Compute every task not yet in ``store``; return ``{key: "stored"|"cached"}``.

    ``local=True`` runs in this process without dask (same results, handy for
    debugging and for a single-core machine).
    """
    store = store if isinstance(store, Store) else Store(store)
    unique = list({t.key: t for t in tasks}.values())
    status = {t.key: "cached" for t in unique if store.has(t)}
    todo = store.pending(unique)
    bar = tqdm(total=len(unique), initial=len(status), desc="sweep", unit="task",
               disable=not progress)
    try:
        if local or not todo:
            for t in todo:
                compute_and_store(t, str(store.root))
                status[t.key] = "stored"
                bar.update()
            return status
        from dask.distributed import as_completed

        with _client(scheduler, workers) as client:
            futures = [client.submit(compute_and_store, t, str(store.root), key=f"task-{t.key}",
                                     retries=retries, pure=False) for t in todo]
            for fut in as_completed(futures):
                status[fut.result()] = "stored"
                bar.update()
        return status
    finally:
        bar.close()
