"""Where a sweep runs: in this process, on a fresh local dask cluster, or on a scheduler.

:func:`sweep_cluster` settles that before any work starts, so a mistyped or
unreachable ``scheduler`` costs at most ``connect_timeout`` seconds and one line naming
the address (:class:`~slowfast.errors.ParameterError`), not a hang. An address dask
cannot use here is refused at once (:func:`address_problem`), and so is a server that
is not a dask scheduler. It also reports the dashboard's address.
:func:`slowfast.sweeps.run_sweep` then runs the tasks on the address it yields
(``None``: its own local cluster, or this process with ``local``).
"""

from __future__ import annotations

import contextlib
import importlib.util
import logging
import os
import socket
import tempfile
import threading
from collections.abc import Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import arguments as A  # noqa: N812
from ..errors import ParameterError

log = logging.getLogger("slowfast.api")


@dataclass(frozen=True)
class Cluster:
    """What :func:`sweep_cluster` found: the scheduler to use and its dashboard."""

    scheduler: str | None  # None: run_sweep's own local cluster, or no dask at all
    dashboard: str | None = None


#: Why each address scheme other than these cannot be used for ``scheduler`` here.
SCHEMES = ("tcp", "tls", "ws", "wss")
_REFUSED = {
    "inproc": "inproc:// addresses are those of a cluster inside one Python process, "
              "and no such cluster runs in this one",
    **dict.fromkeys(("ucx", "ucxx"), "dask's UCX transport is not usable in this installation"),
    **dict.fromkeys(("http", "https"), "that is a web address (a dashboard's?), not a dask "
                                       "scheduler's")}


def address_problem(address: str) -> str | None:
    """Why ``address`` cannot name a dask scheduler here, or None; a check of its form only
    (no import of dask): a supported scheme (``tcp://`` if none), a host and a port, or
    the ``inproc://`` address of a cluster in this process."""
    text = address.strip()
    if not text:
        return "the address is empty (leave it out for a local cluster)"
    scheme, sep, location = text.partition("://")
    scheme, location = (scheme.lower(), location) if sep else ("tcp", text)
    if scheme == "inproc":  # inproc://HOST/PID/N: a cluster of this very process
        parts = location.split("/")
        if len(parts) == 3 and parts[1] == str(os.getpid()):
            return None
    if scheme not in SCHEMES:
        why = _REFUSED.get(scheme, f"unknown scheme {scheme}://")
        return f"{why}; expected tcp://HOST:PORT (dask's default port is 8786)"
    host, colon, port = location.rpartition(":")
    if not colon or not port.isdigit() or not 0 < int(port) < 65536:
        return "expected tcp://HOST:PORT with a port in 1..65535"
    if host.startswith("[") != host.endswith("]") or "/" in host:
        return "expected tcp://HOST:PORT (an IPv6 host in brackets: tcp://[::1]:8786)"
    return None


def _connection_args(address: str) -> dict[str, Any]:
    """dask's connection arguments for ``address`` (TLS from dask's configuration)."""
    from distributed.security import Security

    args = Security().get_connection_args("client")
    scheme = address.strip().partition("://")[0].lower()
    if scheme in ("tls", "wss") and args.get("ssl_context") is None:
        raise ParameterError(
            f"{A.arg('scheduler')} {address!r} is not usable: {scheme}:// needs dask's TLS "
            "configuration (distributed.comm.tls.ca-file, .client.cert, .client.key), and "
            "none is set")
    return args


def _identify(address: str, timeout: float, connection_args: dict[str, Any]) -> object:
    """The server's answer to dask's ``identity`` request, within ``timeout`` seconds
    (dask's own handshake has no time limit), on an event loop of its own in a thread
    (the caller may be inside a running loop)."""
    import asyncio

    from distributed.comm import connect

    async def ask():
        comm = await connect(address, timeout=timeout, **connection_args)
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    box: dict[str, object] = {}

    def run() -> None:
        try:
            box["reply"] = asyncio.run(asyncio.wait_for(ask(), timeout))
        except BaseException as exc:  # noqa: BLE001 - handed to the caller
            box["error"] = exc

    probe = threading.Thread(target=run, name="slowfast-scheduler-probe", daemon=True)
    probe.start()
    probe.join(timeout + 2.0)
    if probe.is_alive():
        raise TimeoutError
    if "error" in box:
        raise box["error"]  # type: ignore[misc]
    return box["reply"]


def _accepts(address: str) -> bool:
    """Whether a plain TCP connection to ``address`` succeeds (a port that answers)."""
    location = address.strip().partition("://")[2] or address.strip()
    host, _, port = location.rpartition(":")
    try:
        with socket.create_connection((host.strip("[]") or "127.0.0.1", int(port)), timeout=1):
            return True
    except (OSError, ValueError):
        return False


def check_scheduler(address: str, connect_timeout: float = 10.0) -> str | None:
    """Connect to the dask scheduler at ``address`` once; return its dashboard link.

    A malformed or unsupported address, or no dask scheduler's answer within
    ``connect_timeout`` seconds, raises :class:`~slowfast.errors.ParameterError`
    naming the address.
    """
    timeout = A.positive("connect_timeout", connect_timeout)
    why = address_problem(address)
    if why:
        raise ParameterError(f"{A.arg('scheduler')} {address!r} is not a dask scheduler "
                             f"address: {why}")
    from dask.distributed import Client

    def refused(what: str) -> ParameterError:
        return ParameterError(f"{A.arg('scheduler')} {address}: {what}")

    def silent(what: str, exc: BaseException) -> ParameterError:
        return refused(f"{what} within {timeout:g} s ({A.arg('connect_timeout')}): "
                       f"{type(exc).__name__}")

    args = _connection_args(address)
    try:
        reply = _identify(address, timeout, args)
    except (OSError, TimeoutError) as exc:  # asyncio's timeout is TimeoutError since 3.11
        raise silent("accepts connections but gave no dask scheduler's answer"
                     if _accepts(address) else "no dask scheduler answered", exc) from None
    except Exception as exc:  # noqa: BLE001 - garbage from something that is not dask
        raise refused(f"the server there is not a dask scheduler ({type(exc).__name__})") from None
    kind = reply.get("type") if isinstance(reply, dict) else None
    if kind != "Scheduler":
        raise refused("the server there is not a dask scheduler (it says it is "
                      f"{kind or 'nothing dask knows'})")
    try:
        # never the process's default client: a failed one would stay default, and
        # xarray would take its netCDF locks from it (see slowfast.sweeps.runner)
        with Client(address, timeout=timeout, set_as_default=False) as client:
            services = client.scheduler_info().get("services", {})
            return client.dashboard_link if "dashboard" in services else None
    except (OSError, TimeoutError) as exc:
        raise silent("no dask scheduler answered", exc) from None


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
        if dashboard:  # a dashboard needs a cluster, and --local starts none
            raise ParameterError(f"{A.arg('dashboard')} shows a dask cluster's dashboard; "
                                 f"{A.arg('local')} runs in this process without one: "
                                 "give one of them")
        yield Cluster(None)
    elif scheduler:
        link = check_scheduler(scheduler, connect_timeout)
        if link:
            # served by the scheduler, so bokeh must be in the scheduler's environment
            log.info("dask dashboard of %s: %s (its pages need bokeh where the scheduler "
                     "runs)", scheduler, link)
        yield Cluster(scheduler, link)
    elif not dashboard:
        yield Cluster(None)  # run_sweep starts (and stops) its own local cluster
    else:
        from ..sweeps.runner import local_cluster

        with local_cluster(workers, dashboard_address=":0") as cluster:
            link = cluster.dashboard_link
            log.info("dask dashboard of the local cluster: %s", link)
            if importlib.util.find_spec("bokeh") is None:
                log.info("the dashboard's pages need bokeh: pip install 'slowfast[dashboard]'")
            yield Cluster(cluster.scheduler_address, link)


def sweep_store(stack: contextlib.ExitStack, store: str | os.PathLike | None,
                out_dir: str | os.PathLike | None = None) -> str | os.PathLike:
    """Where a sweep keeps its runs: ``store``, else ``out_dir/store``, else a temporary
    directory that ``stack`` removes when it closes."""
    if store is None and out_dir is not None:
        return Path(out_dir) / "store"
    if store is None:
        return stack.enter_context(tempfile.TemporaryDirectory(prefix="slowfast-"))
    return store


def default_workers(workers: int | None) -> int:
    """The local cluster's worker processes: ``workers``, by default one per core."""
    return workers if workers is not None else (os.cpu_count() or 1)
