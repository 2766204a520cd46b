"""Results of driven runs: :class:`DriveSet` (model or direct runs), its fits and windows.

A :class:`DriveSet` is to driven runs what :class:`~slowfast.analysis.results.RunSet` is
to springy ones: the curves of every run on a common time grid, per-run rates with their
mean, ``*_sem`` and ``*_std`` over runs (:mod:`slowfast.analysis.uncertainty`; ``*_err``
alias ``*_sem``), provenance, netCDF round trip and figures. The curves (:data:`CURVES`),
over the members in the average at each time, are ``<ln(E_p/E_p(0))>`` (slope
``log_energy_rate``, ``lambda``), ``ln <E_p/E_p(0)>`` (``mean_energy_rate``), ``Var(ln
E_p)`` (``variance_rate``), the skewness and excess kurtosis of ``ln E_p`` and
``members_in_average``.

The three rules that fix the fit windows (stroboscopic samples at multiples of the
motion's period, ``fit_stride``; the end of the ``ln <E_p>`` window,
:func:`mean_estimate_end`; the stopping rule's whole-ensemble end,
:func:`full_ensemble_end`) are explained in docs/explanation/driven.md ("What is
measured"). The model never stops a member.
"""

from __future__ import annotations

from dataclasses import dataclass, field, replace
from typing import TYPE_CHECKING, ClassVar

import numpy as np

from .plots import new_axes
from .rates import weighted_slope
from .stored import RATE, TIME, Results, _jsonable, variable
from .uncertainty import count, over_runs, plus_minus

if TYPE_CHECKING:
    import xarray as xr
    from matplotlib.axes import Axes

CURVES = {
    "mean_log_energy": "<ln(E_p/E_p(0))> over the members in the average",
    "log_mean_energy": "ln <E_p/E_p(0)> over the members in the average",
    "var_log_energy": "variance of ln E_p over the members in the average",
    "skew_log_energy": "skewness of ln E_p",
    "kurt_log_energy": "excess kurtosis of ln E_p",
}
RATES = {
    "log_energy_rate": ("mean_log_energy", "slope of <ln E_p> on the fit window"),
    "mean_energy_rate": ("log_mean_energy", "slope of ln <E_p> on the fit window"),
    "variance_rate": ("var_log_energy", "slope of Var(ln E_p) on the fit window"),
}



def _last_before(t: np.ndarray, bad: np.ndarray) -> float:
    """The last sample time before the first ``bad`` one (``t[-1]`` if none is, NaN if the
    first is)."""
    over = np.nonzero(bad)[0]
    if len(over) == 0:
        return float(t[-1])
    return float(t[over[0] - 1]) if over[0] > 0 else float("nan")


def full_ensemble_end(t: np.ndarray, in_average: np.ndarray, members: int) -> float:
    """The last sample time up to which every one of ``members`` is in the average."""
    return _last_before(t, np.asarray(in_average) < members)


def mean_estimate_end(t: np.ndarray, var_log: np.ndarray, in_average: np.ndarray) -> float:
    """The last sample time before ``Var(ln E_p)`` first exceeds ``ln(1 + n)`` (``n`` the
    members in the average): there the relative standard error of the mean of a lognormal
    ``E_p``, ``sqrt((exp(Var) - 1) / n)``, reaches 1."""
    with np.errstate(invalid="ignore"):
        return _last_before(t, ~(np.asarray(var_log) <= np.log1p(np.asarray(in_average))))


@dataclass(frozen=True)
class SlopeFit:
    slope: float
    se: float
    points: int


def fit_slope(t: np.ndarray, z: np.ndarray, start: float, end: float) -> SlopeFit:
    """OLS slope of ``z`` against ``t`` on ``[start, end]`` and its standard error."""
    sel = (t >= start) & (t <= end) & np.isfinite(z)
    x, y = t[sel], z[sel]
    n = len(x)
    if n < 3:
        return SlopeFit(float("nan"), float("nan"), n)
    return SlopeFit(*weighted_slope(x, y, np.ones_like(x)), n)


def _rate_family(key: str, what: str) -> tuple[property, property, property, property]:
    """A rate of every run as four attributes: its mean over runs, spread, standard error
    of the mean, and the old name of the last."""
    mean_of, sem_of, spread_of = over_runs(lambda ds: ds.rates_of(key), what)
    return (mean_of, spread_of, sem_of,
            property(sem_of.fget, doc=f"Alias of {key}_sem, kept for scripts written against "
                                      "earlier versions."))


# ---------------------------------------------------------------------- DriveSet
@dataclass
class DriveSet(Results):
    """Curves of ``runs`` driven runs on a common grid ``t``; rates fitted per run."""

    _direct_key = ("epsilon", "eps")
    kind: ClassVar[str] = "slowfast driven runs"
    marker: ClassVar[str] = "mean_log_energy"
    what: ClassVar[str] = "slowfast driven result"
    derived_attrs: ClassVar[frozenset[str]] = frozenset(
        {"fit_start", "fit_end_requested", "units_convention", "fit_stride"})

    t: np.ndarray
    curves: dict[str, np.ndarray]  # name -> (runs, n_t); CURVES + members_in_average
    snapshot_t: np.ndarray = field(default_factory=lambda: np.zeros(0))
    snapshots: np.ndarray = field(default_factory=lambda: np.zeros((0, 0, 0)))  # run, snap, member
    attrs: dict[str, object] = field(default_factory=dict)
    fit_start: float = 0.0
    fit_end: float | None = None
    fits: dict[str, list[SlopeFit]] = field(default_factory=dict)
    fit_stride: int = 1
    windows: np.ndarray = field(default_factory=lambda: np.zeros((0, 3)))  # start, end, mean end
    #: per-member variables over ``(run, member, t)`` (``keep="members"``), else ``None``:
    #: :mod:`slowfast.analysis.members`
    members: xr.Dataset | None = None

    def __post_init__(self) -> None:
        if not self.fits:
            self._fit()

    # ------------------------------------------------------------------ fitting
    @property
    def member_count(self) -> int:
        """Members per run (what the fit windows hold whole; ``attrs["members"]``)."""
        return int(self.attrs.get("members", int(np.nanmax(self.curves["members_in_average"]))))

    def _fit(self) -> None:
        runs = self.curves["mean_log_energy"].shape[0]
        wins = np.full((runs, 3), np.nan)
        fits: dict[str, list[SlopeFit]] = {k: [] for k in RATES}
        for r in range(runs):
            end = full_ensemble_end(self.t, self.curves["members_in_average"][r],
                                    self.member_count)
            if self.fit_end is not None:
                end = min(end, float(self.fit_end))
            end_mean = min(end, mean_estimate_end(self.t, self.curves["var_log_energy"][r],
                                                  self.curves["members_in_average"][r]))
            wins[r] = self.fit_start, end, end_mean
            k = max(int(self.fit_stride), 1)
            for key, (curve, _) in RATES.items():
                e = end_mean if key == "mean_energy_rate" else end  # NaN: an empty window
                fits[key].append(fit_slope(self.t[::k], self.curves[curve][r][::k],
                                           self.fit_start, e))
        self.fits, self.windows = fits, wins

    def refit(self, fit_start: float | None = None, fit_end: float | None = None) -> DriveSet:
        """The same curves with another fit window (``fit_end`` is still capped where the
        ensemble stops being whole)."""
        return replace(self, fit_start=self.fit_start if fit_start is None else float(fit_start),
                       fit_end=self.fit_end if fit_end is None else float(fit_end), fits={})

    # ------------------------------------------------------------------ summaries
    def rates_of(self, key: str) -> np.ndarray:
        return np.array([f.slope for f in self.fits[key]])

    def runs_of(self, key: str) -> int:
        """How many runs have a ``key`` rate: the ``n`` of its standard error."""
        return count(self.rates_of(key))

    log_energy_rate, log_energy_rate_std, log_energy_rate_sem, log_energy_rate_err = \
        _rate_family("log_energy_rate", "the slope of <ln E_p> (per unit time)")
    mean_energy_rate, mean_energy_rate_std, mean_energy_rate_sem, mean_energy_rate_err = \
        _rate_family("mean_energy_rate", "the slope of ln <E_p>")
    variance_rate, variance_rate_std, variance_rate_sem, variance_rate_err = \
        _rate_family("variance_rate", "the slope of Var(ln E_p)")

    @property
    def rate(self) -> float:
        """The growth rate: :attr:`log_energy_rate`."""
        return self.log_energy_rate

    @property
    def rate_sem(self) -> float:
        """Standard error of the mean :attr:`rate` over runs: :attr:`log_energy_rate_sem`."""
        return self.log_energy_rate_sem

    @property
    def rate_err(self) -> float:
        """Alias of :attr:`rate_sem`."""
        return self.log_energy_rate_sem

    def summary(self) -> dict[str, object]:
        """JSON-ready: attributes, the three rates (mean; ``_sem``, its standard error over
        runs; ``_std``, the spread over runs; ``_err``, an alias of ``_sem``; ``_runs``, the
        runs with a rate), the per-run rates and fit windows."""
        out = super().summary()
        for key in RATES:
            for name in (key, f"{key}_sem", f"{key}_std"):
                out[name] = _jsonable(getattr(self, name))
            out[f"{key}_err"] = out[f"{key}_sem"]
            out[f"{key}_runs"] = self.runs_of(key)
            out[f"{key}s"] = _jsonable(self.rates_of(key))
        out.update(fit_start=float(self.fit_start), fit_stride=int(self.fit_stride),
                   fit_end=_jsonable(self.windows[:, 1]),
                   mean_fit_end=_jsonable(self.windows[:, 2]))
        return out

    def __repr__(self) -> str:
        n = self.curves["mean_log_energy"].shape[0]
        return (f"<DriveSet {self.system or '?'} {self.label}, {n} run{'s' if n != 1 else ''} x "
                f"{self.attrs.get('members', '?')} members, {self.attrs.get('motion', '')}: "
                f"log_energy_rate {self._pm('log_energy_rate')}, mean_energy_rate "
                f"{self._pm('mean_energy_rate')} per unit time>")

    def _pm(self, key: str) -> str:
        return plus_minus(getattr(self, key), getattr(self, f"{key}_sem"), self.runs_of(key),
                          sign="+-")

    # ------------------------------------------------------------------ figures
    def plot(self, ax: Axes | None = None, *, curve: str = "mean_log_energy",
             label: str | None = None, band: bool = True, stroboscopic: bool = False,
             **line: object) -> Axes:
        """A curve (default ``<ln(E_p/E_p(0))>``) averaged over runs, +- one standard error
        of the mean over runs (no band for one run); ``stroboscopic`` draws only the samples
        the fits use (multiples of the motion's period); returns ``ax``."""
        ax = new_axes(ax)
        k = max(int(self.fit_stride), 1) if stroboscopic else 1
        c = self.curves[curve][:, ::k]
        t = self.t[::k]
        avg = np.nanmean(c, axis=0)
        line.setdefault("lw", 1.2)
        (drawn,) = ax.plot(t, avg, label=label or self.label, **line)
        if band and c.shape[0] > 1:
            se = np.nanstd(c, axis=0, ddof=1) / np.sqrt(c.shape[0])
            ax.fill_between(t, avg - se, avg + se, color=drawn.get_color(), alpha=0.25,
                            lw=0)
        ax.set(xlabel="t", ylabel=CURVES.get(curve, curve).split(" over")[0])
        return ax

    # ------------------------------------------------------------------ storage
    def to_dataset(self) -> xr.Dataset:
        """An :class:`xarray.Dataset` with dims ``run`` and ``t`` (and ``snapshot``,
        ``member`` for the snapshots); units on everything."""
        runs = self.curves["mean_log_energy"].shape[0]
        data = {name: variable(("run", "t"), self.curves[name], long)
                for name, long in CURVES.items()}
        data["members_in_average"] = variable(("run", "t"), self.curves["members_in_average"],
                                              "members in the averages (not stopped)")
        for key, (_, long) in RATES.items():
            data[key] = variable(("run",), self.rates_of(key), long, RATE)
            data[f"{key}_se"] = variable(("run",), np.array([f.se for f in self.fits[key]]),
                                         f"OLS standard error of the {key}", RATE)
        data["fit_end"] = variable(("run",), self.windows[:, 1],
                                   "end of the fit window (whole ensemble up to here)", TIME)
        data["mean_fit_end"] = variable(("run",), self.windows[:, 2], "end of the fit window of "
                                        "ln <E_p> (Var ln E_p <= ln(1 + members) up to here)",
                                        TIME)
        coords = self._coords(runs)
        if self.snapshots.size:
            data["snapshot_log_energy"] = variable(
                ("run", "snapshot", "member"), self.snapshots, "ln(E_p/E_p(0)) of every member "
                "at the snapshot times (NaN: not in the average)")
            coords["snapshot"] = variable("snapshot", self.snapshot_t, "snapshot time", TIME)
        return self._dataset(data, coords, dict(
            fit_start=float(self.fit_start), fit_stride=int(self.fit_stride),
            fit_end_requested=-1.0 if self.fit_end is None else float(self.fit_end),
            units_convention="the system's own units; energies relative to E_p(0)"))

    @classmethod
    def from_dataset(cls, ds: xr.Dataset) -> DriveSet:
        """The inverse of :meth:`to_dataset`."""
        ds, attrs = cls._read(ds)
        curves = {k: np.asarray(ds[k].transpose("run", "t").values, dtype=float)
                  for k in CURVES}
        curves["members_in_average"] = np.asarray(
            ds["members_in_average"].transpose("run", "t").values, dtype=np.int64)
        fe = float(ds.attrs.get("fit_end_requested", -1.0))
        snap_t, snaps = np.zeros(0), np.zeros((0, 0, 0))
        if "snapshot_log_energy" in ds:
            snap_t = np.asarray(ds["snapshot"].values, dtype=float)
            snaps = np.asarray(ds["snapshot_log_energy"].transpose("run", "snapshot",
                                                                   "member").values)
        return cls(np.asarray(ds["t"].values, dtype=float), curves, snap_t, snaps, attrs,
                   float(ds.attrs.get("fit_start", 0.0)), None if fe < 0 else fe,
                   fit_stride=int(ds.attrs.get("fit_stride", 1)), members=cls._members_of(ds))


__all__ = ["CURVES", "RATES", "DriveSet", "SlopeFit", "fit_slope", "full_ensemble_end",
           "mean_estimate_end"]
