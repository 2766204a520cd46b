"""Guards for tests of refused input: no expensive work reached, no case that takes the
machine. Shared by ``test_bad_input.py`` (the generated walk) and ``test_adversarial.py``
(the battery)."""

from __future__ import annotations

import contextlib
import faulthandler
import signal
import sys
from collections.abc import Iterator


class ReachedWork(BaseException):
    """Raised by the guards; a BaseException so that no handler swallows it."""


def _forbid(what: str):
    def guard(*args, **kwargs):
        raise ReachedWork(what)
    return guard


def forbid_work(monkeypatch, *, kernel_runs: bool = False) -> None:
    """Forbid numba compiles, sweeps and dask clusters; with ``kernel_runs`` also every
    kernel entry point (a kernel loaded from the compile cache runs where no signal can
    stop it) and fuzz campaigns."""
    import dask.distributed
    import numba.core.compiler

    import slowfast.sweeps.runner as runner

    # the compile itself: loading compiled code from the persistent cache is cheap
    monkeypatch.setattr(numba.core.compiler, "compile_extra", _forbid("a numba compile"))
    monkeypatch.setattr(runner, "run_sweep", _forbid("a sweep"))
    monkeypatch.setattr(runner, "local_cluster", _forbid("a local dask cluster"))
    monkeypatch.setattr(dask.distributed, "LocalCluster", _forbid("a local dask cluster"))
    if not kernel_runs:
        return
    import slowfast.direct.stress.campaign as campaign
    import slowfast.direct.stress.replay as replay
    import slowfast.report.runs as report_runs

    for module, name in ((report_runs, "model_curves"), (report_runs, "direct_curves"),
                         (report_runs, "drive_model_run"), (report_runs, "drive_direct_run"),
                         (campaign, "run_campaign")):
        monkeypatch.setattr(module, name, _forbid(f"a kernel run ({name})"))
    real_check = replay.member_check
    monkeypatch.setattr(replay, "member_check",
                        lambda kernel: (_forbid("a replay's kernel run"), real_check(kernel)[1]))


@contextlib.contextmanager
def bounded(seconds: float) -> Iterator[None]:
    """A case that missed its check must fail, not take the machine: SIGALRM after
    ``seconds`` and 2 GB more address space."""
    import resource

    def alarm(signum, frame):
        raise ReachedWork(f"{seconds:g} s of work")

    page = resource.getpagesize()
    with open("/proc/self/statm") as fh:
        size = int(fh.read().split()[0]) * page
    soft, hard = resource.getrlimit(resource.RLIMIT_AS)
    limit = size + (2 << 30)
    if hard != resource.RLIM_INFINITY:
        limit = min(limit, hard)
    resource.setrlimit(resource.RLIMIT_AS, (limit, hard))
    previous = signal.signal(signal.SIGALRM, alarm)
    signal.setitimer(signal.ITIMER_REAL, seconds)
    # a compiled kernel never returns to Python, where SIGALRM is handled: end the process
    # (a crashed test) rather than let the suite hang
    faulthandler.dump_traceback_later(seconds + 60, exit=True, file=sys.__stderr__)
    try:
        yield
    finally:
        faulthandler.cancel_dump_traceback_later()
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, previous)
        resource.setrlimit(resource.RLIMIT_AS, (soft, hard))
