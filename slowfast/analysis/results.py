"""Rates over independent runs, and their storage as an xarray Dataset / netCDF.

:class:`RunSet` is what every springy runner returns for one (system, ensemble, method)
(:func:`slowfast.model_runs`, :func:`slowfast.direct_runs`, the sweeps behind ``slowfast
compare``): the ``Delta KE(t)`` curve of every run, its fitted rate and window end
``fit_T``, and provenance attributes. Either method gives the same keys, so results can be
concatenated or compared variable by variable; :meth:`RunSet.to_dataset` and
:func:`open_results` go to and from netCDF without loss, with ``units`` everywhere.
Uncertainties follow :mod:`slowfast.analysis.uncertainty`, the reporting of a rate
:mod:`slowfast.analysis.rates` (:attr:`RunSet.rate_status`, :attr:`RunSet.rate_flag`,
:attr:`RunSet.rate_bound`, :attr:`RunSet.rate_logfit`).
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from .growth import DriveSet
from .observables import delta_ke, mean_bar_energy
from .rates import RATE_RULE, LogFit, RateFit, fit_log_decay, fit_rate, rate_status, unreached_bound
from .samples import Samples
from .stored import ENERGY, RATE, TIME, Provenance, Results, _jsonable, open_as, param_attrs
from .uncertainty import CONVENTION, count, over_runs, plus_minus

if TYPE_CHECKING:  # matplotlib and xarray are imported only when used
    import xarray as xr
    from matplotlib.axes import Axes

#: ``name: (dims, long_name, units)`` of every variable :meth:`RunSet.to_dataset` writes.
VARIABLES = {
    "delta_ke": (("run", "t"), "Delta KE = <v**2/2> - <E_p>/d over the ensemble", ENERGY),
    "delta_ke_se": (("run", "t"), "standard error of delta_ke over members", ENERGY),
    "mean_Eb": (("run", "t"), "<E_b>, mean bar energy", ENERGY),
    "rate": (("run",), "equilibration rate: minus the slope of ln|Delta KE| on [fit_start, "
                       "fit_T]", RATE),
    "rate_slope_se": (("run",), "OLS standard error of the slope", RATE),
    "fit_T": (("run",), "end of the fit window (NaN: threshold not reached)", TIME),
    "fit_reached": (("run",), "1 if the fit window was complete", "1"),
    "fit_points": (("run",), "samples in the fit window", "1"),
    "fit_intercept": (("run",), "intercept of the fit of ln|Delta KE / energy unit|", "1"),
}
#: The attributes :meth:`RunSet.to_dataset` derives from the runs, in the order it writes them.
_DERIVED_ATTRS = ("rate_mean", "rate_sem", "rate_std", "rate_runs", "uncertainty_convention",
                  "rate_status", "rate_flag", "rate_bound", "rate_rule", "rate_logfit",
                  "rate_logfit_sem", "rate_logfit_std", "logfit_window", "fit_threshold",
                  "fit_start", "units_convention")
COORDS = {"run": ("independent run (its seed: SeedSequence(seed).spawn(runs)[run])", "1"),
          "t": ("time", TIME)}


@dataclass
class RunSet(Results):
    """``Delta KE`` curves of ``runs`` runs on a common time grid (NaN past a run's end)."""

    kind: ClassVar[str] = "slowfast runs"
    marker: ClassVar[str] = "delta_ke"
    what: ClassVar[str] = "slowfast result"
    derived_attrs: ClassVar[frozenset[str]] = frozenset((*_DERIVED_ATTRS, "rate_logfit_runs"))
    run_long_name: ClassVar[str] = COORDS["run"][0]

    t: np.ndarray
    delta_ke: np.ndarray  # (runs, n_t)
    delta_ke_se: np.ndarray  # (runs, n_t)
    mean_Eb: np.ndarray  # (runs, n_t)
    fits: list[RateFit]
    attrs: dict[str, object] = field(default_factory=dict)
    threshold: float = 1.0
    fit_start: float = 0.0
    #: per-member variables over ``(run, member, t)`` (``keep="members"``), else ``None``:
    #: :mod:`slowfast.analysis.members`
    members: xr.Dataset | None = None

    @classmethod
    def from_samples(cls, runs: Sequence[Samples], attrs: Mapping[str, object] | None = None,
                     threshold: float = 1.0, t_start: float = 0.0) -> RunSet:
        """One :class:`Samples` per run (all on the same time grid)."""
        t = np.asarray(runs[0].t, dtype=float)
        if any(len(s.t) != len(t) or not np.allclose(s.t, t) for s in runs):
            raise ValueError("every run must be sampled on the same times")
        dks = [delta_ke(s) for s in runs]
        return cls(t, np.array([d.value for d in dks]), np.array([d.se for d in dks]),
                   np.array([mean_bar_energy(s)[0] for s in runs]),
                   [fit_rate(t, d.value, threshold, t_start) for d in dks], dict(attrs or {}),
                   threshold, t_start)

    # ------------------------------------------------------------------ summaries
    @property
    def rates(self) -> np.ndarray:
        """The fitted rate of every run (NaN where its fit window was not complete)."""
        return np.array([f.rate for f in self.fits])

    @property
    def rate(self) -> float:
        """The rate: mean over the runs whose fit window completed (per unit time); NaN
        unless more than half of the runs completed it (:attr:`rate_status`)."""
        return self.rate_mean

    @property
    def rate_status(self) -> str:
        """``"ok"`` (every run reached the threshold), ``"partial"`` (more than half did:
        :attr:`rate` is the mean over those) or ``"not reached"`` (:attr:`rate` is NaN; see
        :attr:`rate_bound`)."""
        return rate_status(count(self.rates), self.delta_ke.shape[0])

    @property
    def rate_flag(self) -> str:
        """``""`` when every run reached the threshold, else ``"threshold reached in k of n
        runs"`` (:attr:`rate_status` says whether that is enough for a rate)."""
        n, k = self.delta_ke.shape[0], count(self.rates)
        return "" if k == n else f"threshold reached in {k} of {n} runs"

    @property
    def rate_bound(self) -> float:
        """Where no rate is reported: ``threshold / (t_end - fit_start)``, the shortest
        run's end ``t_end`` among the runs without a rate -- each of them decayed by less, on
        average over its run. NaN where a rate is reported."""
        if self.rate_status != "not reached":
            return float("nan")
        ends = [self.t[np.isfinite(c)][-1] for c, r in zip(self.delta_ke, self.rates, strict=True)
                if not np.isfinite(r) and np.isfinite(c).any()]
        return unreached_bound(min(ends), self.threshold, self.fit_start) if ends else np.nan

    @property
    def _reported_rates(self) -> np.ndarray:
        r = self.rates
        return r if self.rate_status != "not reached" else np.full_like(r, np.nan)

    @property
    def logfits(self) -> list[LogFit]:
        """Every run's threshold-free log fit (:func:`~slowfast.analysis.rates.fit_log_decay`
        from ``fit_start`` to the run's last sample)."""
        return [fit_log_decay(self.t, c, se, self.fit_start)
                for c, se in zip(self.delta_ke, self.delta_ke_se, strict=True)]

    @property
    def rates_logfit(self) -> np.ndarray:
        """The log-fit rate of every run (per unit time)."""
        return np.array([f.rate for f in self.logfits])

    #: the log-fit rate (NaN if no run has one), its standard error and spread over runs
    rate_logfit, rate_logfit_sem, rate_logfit_std = over_runs(
        lambda rs: rs.rates_logfit, "the log-fit rates (per unit time)")
    #: :attr:`rate`, its standard error (the ± of every printed rate, see
    #: :mod:`slowfast.analysis.uncertainty`) and the spread of the rates (not the error of
    #: :attr:`rate`); runs without a rate are left out
    rate_mean, rate_sem, rate_std = over_runs(
        lambda rs: rs._reported_rates, "the rates of the runs that have one (per unit time)")

    @property
    def rate_err(self) -> float:
        """Alias of :attr:`rate_sem` (the standard error of the mean over runs), kept for
        scripts written against earlier versions."""
        return self.rate_sem

    @property
    def rate_runs(self) -> int:
        """How many runs have a rate (their fit window completed): the ``n`` of
        :attr:`rate_sem`."""
        return count(self.rates)

    @property
    def fit_T(self) -> np.ndarray:
        return np.array([f.T for f in self.fits])

    @property
    def reached(self) -> np.ndarray:
        return np.array([f.reached for f in self.fits])

    def summary(self) -> dict[str, object]:
        """A JSON-ready dictionary: rates per run, their mean, its standard error
        ``rate_sem``, the spread ``rate_std``, the number of runs
        with a rate ``rate_runs``, fit windows, attributes."""
        out = super().summary()
        named = {"fit_reached": self.reached, "fit_threshold": self.threshold,
                 "rate_rule": RATE_RULE}
        for key in ("rates", "rate_mean", "rate_sem", "rate_std", "rate_runs", "fit_T",
                    "fit_reached", "fit_threshold", "rate_status", "rate_flag", "rate_bound",
                    "rate_rule", "rates_logfit", "rate_logfit", "rate_logfit_sem",
                    "rate_logfit_std", "logfit_window"):
            out[key] = _jsonable(named[key] if key in named else getattr(self, key))
        return out

    @property
    def logfit_window(self) -> str:
        """The log fit's window, in words."""
        return (f"ln|Delta KE| from t = {self.fit_start:g} to the run's end, weighted by "
                "(Delta KE / its standard error)**2")

    def refit(self, threshold: float | None = None, fit_start: float | None = None) -> RunSet:
        """The same curves with another fit window (``threshold``, ``fit_start``)."""
        th = self.threshold if threshold is None else float(threshold)
        t0 = self.fit_start if fit_start is None else float(fit_start)
        return replace(self, fits=fit_runs(self.t, self.delta_ke, th, t0), threshold=th,
                       fit_start=t0)

    # ------------------------------------------------------------------ figures
    def plot(self, ax: Axes | None = None, *, label: str | None = None,
             band: bool = True) -> Axes:
        """``|Delta KE|(t)`` averaged over runs, +- one standard error, on ``ax``.

        Draws on ``ax`` (default: a new figure from ``matplotlib.pyplot``) and returns it;
        the dotted line marks the mean end of the fit window.
        """
        from .plots import plot_delta_ke

        return plot_delta_ke([self], ax=ax, labels=None if label is None else [label],
                             band=band)

    def __repr__(self) -> str:
        n = self.delta_ke.shape[0]
        size = f"{n} run{'s' if n != 1 else ''} x {self.attrs.get('members', '?')} members"
        ens = self.attrs.get("ensemble")
        ens_text = f", E_b(0) = {float(ens):g} E" if ens is not None else ""
        if self.rate_status == "not reached":
            rate = f"no rate ({self.rate_flag}; rate < {self.rate_bound:.3g})"
        else:
            rate = (f"rate {plus_minus(self.rate, self.rate_sem, self.rate_runs, sign='+-')}"
                    + (f" ({self.rate_flag})" if self.rate_flag else ""))
        return f"<RunSet {self.system or '?'} {self.label}{ens_text}, {size}: {rate} per unit time>"

    # ------------------------------------------------------------------ storage
    def to_dataset(self) -> xr.Dataset:
        """An :class:`xarray.Dataset` with dims ``run`` and ``t``; units on everything."""
        values = {
            "delta_ke": self.delta_ke, "delta_ke_se": self.delta_ke_se, "mean_Eb": self.mean_Eb,
            "rate": self.rates, "rate_slope_se": np.array([f.slope_se for f in self.fits]),
            "fit_T": self.fit_T, "fit_reached": self.reached.astype(np.int8),
            "fit_points": np.array([f.points for f in self.fits], dtype=np.int64),
            "fit_intercept": np.array([f.intercept for f in self.fits]),
        }
        data = {name: (dims, values[name], {"long_name": long, "units": units})
                for name, (dims, long, units) in VARIABLES.items()}
        fixed = dict(uncertainty_convention=CONVENTION, rate_rule=RATE_RULE,
                     fit_threshold=float(self.threshold), fit_start=float(self.fit_start),
                     units_convention="the system's own units: bar mass 1; lengths, energies "
                                      "and times as its parameters give them")
        return self._dataset(data, self._coords(len(self.fits)), {
            k: fixed[k] if k in fixed else getattr(self, k) for k in _DERIVED_ATTRS})

    @classmethod
    def from_dataset(cls, ds: xr.Dataset) -> RunSet:
        """The inverse of :meth:`to_dataset` (also reads one stored run, without ``run``)."""
        ds, attrs = cls._read(ds)
        threshold = float(ds.attrs.get("fit_threshold", 1.0))
        fit_start = float(ds.attrs.get("fit_start", 0.0))
        rs = cls(np.asarray(ds["t"].values, dtype=float),
                 *(np.asarray(ds[v].transpose("run", "t").values, dtype=float)
                   for v in ("delta_ke", "delta_ke_se", "mean_Eb")),
                 fits=[], attrs=attrs, threshold=threshold, fit_start=fit_start,
                 members=cls._members_of(ds))
        cols = ("rate", "fit_T", "fit_reached", "fit_points", "rate_slope_se", "fit_intercept")
        if all(v in ds for v in cols):
            rs.fits = [RateFit(float(r), float(T), bool(ok), int(n), float(se), float(b))
                       for r, T, ok, n, se, b in zip(*(ds[v].values for v in cols), strict=True)]
            return rs
        return rs.refit()  # older files and single stored runs: fit again, same numbers


def fit_runs(t: np.ndarray, curves: np.ndarray, threshold: float, fit_start: float
             ) -> list[RateFit]:
    """The rate fit of every run's curve, on its finite samples (runs stopped early are
    NaN-padded)."""
    return [fit_rate(t[np.isfinite(c)], c[np.isfinite(c)], threshold, fit_start)
            for c in curves]


def add_units(ds: xr.Dataset) -> xr.Dataset:
    """``long_name`` and ``units`` on every variable and coordinate of ``ds`` that
    :data:`VARIABLES`/:data:`COORDS` know (a stored single run, too); returns ``ds``."""
    for name in ds.variables:
        spec = VARIABLES.get(name)
        long, units = (spec[1], spec[2]) if spec else COORDS.get(name, (None, None))
        if units is not None:
            ds[name].attrs.setdefault("long_name", long)
            ds[name].attrs["units"] = units
    return ds


def open_results(path: str | Path) -> RunSet | DriveSet:
    """A result saved by ``to_netcdf``: a :class:`RunSet` (``slowfast model``/``direct
    --out``) or a :class:`~slowfast.analysis.growth.DriveSet` (``slowfast drive --out``),
    told apart by the file's ``kind`` attribute."""
    return open_as(path, (RunSet, DriveSet), "slowfast results")


__all__ = ["COORDS", "ENERGY", "RATE", "TIME", "VARIABLES", "DriveSet", "Provenance", "Results",
           "RunSet", "add_units", "open_results", "param_attrs"]
