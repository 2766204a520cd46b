"""Rates over independent runs, and their storage as an xarray Dataset / netCDF.

:class:`RunSet` is what both engines produce for one (system, ensemble, method):
the ``Delta KE(t)`` curve of every run, its fitted rate and window end ``fit_T``,
and attributes (system, method ``"model"``/``"direct"``, parameters as
``param_<name>``, seed, members, conventions, package version, wall time; the
direct simulation adds ``m``). The same keys come out of either method, so
datasets can be concatenated or compared variable by variable.
"""

from __future__ import annotations

import json
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field

import numpy as np

from .observables import delta_ke, mean_bar_energy
from .rates import RateFit, fit_rate
from .samples import Samples


@dataclass
class RunSet:
    """``Delta KE`` curves of ``runs`` runs on a common time grid (NaN past a run's end)."""

    t: np.ndarray
    delta_ke: np.ndarray  # (runs, n_t)
    delta_ke_se: np.ndarray  # (runs, n_t)
    mean_Eb: np.ndarray  # (runs, n_t)
    fits: list[RateFit]
    attrs: dict[str, object] = field(default_factory=dict)
    threshold: float = 1.0

    @classmethod
    def from_samples(cls, runs: Sequence[Samples], attrs: Mapping[str, object] | None = None,
                     threshold: float = 1.0, t_start: float = 0.0) -> RunSet:
        """One :class:`Samples` per run (all on the same time grid)."""
        t = np.asarray(runs[0].t, dtype=float)
        curves, ses, ebs, fits = [], [], [], []
        for s in runs:
            if len(s.t) != len(t) or not np.allclose(s.t, t):
                raise ValueError("every run must be sampled on the same times")
            dk = delta_ke(s)
            curves.append(dk.value)
            ses.append(dk.se)
            ebs.append(mean_bar_energy(s)[0])
            fits.append(fit_rate(t, dk.value, threshold, t_start))
        return cls(t, np.array(curves), np.array(ses), np.array(ebs), fits, dict(attrs or {}),
                   threshold)

    # ------------------------------------------------------------------ summaries
    @property
    def rates(self) -> np.ndarray:
        return np.array([f.rate for f in self.fits])

    @property
    def fit_T(self) -> np.ndarray:
        return np.array([f.T for f in self.fits])

    @property
    def reached(self) -> np.ndarray:
        return np.array([f.reached for f in self.fits])

    @property
    def rate_mean(self) -> float:
        r = self.rates
        return float(np.nanmean(r)) if np.isfinite(r).any() else float("nan")

    @property
    def rate_std(self) -> float:
        r = self.rates[np.isfinite(self.rates)]
        return float(r.std(ddof=1)) if len(r) > 1 else float("nan")

    def summary(self) -> dict[str, object]:
        """A JSON-ready dictionary: rates per run, mean, std, fit windows, attributes."""
        out: dict[str, object] = {k: _jsonable(v) for k, v in self.attrs.items()}
        out.update(
            rates=[_jsonable(x) for x in self.rates],
            rate_mean=_jsonable(self.rate_mean),
            rate_std=_jsonable(self.rate_std),
            fit_T=[_jsonable(x) for x in self.fit_T],
            fit_reached=[bool(x) for x in self.reached],
            fit_threshold=self.threshold,
        )
        return out

    # ------------------------------------------------------------------ storage
    def to_dataset(self):
        """An :class:`xarray.Dataset` with dims ``run`` and ``t``."""
        import xarray as xr

        runs = np.arange(len(self.fits))
        attrs = {k: _attr(v) for k, v in self.attrs.items()}
        attrs.update(rate_mean=self.rate_mean, rate_std=self.rate_std,
                     fit_threshold=float(self.threshold))
        return xr.Dataset(
            {
                "delta_ke": (("run", "t"), self.delta_ke,
                             {"long_name": "<v**2/2> - <E_p>/d"}),
                "delta_ke_se": (("run", "t"), self.delta_ke_se,
                                {"long_name": "standard error of delta_ke"}),
                "mean_Eb": (("run", "t"), self.mean_Eb, {"long_name": "<E_b>"}),
                "rate": (("run",), self.rates, {"units": "1 / time unit"}),
                "rate_slope_se": (("run",), np.array([f.slope_se for f in self.fits])),
                "fit_T": (("run",), self.fit_T),
                "fit_reached": (("run",), self.reached.astype(np.int8)),
            },
            coords={"run": runs, "t": self.t},
            attrs=attrs,
        )

    def to_netcdf(self, path: str) -> None:
        self.to_dataset().to_netcdf(path, engine="h5netcdf")


def _attr(value: object) -> object:
    """netCDF attributes are numbers, strings or 1-d arrays."""
    if isinstance(value, bool):
        return int(value)
    if value is None:
        return ""
    if isinstance(value, (int, float, str, np.integer, np.floating)):
        return value
    if isinstance(value, (list, tuple, np.ndarray)):
        arr = np.asarray(value)
        return arr if arr.dtype.kind in "iuf" else json.dumps(_jsonable(value))
    if isinstance(value, Mapping):
        return json.dumps({k: _jsonable(v) for k, v in value.items()})
    return str(value)


def _jsonable(value: object) -> object:
    if isinstance(value, (np.floating, float)):
        v = float(value)
        return v if np.isfinite(v) else None
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.ndarray):
        return [_jsonable(x) for x in value.tolist()]
    if isinstance(value, (list, tuple)):
        return [_jsonable(x) for x in value]
    if isinstance(value, Mapping):
        return {k: _jsonable(v) for k, v in value.items()}
    return value


def param_attrs(params: Mapping[str, float]) -> dict[str, float]:
    """``{"param_k": 81.0, ...}``: parameters as flat attributes."""
    return {f"param_{k}": float(v) for k, v in params.items()}
