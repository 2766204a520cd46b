"""Run a sweep's pending tasks on dask.distributed and store each as it finishes.

Workers compute *and* store (the store is a directory every worker can reach), so a
finished task is on disk even if the client dies a moment later. A worker that dies
mid-task is replaced and the task rerun elsewhere; every task is deterministic (its seed
is in its kwargs), so the rerun writes the same numbers.

Faults end a sweep with one line, and a rerun resumes from the store: a full disk raises
:class:`~.store.StoreError` (not retried); a scheduler that cannot be reached, goes away,
or has had no worker for ``no_worker_timeout`` seconds raises :class:`SchedulerError`;
Ctrl-C raises ``KeyboardInterrupt`` in the client only (local workers ignore SIGINT). A
worker whose numerics differ from the client's stores nothing and ends the sweep.
"""

from __future__ import annotations

import contextlib
import hashlib
import logging
import os
import signal
import socket
import threading
import time
from collections.abc import Iterator

from tqdm.auto import tqdm

from ..errors import SlowfastError
from .provenance import numerics_fingerprint
from .store import Store, StoreError
from .tasks import Task

#: seconds a sweep waits while its scheduler has no worker at all (every worker of an
#: external cluster gone) before it ends with one line, its finished tasks kept
NO_WORKER_TIMEOUT_S = 60.0


class SchedulerError(SlowfastError):
    """The dask scheduler cannot be reached, or was lost during a sweep."""


def compute_and_store(task: Task, root: str, numerics: str | None = None
                      ) -> tuple[str, str | None]:
    """``(key, None)`` once the task is stored, or ``(key, message)`` if storing failed
    or (given the client's ``numerics`` fingerprint) this worker runs other code."""
    if numerics is not None and numerics_fingerprint() != numerics:
        return task.key, (f"a dask worker on {socket.gethostname()} runs other slowfast "
                          f"numerics ({numerics_fingerprint()}) than this client ({numerics}); "
                          "it stored nothing: install the same slowfast and plugins on every "
                          "worker, then rerun to resume")
    store = Store(root, accept_stale=False)  # the client submitted only tasks without a file
    if not store.has(task):  # a rerun after a lost worker may find it done
        try:
            store.put(task, task.run())
        except StoreError as exc:  # returned, not raised: dask would retry a full disk
            return task.key, str(exc)
    return task.key, None


def _distributed_loggers() -> list[logging.Logger]:
    names = ["distributed"] + [n for n in logging.root.manager.loggerDict
                               if n.startswith("distributed.")]
    return [logging.getLogger(n) for n in names]


def _silence_worker_logs() -> None:
    """Run on each worker of an interrupted sweep: it logs nothing more (it is closing)."""
    for lg in _distributed_loggers():
        lg.setLevel(logging.CRITICAL + 1)


@contextlib.contextmanager
def _quiet_distributed() -> Iterator[None]:
    """Silence distributed's loggers while a client whose scheduler is gone closes (its
    reconnect loop logs ERROR tracebacks; the user gets one :class:`SchedulerError`)."""
    levels = {lg: lg.level for lg in _distributed_loggers()}
    for lg in levels:
        lg.setLevel(logging.CRITICAL + 1)
    try:
        yield
    finally:
        for lg, level in levels.items():
            lg.setLevel(level)


@contextlib.contextmanager
def _no_noise() -> Iterator[None]:
    """Drops the client's "Couldn't gather N keys, rescheduling" warnings (the tasks run
    again elsewhere) and the loop's traceback when an interrupt lands in distributed's
    ``sync`` before its future exists (``cancel`` raises ``NameError``; one line says it)."""

    def cancel_race(record: logging.LogRecord) -> bool:
        exc = record.exc_info[1] if record.exc_info else None
        return not (isinstance(exc, NameError) and "'future'" in str(exc))

    filters = {"distributed.client": lambda r: not str(r.msg).startswith("Couldn't gather"),
               "tornado.application": cancel_race}
    for name, keep in filters.items():
        logging.getLogger(name).addFilter(keep)
    try:
        yield
    finally:
        for name, keep in filters.items():
            logging.getLogger(name).removeFilter(keep)


@contextlib.contextmanager
def _sigint_ignored() -> Iterator[None]:
    """Start child processes with SIGINT ignored (the disposition survives exec), so a
    Ctrl-C does not make each local worker print a KeyboardInterrupt traceback."""
    if threading.current_thread() is not threading.main_thread():
        yield  # signal handlers can only be changed from the main thread
        return
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        yield
    finally:
        signal.signal(signal.SIGINT, previous)


@contextlib.contextmanager
def _client(scheduler: str | None, workers: int, connect_timeout: float) -> Iterator:
    from dask.distributed import Client
    from distributed.comm.addressing import parse_address, parse_host_port

    if scheduler:
        try:
            # a malformed address is refused before a Client exists: a Client that
            # fails to parse it is only collected at exit, printing a traceback then
            scheme, location = parse_address(scheduler)
            if scheme in ("tcp", "tls"):
                parse_host_port(location)
            # not the process's default client: a failed one would stay default, and
            # xarray would then take its netCDF write locks from a scheduler that
            # is not there (even for --local sweeps later in this process)
            client = Client(scheduler, timeout=connect_timeout, set_as_default=False)
        except (OSError, ValueError, TypeError) as exc:
            why = (str(exc) or type(exc).__name__).splitlines()[0]
            raise SchedulerError(f"cannot reach the dask scheduler at {scheduler!r}: "
                                 f"{why}") from None
        try:
            yield client
        finally:
            lost = client.status not in ("running", "newly-created")
            with _quiet_distributed() if lost else contextlib.nullcontext():
                client.close(timeout=connect_timeout)
        return
    cluster = local_cluster(workers)
    client = Client(cluster, set_as_default=False)
    interrupted = False
    try:
        yield client
    except KeyboardInterrupt:
        interrupted = True
        raise
    finally:
        # after Ctrl-C the in-process scheduler logs the results it could not send
        # to the departing client as ERRORs; "interrupted" says it all
        with _quiet_distributed() if interrupted else contextlib.nullcontext():
            if interrupted:
                # a worker still busy when the scheduler closes logs its failed
                # heartbeat as an ERROR traceback; best effort, bounded
                with contextlib.suppress(Exception):
                    client.run(_silence_worker_logs, on_error="ignore", callback_timeout=5)
            client.close()
            cluster.close()


def local_cluster(workers: int, dashboard_address: str | None = None):
    """The local dask cluster a sweep runs on (a ``LocalCluster``, usable with ``with``).

    One task at a time per worker process and one numba thread each, so ``workers``
    processes share the cores without oversubscribing them. Workers ignore SIGINT and
    preload :mod:`slowfast.own_process`.
    """
    from dask.distributed import LocalCluster

    env = {"NUMBA_NUM_THREADS": "1", "OMP_NUM_THREADS": "1"}
    # without a dashboard the scheduler still serves HTTP, by default on port 8787,
    # which a second cluster would warn is taken: a free port instead
    quiet_http = ({} if dashboard_address is not None
                  else {"scheduler_kwargs": {"dashboard": False, "dashboard_address": ":0"}})
    with _sigint_ignored():
        # silence_logs=ERROR: a Ctrl-C closes workers mid-task, and each would log
        # a WARNING about its cancelled task; errors (a killed worker) still show
        return LocalCluster(n_workers=workers, threads_per_worker=1, processes=True,
                            dashboard_address=dashboard_address, env=env,
                            silence_logs=logging.ERROR, preload=["slowfast.own_process"],
                            **quiet_http)


class _NoWorkersError(Exception):
    """No worker for the watch's whole timeout (the argument: the seconds waited)."""


def _n_workers(client) -> int | None:
    """The scheduler's worker count (None if it cannot say: a lost scheduler is
    noticed elsewhere, by the futures)."""
    try:
        return int(client.scheduler_info(n_workers=0).get("n_workers", 0))
    except Exception:  # noqa: BLE001 - a closing client: not this watch's business
        return None


class _WorkerWatch:
    """Called while the client waits; raises :class:`_NoWorkersError` once the scheduler
    has had no worker for ``timeout`` seconds (else the client would wait forever)."""

    def __init__(self, client, timeout: float):
        self.client, self.timeout = client, timeout
        self.seen = self.due = time.monotonic()  # a worker last seen; the next question

    def __call__(self) -> None:
        now = time.monotonic()
        if now < self.due:
            return
        self.due = now + min(1.0, self.timeout / 4)
        if _n_workers(self.client) != 0:
            self.seen = now
        elif now - self.seen >= self.timeout:
            raise _NoWorkersError(now - self.seen)


def _as_completed(futures: list, watch: _WorkerWatch, loop) -> Iterator:
    """The futures as they finish, like ``as_completed``, calling ``watch`` meanwhile."""
    from dask.distributed import as_completed

    pending = as_completed(futures, loop=loop)
    while not pending.is_empty():
        if pending.has_ready():
            yield next(pending)
            continue
        watch()
        time.sleep(0.02)


def _quiet_abandoned_gathers(client) -> None:
    """Keep the client's event loop from logging ``AllExit`` tracebacks at exit.

    A result fetch that times out (:func:`_result`) leaves helper tasks behind that end
    with distributed's ``AllExit`` when the client closes. Left installed: those tasks
    may be collected after the sweep returns.
    """
    aloop = getattr(client.loop, "asyncio_loop", None)
    if aloop is None or getattr(aloop, "_slowfast_quiet_gathers", False):
        return
    previous = aloop.get_exception_handler()

    def handler(loop, context):
        if type(context.get("exception")).__name__ == "AllExit":
            return
        if previous is not None:
            previous(loop, context)
        else:
            loop.default_exception_handler(context)

    aloop.set_exception_handler(handler)
    aloop._slowfast_quiet_gathers = True


def _result(fut, watch: _WorkerWatch):
    """``fut.result()``, calling ``watch`` meanwhile: a finished task whose worker died
    before its result was fetched is computed again, which needs a worker."""
    while True:
        try:
            return fut.result(timeout=0.5)
        except TimeoutError:
            watch()


def run_sweep(tasks: list[Task], store: Store | str | os.PathLike, *, scheduler: str | None = None,
              workers: int = 2, progress: bool = True, retries: int = 3, local: bool = False,
              connect_timeout: float = 10.0, no_worker_timeout: float = NO_WORKER_TIMEOUT_S,
              accept_stale: bool | None = None) -> dict[str, str]:
    """Compute every task not yet in ``store``; return ``{key: "stored"|"cached"|"stale"}``
    ("stale": a file from other code or defaults, kept because of ``accept_stale``; see
    :class:`~.store.Store`, which ``accept_stale`` is handed to when ``store`` is a path).

    ``local=True`` runs in this process without dask (same results). Raises
    :class:`StoreError` if a task cannot be written (or the store is read-only and a task
    is missing) and :class:`SchedulerError` if the scheduler cannot be reached within
    ``connect_timeout`` seconds, is lost, or has had no worker for ``no_worker_timeout``
    seconds; finished tasks stay stored either way, so rerunning resumes.
    """
    store = store if isinstance(store, Store) else Store(store, accept_stale=accept_stale)
    store.clean_partial()
    unique = list({t.key: t for t in tasks}.values())
    todo = store.pending(unique)
    waiting = {t.key for t in todo}
    status = {t.key: "stale" if t.key in store.stale else "cached"
              for t in unique if t.key not in waiting}
    if todo:
        store.require_writable(len(todo), len(unique))
    bar = tqdm(total=len(unique), initial=len(status), desc="sweep", unit="task",
               disable=not progress)

    def done(key: str, error: str | None) -> None:
        if error:
            raise StoreError(error)
        status[key] = "stored"
        bar.update()

    def ended(what: str, rerun: str) -> SchedulerError:
        finished = sum(v == "stored" for v in status.values())
        return SchedulerError(f"{what}; {finished} of {len(todo)} tasks finished and are kept "
                              f"in {store.root}: rerun {rerun} to resume")

    try:
        if local or not todo:
            for t in todo:
                done(*compute_and_store(t, str(store.root)))
            return status
        from dask.distributed import CancelledError
        from distributed.comm.core import CommClosedError

        # the store in the key: equal keys from two sweeps on one scheduler would be one
        # computation, stored in whichever directory was submitted first
        sweep = hashlib.sha256(str(store.root).encode()).hexdigest()[:12]
        numerics = numerics_fingerprint()
        # the filters outermost: the loop's callbacks run until the client has closed
        with _no_noise(), _client(scheduler, workers, connect_timeout) as client:
            futures = [client.submit(compute_and_store, t, str(store.root), numerics,
                                     key=f"task-{sweep}-{t.key}", retries=retries,
                                     pure=False) for t in todo]
            try:
                watch = _WorkerWatch(client, no_worker_timeout)
                _quiet_abandoned_gathers(client)
                for fut in _as_completed(futures, watch, client.loop):
                    done(*_result(fut, watch))
            except _NoWorkersError:
                raise ended(f"the dask scheduler {scheduler or '(local cluster)'} has had no "
                            f"worker for {no_worker_timeout:g} s", "once it has workers") from None
            except (CancelledError, OSError) as exc:
                # the client notices a dead scheduler a moment after a result fetch
                # fails, so a closed comm counts as lost even while it says "running"
                lost = (isinstance(exc, CommClosedError)
                        or client.status not in ("running", "newly-created"))
                if not lost:
                    raise  # a task's own error
                raise ended(f"lost the dask scheduler {scheduler or '(local cluster)'} mid-sweep",
                            "(with a running scheduler)") from None
        return status
    finally:
        bar.close()
