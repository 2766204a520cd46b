"""Where a sweep runs: in this process, on a fresh local dask cluster, or on a scheduler.

:func:`sweep_cluster` settles that before any work starts, so a mistyped or
unreachable ``scheduler`` costs ``connect_timeout`` seconds and one line naming the
address (:class:`~slowfast.errors.ParameterError`), not a hang and a traceback; and it
reports the dask dashboard's address for an existing scheduler and, when asked, for the
local cluster. :func:`slowfast.sweeps.run_sweep` then runs the tasks on the address it
yields (``None``: its own local cluster, or this process with ``local``).
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
from collections.abc import Iterator
from dataclasses import dataclass

from ..errors import ParameterError
from . import _args as A  # noqa: N812

log = logging.getLogger("slowfast.api")


@dataclass(frozen=True)
class Cluster:
    """What :func:`sweep_cluster` found: the scheduler to use and its dashboard."""

    scheduler: str | None  # None: run_sweep's own local cluster, or no dask at all
    dashboard: str | None = None


def check_scheduler(address: str, connect_timeout: float = 10.0) -> str | None:
    """Connect to the dask scheduler at ``address`` once; return its dashboard link.

    A malformed address or no answer within ``connect_timeout`` seconds raises
    :class:`~slowfast.errors.ParameterError` naming the address.
    """
    timeout = A.positive("connect_timeout", connect_timeout)
    from dask.distributed import Client
    from distributed.comm.addressing import parse_address, parse_host_port

    try:
        # parsed before a Client exists: a Client that fails to parse an address is
        # only collected at exit, and prints a traceback then
        scheme, location = parse_address(address)
        if scheme in ("tcp", "tls"):
            parse_host_port(location)
    except (ValueError, TypeError) as exc:  # "missing port number in ..."
        raise ParameterError(f"{A.arg('scheduler')} {address!r} is not a dask scheduler "
                             f"address ({exc}); expected tcp://HOST:PORT") from None
    try:
        # never the process's default client: a failed one would stay default, and
        # xarray would take its netCDF locks from it (see slowfast.sweeps.runner)
        with Client(address, timeout=timeout, set_as_default=False) as client:
            return _link(client)
    except (OSError, TimeoutError) as exc:
        raise ParameterError(f"{A.arg('scheduler')} {address}: no dask scheduler answered "
                             f"within {timeout:g} s ({A.arg('connect_timeout')}): "
                             f"{type(exc).__name__}") from None


@contextlib.contextmanager
def sweep_cluster(scheduler: str | None = None, *, workers: int = 2, local: bool = False,
                  dashboard: bool = False, connect_timeout: float = 10.0) -> Iterator[Cluster]:
    """Settle where a sweep runs (see the module docstring); the dashboard link is logged
    (``slowfast`` prints it) and returned."""
    A.integer("workers", workers)
    A.positive("connect_timeout", connect_timeout)
    if local:
        if scheduler:
            raise ParameterError(f"{A.arg('local')} runs in this process: it cannot be "
                                 f"combined with {A.arg('scheduler')}")
        yield Cluster(None)
        return
    if scheduler:
        link = check_scheduler(scheduler, connect_timeout)
        if link:
            log.info("dask dashboard of %s: %s", scheduler, link)
        yield Cluster(scheduler, link)
        return
    if not dashboard:
        yield Cluster(None)  # run_sweep starts (and stops) its own local cluster
        return
    from ..sweeps.runner import local_cluster

    # run_sweep's own kind of cluster, with a dashboard on a free port; run_sweep then
    # connects to it by address
    with local_cluster(workers, dashboard_address=":0") as cluster:
        link = cluster.dashboard_link
        log.info("dask dashboard of the local cluster: %s", link)
        if importlib.util.find_spec("bokeh") is None:
            log.info("the dashboard's pages need bokeh: pip install 'slowfast[dashboard]'")
        yield Cluster(cluster.scheduler_address, link)


def _link(client) -> str | None:
    """The scheduler's dashboard address, or None where it serves none."""
    if "dashboard" not in client.scheduler_info().get("services", {}):
        return None
    return client.dashboard_link
