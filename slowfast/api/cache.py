"""``warm_cache``: compile every kernel a system needs, ahead of use (``slowfast cache warm``).

Warming compiles once, spread over processes, what every later process (a sweep's
workers, a fresh CI run) would otherwise compile again: a system's model and, if it has
a billiard table, its direct kernel and the generic one, at the default parameters. It
sits in the API, not in :mod:`slowfast.cache`, because it runs every engine.

.. code-block:: python

    import slowfast

    slowfast.warm_cache(["rob", "stadium"], jobs=2)   # {"rob": {"model": 4.1, ...}, ...}
"""

from __future__ import annotations

import json
import queue
import subprocess
import sys
import tempfile
import threading
import time
from collections.abc import Sequence


def warm_system(name: str, model: bool = True, direct: bool = True, lanes: bool = False
                ) -> dict[str, float]:
    """Compile (or load) the model and the direct kernel of system ``name`` in this process.

    ``lanes`` also compiles the lanes version of the table's kernel, where it has one, at
    width :data:`~slowfast.direct.lanes.DEFAULT_WIDTH`. Returns the seconds each part took.
    """
    import numpy as np

    from ..plugins import load

    system = load().get(name)
    params = system.resolve({})
    out: dict[str, float] = {}
    if model:
        from ..model import compile_model

        t0 = time.perf_counter()
        compile_model(system, params)
        out["model"] = time.perf_counter() - t0
    if direct and system.table is not None:
        from ..analysis.ensembles import run_generators
        from ..direct.engine import initial_states, simulate, system_table

        table = system_table(system, params)
        E = system.total_energy(params)
        state = initial_states(table, 1e-5, E, 0.5, 2, run_generators(0, 1)[0])
        # the table's own kernel, and the generic one (tests and checks run both)
        for kernel in dict.fromkeys((table.kernel or "generic", "generic")):
            t0 = time.perf_counter()
            simulate(table, 1e-5, E, *state, np.array([0.0, 1e-3]), kernel=kernel)
            out[f"direct {kernel}"] = time.perf_counter() - t0
        from ..direct.kernels import with_lanes
        from ..direct.lanes import DEFAULT_WIDTH

        if lanes and table.kernel in with_lanes():
            t0 = time.perf_counter()
            simulate(table, 1e-5, E, *state, np.array([0.0, 1e-3]), lanes=DEFAULT_WIDTH)
            out[f"lanes {table.kernel}"] = time.perf_counter() - t0
    return out


def warm_cache(systems: Sequence[str] | None = None, *, jobs: int = 1, model: bool = True,
         direct: bool = True, lanes: bool = False) -> dict[str, dict[str, float]]:
    """Compile (or load) the models and direct kernels of ``systems`` (default: every
    installed system), ``jobs`` parts at a time (:func:`warm_parts`); ``model=False`` or
    ``direct=False`` skips those, ``lanes`` adds the lanes versions of the direct kernels.

    Returns ``{system: {part: seconds}}``, with ``{"error": message}`` for a part that
    failed to compile (the others still run). Unknown names and ``jobs < 1`` raise
    :class:`~slowfast.errors.ParameterError` before anything starts.
    """
    from .. import arguments as A  # noqa: N812
    from ..errors import ParameterError
    from .systems import registry

    jobs = A.integer("jobs", jobs)
    known = sorted(registry().systems)
    names = list(systems) if systems else known
    unknown = [n for n in names if n not in known]
    if unknown:
        raise ParameterError(f"unknown system(s) {unknown}; installed: {', '.join(known)}")
    return warm_parts(names, jobs, model, direct, lanes)


def warm_parts(names: Sequence[str], jobs: int = 1, model: bool = True, direct: bool = True,
               lanes: bool = False) -> dict[str, dict[str, float]]:
    """:func:`warm_system` for every name, ``jobs`` parts at a time in fresh processes.

    With ``jobs > 1`` a system's model and its direct kernels are separate parts, served
    from one queue to ``jobs`` long-lived worker processes, the longest parts first (the
    models, or the direct parts when they include the lanes). With ``jobs == 1``
    everything runs in this process. A part that fails to compile is reported as
    ``{"error": message}``, the others go on.
    """
    if jobs <= 1:
        return {n: warm_system(n, model, direct, lanes) for n in names}
    models = [(n, "model") for n in names if model]
    directs = [(n, "direct") for n in names if direct]
    parts = directs + models if lanes else models + directs
    todo: queue.SimpleQueue = queue.SimpleQueue()
    for part in parts:
        todo.put(part)
    out: dict[str, dict[str, float]] = {n: {} for n in names}
    lock = threading.Lock()

    def serve() -> None:
        proc = None
        try:
            while True:
                try:
                    name, what = todo.get_nowait()
                except queue.Empty:
                    return
                if proc is None:
                    proc = _Worker()
                timings = proc.warm(name, what, lanes)
                if "error" in timings and not proc.alive():
                    proc = None  # it died with that part: the next part gets a fresh one
                with lock:
                    out[name].update(timings)
        finally:
            if proc is not None:
                proc.close()

    threads = [threading.Thread(target=serve) for _ in range(min(jobs, len(parts)))]
    for t in threads:
        t.start()
    for t in threads:
        t.join()
    return out


class _Worker:
    """A ``python -m slowfast.api.cache`` process: one JSON line in per part, one out."""

    def __init__(self) -> None:
        # the process's stderr, for the last line if it dies (closed by close())
        self.err = tempfile.TemporaryFile(mode="w+")  # noqa: SIM115
        self.proc = subprocess.Popen([sys.executable, "-m", "slowfast.api.cache"],
                                     stdin=subprocess.PIPE, stdout=subprocess.PIPE,
                                     stderr=self.err, text=True, bufsize=1)

    def alive(self) -> bool:
        return self.proc.poll() is None

    def warm(self, name: str, what: str, lanes: bool) -> dict:
        try:
            self.proc.stdin.write(json.dumps([name, what, lanes]) + "\n")
            self.proc.stdin.flush()
            line = self.proc.stdout.readline()
        except OSError:
            line = ""
        if line:
            return json.loads(line)
        self.proc.wait()
        self.err.seek(0)
        lines = self.err.read().strip().splitlines()
        return {"error": lines[-1] if lines else f"exit status {self.proc.returncode}"}

    def close(self) -> None:
        if self.alive():
            self.proc.stdin.close()
            self.proc.wait()
        self.err.close()


def _serve() -> None:
    """The worker's loop: warm the part on each stdin line, answer with its timings."""
    from ..cache import notice

    notice.ENABLED = False
    answers, sys.stdout = sys.stdout, sys.stderr  # nothing else may write on the answers
    for line in sys.stdin:
        name, what, lanes = json.loads(line)
        try:
            timings = warm_system(name, model=what == "model", direct=what == "direct",
                                  lanes=lanes)
        except Exception as exc:  # noqa: BLE001 - reported as that part's error
            timings = {"error": f"{type(exc).__name__}: {exc}".splitlines()[0]}
        answers.write(json.dumps(timings) + "\n")
        answers.flush()


if __name__ == "__main__":
    from .. import own_process

    own_process.configure()
    _serve()


__all__ = ["warm_cache", "warm_parts", "warm_system"]
