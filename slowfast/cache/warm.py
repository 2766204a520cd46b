"""Compile every kernel a system needs, ahead of use (``slowfast cache warm``).

Why: the first command on a machine, a fresh CI run, or the workers of a sweep
would each compile the same kernels; warming first does it once, with the
systems spread over processes, so everything later only loads. What a system
needs: its model (laws, derivation, kernel) and, if it has a billiard table, its
direct kernel and the generic one, at the default parameter values.
"""

from __future__ import annotations

import concurrent.futures as cf
import subprocess
import sys
import time
from collections.abc import Sequence


def warm_system(name: str, model: bool = True, direct: bool = True, lanes: bool = False
                ) -> dict[str, float]:
    """Compile (or load) the model and the direct kernel of system ``name`` in this process.

    ``lanes`` also compiles the lanes version of the table's kernel, where it has one
    (off by default: only ``simulate(..., lanes=K)`` uses it). Returns the seconds each
    part took.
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
        from ..direct.engine import initial_states, simulate

        table = system.table(params)
        E = system.total_energy(params)
        state = initial_states(table, 1e-5, E, 0.5, 2, run_generators(0, 1)[0])
        # the table's own kernel, and the generic one (tests and checks run both)
        for kernel in dict.fromkeys((table.kernel or "generic", "generic")):
            t0 = time.perf_counter()
            simulate(table, 1e-5, E, *state, np.array([0.0, 1e-3]), kernel=kernel)
            out[f"direct {kernel}"] = time.perf_counter() - t0
        from ..direct.lanes import DEFAULT_WIDTH, LANE_KERNELS

        if lanes and table.kernel in LANE_KERNELS:
            t0 = time.perf_counter()
            simulate(table, 1e-5, E, *state, np.array([0.0, 1e-3]), lanes=DEFAULT_WIDTH)
            out[f"lanes {table.kernel}"] = time.perf_counter() - t0
    return out


def warm(names: Sequence[str], jobs: int = 1, model: bool = True, direct: bool = True,
         lanes: bool = False) -> dict[str, dict[str, float]]:
    """:func:`warm_system` for every name, ``jobs`` parts at a time in fresh processes.

    With ``jobs > 1`` a system's model and its direct kernels are separate parts, the
    longest first so that the last part to start is a short one: models first, or the
    direct parts first when they include the lanes (a lanes kernel compiles for about
    20 s, a model for 5-10 s). With ``jobs == 1`` everything runs in this process. A
    part that fails to compile is reported as ``{"error": message}``, the others go on.
    """
    if jobs <= 1:
        return {n: warm_system(n, model, direct, lanes) for n in names}
    models = [(n, "model") for n in names if model]
    directs = [(n, "direct") for n in names if direct]
    parts = directs + models if lanes else models + directs

    def one(part: tuple[str, str]) -> tuple[str, dict]:
        name, what = part
        flags = ["--no-direct"] if what == "model" else ["--no-model"] + ["--lanes"] * lanes
        proc = subprocess.run([sys.executable, "-m", "slowfast", "cache", "warm", name,
                               *flags, "--json", "-q"], capture_output=True, text=True)
        if proc.returncode != 0:
            lines = (proc.stderr.strip() or "failed").splitlines()
            return name, {"error": lines[-1]}
        import json

        return name, json.loads(proc.stdout)[name]

    out: dict[str, dict[str, float]] = {n: {} for n in names}
    with cf.ThreadPoolExecutor(max_workers=jobs) as ex:
        for name, timings in ex.map(one, parts):
            out[name].update(timings)
    return out


__all__ = ["warm", "warm_system"]
