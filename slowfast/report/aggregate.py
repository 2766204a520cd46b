"""Stored per-run datasets -> one :class:`~slowfast.analysis.results.RunSet` per case."""

from __future__ import annotations

from collections.abc import Iterable
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.results import RunSet, fit_runs
from ..analysis.stored import pool_runs

if TYPE_CHECKING:
    import xarray as xr

#: Attributes that differ between the runs of one case.
_PER_RUN = {"run", "wall_time_s", "task_key", "task_kwargs", "max_energy_drift"}


def runset(datasets: Iterable[xr.Dataset], threshold: float = 1.0,
           fit_start: float = 0.0) -> RunSet:
    """Runs of one (system, method, m, ensemble), in run order, with their rate fits.

    ``datasets`` are stored runs, or :class:`~slowfast.report.runs.RunCurves` (which read
    the same way).
    """
    dss, attrs = pool_runs(datasets, _PER_RUN, ("wall_time_s",))
    # runs that stopped early (model `until_fit`) are padded with NaN to the longest
    t = max((d["t"].values for d in dss), key=len)

    def stack(var):
        out = np.full((len(dss), len(t)), np.nan)
        for i, d in enumerate(dss):
            out[i, : d.sizes["t"]] = d[var].values
        return out

    curves, ses, ebs = stack("delta_ke"), stack("delta_ke_se"), stack("mean_Eb")
    fits = fit_runs(t, curves, threshold, fit_start)
    drifts = [d.attrs["max_energy_drift"] for d in dss if "max_energy_drift" in d.attrs]
    if drifts:
        attrs["max_energy_drift"] = float(max(drifts))
    return RunSet(t, curves, ses, ebs, fits, attrs, threshold, fit_start)
