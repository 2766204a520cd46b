"""The Python API: the same calls the ``slowfast`` command makes, for notebooks and scripts.

.. code-block:: python

    import slowfast

    rob = slowfast.system("rob", k=81)            # an installed system, parameters checked
    print(slowfast.derive(rob))                    # invariants, forces, y_f, switching laws
    model = slowfast.model_runs(rob, ensemble=0.9, members=200, runs=2, t_max=12)
    direct = slowfast.direct_runs(rob, m=1e-4, ensemble=0.9, members=200, runs=2, t_max=12)
    model.rate, direct.rate                        # per unit time, mean over runs
    ax = model.plot(); direct.plot(ax=ax)          # |Delta KE|(t) of both

Both runners return a :class:`~slowfast.analysis.results.RunSet` (``.to_dataset()``,
``.to_netcdf()``; :func:`open_results` reads it back); :func:`compare` runs every mass and
ensemble as one sweep, :func:`reproduce` every declared experiment, :func:`scan` one
convention or parameter at a time; :func:`stress` fuzzes the direct simulation and
:func:`warm_cache` compiles ahead of use. Each ``slowfast`` command is one of these, and
each is re-exported at the top level, imported on first use.
"""

from typing import Any

from .cache import warm_cache
from .cluster import Cluster, check_scheduler, sweep_cluster
from .compare import Comparison, compare
from .derive import Derived, derive
from .reproduce import Reproduction, reproduce
from .runs import direct_runs, drive_runs, drive_theory, model_runs
from .scan import Scan, scan
from .stress import Replay, replay_reproducer, stress
from .systems import BoundSystem, registry, system, systems

__all__ = ["BoundSystem", "Cluster", "Comparison", "Derived", "DriveSet", "Replay", "Reproduction",
           "RunSet", "Scan", "check_scheduler", "compare", "derive", "direct_runs", "drive_runs",
           "drive_theory", "model_runs", "open_results", "registry", "replay_reproducer",
           "reproduce", "scan", "stress", "sweep_cluster", "system", "systems", "warm_cache"]


def __getattr__(name: str) -> Any:
    # slowfast.analysis imports the numba-compiled parts on import: only when needed
    if name in ("RunSet", "DriveSet", "open_results"):
        from ..analysis import results

        return getattr(results, name)
    raise AttributeError(f"module 'slowfast.api' has no attribute {name!r}")
