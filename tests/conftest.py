import collections
import os

# More test processes than cores, each with numba's OpenMP threads: idle threads that spin
# (libgomp's default wait) take the cores the other processes need (a run-heavy slice of
# the suite: 8 % less CPU with passive waiting, 2026-12-25). Results do not depend on it.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

import pytest
from hypothesis import settings

from slowfast import own_process
from slowfast.plugins import load
from slowfast.symbolic.derive import Derivation

# each test process imports and compiles what a command does, many times over: collect
# as a command's own process does (its final collection kept: pytest's teardown runs then)
own_process.collect_less(at_exit=False)

# CI must not fail on a counterexample first found on that run: the default profile
# replays the same examples every time; HYPOTHESIS_PROFILE=explore searches afresh.
settings.register_profile("default", derandomize=True)
settings.register_profile("explore", derandomize=False, max_examples=2000)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "default"))


def pytest_xdist_auto_num_workers(config):
    """``-n auto``: one worker more than the cores (unless PYTEST_XDIST_AUTO_NUM_WORKERS
    says otherwise). Some tests wait on dask clusters, timeouts and sleeping tasks; the
    spare worker keeps the cores busy meanwhile (``.ci/run`` on 2 cores: 9:29 with 3
    workers, 10:08 with 2, back to back, 2026-12-25)."""
    if os.environ.get("PYTEST_XDIST_AUTO_NUM_WORKERS"):
        return None
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    return (cores or 1) + 1


@pytest.hookimpl(tryfirst=True)
def pytest_configure(config):
    """Under pytest-xdist, compile every installed system's kernels once before the workers
    start (as many processes as there are workers), so workers load them from the compile
    cache instead of compiling the same kernels side by side.

    Not for the fast tier (``-m "not slow"``): there few test files share a kernel, and
    warming first made a cold run slower (170 s against 158 s on 2 cores, 2026-12-22).
    """
    if hasattr(config, "workerinput") or os.environ.get("SLOWFAST_CACHE", "1") == "0":
        return
    workers = getattr(config.option, "numprocesses", None)
    if workers in (None, 0) or config.option.collectonly:
        return
    if "not slow" in (config.option.markexpr or ""):
        return
    from slowfast.api.cache import warm_cache as warm

    jobs = int(workers) if str(workers).isdigit() else os.cpu_count()
    # the lanes too (their tests are slow): else every worker compiles them
    warm(sorted(load().systems), jobs=max(1, min(jobs or 1, 4)), lanes=True)


def pytest_collection_modifyitems(config, items):
    """Test files with slow tests first, then the others by their number of tests, most
    first (with ``--no-loadscope-reorder``, the order the workers take files in): the long
    files start early and the many short ones fill the end, instead of a long file
    starting last while the other workers idle (the 913 tests of one file once ran alone
    for the suite's last 13 s)."""
    slow = {item.path for item in items if item.get_closest_marker("slow")}
    count = collections.Counter(item.path for item in items)
    first = {}
    for i, item in enumerate(items):
        first.setdefault(item.path, i)
    items.sort(key=lambda item: (item.path not in slow,
                                 0 if item.path in slow else -count[item.path],
                                 first[item.path]))


@pytest.fixture(scope="session")
def registry():
    return load()


@pytest.fixture(scope="session")
def derivations(registry):
    """One symbolic derivation per built-in system (they do not depend on parameter values)."""
    return {name: Derivation(registry.get(name)) for name in ("rob", "stadium", "mushroom")}
