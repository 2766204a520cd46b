"""Results of driven runs: :class:`DriveSet` gathered from one-run datasets, and
:class:`DriveTheory`, the growth rates in closed form.

:class:`DriveSet` itself (its curves, stroboscopic fits, the stopping rule's fit window and
the netCDF round trip) lives in :mod:`slowfast.analysis.growth`, beside
:class:`~slowfast.analysis.results.RunSet` and on the same base; it is re-exported here.
:func:`reduce_log_energy` makes a run's curves from its members' ``ln(E_p/E_p(0))``;
:func:`drive_set` gathers runs into a :class:`DriveSet`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.growth import (
    CURVES,
    RATES,
    DriveSet,
    SlopeFit,
    fit_slope,
    full_ensemble_end,
    mean_estimate_end,
)
from ..analysis.stored import _jsonable, open_as, pool_runs

if TYPE_CHECKING:
    import xarray as xr

# ---------------------------------------------------------------------- reductions
def reduce_log_energy(log_energy: np.ndarray) -> dict[str, np.ndarray]:
    """Ensemble curves of ``ln(E_p/E_p(0))`` (members x times; NaN: not in the average)."""
    from ._reduce import reduce_columns

    x = np.ascontiguousarray(log_energy, dtype=np.float64)
    n_t = x.shape[1]
    out = {k: np.empty(n_t) for k in CURVES}
    count = np.empty(n_t, dtype=np.int64)
    reduce_columns(x, out["mean_log_energy"], out["log_mean_energy"], out["var_log_energy"],
                   out["skew_log_energy"], out["kurt_log_energy"], count)
    out["members_in_average"] = count
    return out


def drive_set(datasets: Iterable[xr.Dataset], fit_start: float = 0.0,
              fit_end: float | None = None) -> DriveSet:
    """One-run datasets (:func:`slowfast.report.runs.drive_model_run`,
    :func:`~slowfast.report.runs.drive_direct_run`) -> a :class:`DriveSet`, in run order."""
    dss, attrs = pool_runs(datasets, {"run", "wall_time_s", "kernel_time_s", "task_key",
                                      "task_kwargs"}, ("wall_time_s", "kernel_time_s"))
    t = dss[0]["t"].values
    for d in dss:
        if d.sizes["t"] != len(t) or not np.allclose(d["t"].values, t):
            raise ValueError("every run must be sampled on the same times")
    curves = {k: np.stack([d[k].values for d in dss]) for k in (*CURVES, "members_in_average")}
    snap_t, snaps = np.zeros(0), np.zeros((0, 0, 0))
    if "snapshot_log_energy" in dss[0]:
        snap_t = dss[0]["snapshot"].values
        snaps = np.stack([d["snapshot_log_energy"].values for d in dss])
    for key in [k for k in attrs if k.startswith("max_")]:
        attrs[key] = float(max(float(d.attrs.get(key, 0.0)) for d in dss))
    return DriveSet(np.asarray(t, dtype=float), curves, snap_t, snaps, attrs, float(fit_start),
                    fit_end, fit_stride=int(dss[0].attrs.get("fit_stride", 1)))


def open_drive_results(path: str | Path) -> DriveSet:
    """A :class:`DriveSet` saved by :meth:`DriveSet.to_netcdf` (``slowfast drive --out``);
    :func:`slowfast.open_results` opens it too."""
    return open_as(path, (DriveSet,), "slowfast driven results")


# ---------------------------------------------------------------------- theory
@dataclass
class DriveTheory:
    """The growth rates where they have a closed form (:func:`slowfast.driven.theory.theory`).

    ``closed_form`` is False for systems with leaky switches (none is computed then).
    ``small_amplitude`` holds the second-order expansion in the motion's amplitude
    (``y = ybar + s (y(t) - ybar)``, ``s = 1`` the given motion).
    """

    log_energy_rate: float
    mean_energy_rate: float
    variance_rate: float
    attrs: dict[str, object] = field(default_factory=dict)
    small_amplitude: dict[str, object] = field(default_factory=dict)
    quadrature_error: float = 0.0
    notes: Sequence[str] = ()

    @property
    def rate(self) -> float:
        return self.log_energy_rate

    @property
    def system(self) -> str:
        return str(self.attrs.get("system", ""))

    label = method = "theory"

    def summary(self) -> dict[str, object]:
        out: dict[str, object] = {k: _jsonable(v) for k, v in self.attrs.items()}
        out["method"] = "theory"
        for key in RATES:  # a closed form has no spread over runs
            out.update({key: _jsonable(getattr(self, key)), f"{key}_sem": None,
                        f"{key}_std": None})
        out.update(quadrature_error=_jsonable(self.quadrature_error),
                   small_amplitude=_jsonable(dict(self.small_amplitude)),
                   notes=list(self.notes))
        return out

    def to_json(self, path: str | Path) -> Path:
        """Write :meth:`summary` to ``path`` atomically (:func:`slowfast.io.write_json`)."""
        from ..io import write_json

        return write_json(path, self.summary(), indent=2)

    def __repr__(self) -> str:
        return (f"<DriveTheory {self.system} {self.attrs.get('motion', '')}: log_energy_rate "
                f"{self.log_energy_rate:.6g}, mean_energy_rate {self.mean_energy_rate:.6g}, "
                f"variance_rate {self.variance_rate:.6g} per unit time>")


__all__ = ["CURVES", "RATES", "DriveSet", "DriveTheory", "SlopeFit", "drive_set", "fit_slope",
           "full_ensemble_end", "mean_estimate_end", "open_drive_results", "reduce_log_energy"]
