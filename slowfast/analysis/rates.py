"""The equilibration rate exactly as the paper defines it, when it is reported, and a
second estimator that needs no threshold (docs/reference/analysis.md, "When a rate is
reported, and the log fit").

``rate = -slope`` of the least-squares line through ``(t, ln|Delta KE(t)|)`` on ``[0, T]``,
``T`` the first sample time with ``ln|Delta KE(0) / Delta KE(T)| >= threshold`` (1 in the
paper); never reached: NaN and ``reached`` False. The window's start and the threshold are
options so that their effect can be measured. :func:`rate_status` reports a rate only when
more than half of the runs reached the threshold, else NaN with the bound of
:func:`unreached_bound`. :func:`fit_log_decay` needs no threshold: a least-squares line
over the whole run, each sample weighted by ``(Delta KE / se)**2`` (the inverse variance
of ``ln|Delta KE|``; unweighted where no ``se`` is known).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class RateFit:
    """Result of :func:`fit_rate`; ``slope_se`` is the OLS standard error of the slope."""

    rate: float
    T: float
    reached: bool
    points: int
    slope_se: float
    intercept: float


def fit_window_end(t: np.ndarray, dke: np.ndarray, threshold: float = 1.0,
                   t_start: float = 0.0) -> float:
    """First ``t >= t_start`` with ``ln|dke(t_start) / dke(t)| >= threshold`` (NaN if none)."""
    t = np.asarray(t, dtype=float)
    dke = np.asarray(dke, dtype=float)
    i0 = int(np.searchsorted(t, t_start))
    if i0 >= len(t):
        return float("nan")
    with np.errstate(divide="ignore"):
        level = np.log(np.abs(dke[i0])) - np.log(np.abs(dke[i0:]))
    hit = np.nonzero(level >= threshold)[0]
    return float(t[i0 + hit[0]]) if len(hit) else float("nan")


def _curve(t: np.ndarray, dke: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    t, dke = np.asarray(t, dtype=float), np.asarray(dke, dtype=float)
    if t.shape != dke.shape or t.ndim != 1:
        raise ValueError("t and dke must be 1-d arrays of the same length")
    return t, dke


def fit_rate(t: np.ndarray, dke: np.ndarray, threshold: float = 1.0,
             t_start: float = 0.0) -> RateFit:
    """Minus the OLS slope of ``ln|dke|`` on ``[t_start, T]`` (see the module docstring)."""
    t, dke = _curve(t, dke)
    T = fit_window_end(t, dke, threshold, t_start)
    if not np.isfinite(T):
        return RateFit(float("nan"), float("nan"), False, 0, float("nan"), float("nan"))
    sel = (t >= t_start) & (t <= T) & (dke != 0) & np.isfinite(dke)
    x, z = t[sel], np.log(np.abs(dke[sel]))
    n = len(x)
    if n < 2:
        return RateFit(float("nan"), T, True, n, float("nan"), float("nan"))
    xm = x.mean()
    sxx = float(((x - xm) ** 2).sum())
    slope = float(((x - xm) * (z - z.mean())).sum() / sxx)
    intercept = float(z.mean() - slope * xm)
    resid = z - (intercept + slope * x)
    se = float(np.sqrt((resid**2).sum() / (n - 2) / sxx)) if n > 2 else float("nan")
    return RateFit(-slope, T, True, n, se, intercept)


#: The reporting rule, in one sentence for tables, JSON and netCDF attributes.
RATE_RULE = ("a rate is reported when the fit threshold is reached in more than half of the "
             "runs (mean over those runs); otherwise NaN with the bound threshold / (t_end - "
             "fit_start)")


def rate_status(reached: int, runs: int) -> str:
    """``"ok"`` (every run reached the threshold), ``"partial"`` (more than half did: the
    rate is reported, over those) or ``"not reached"`` (no rate is reported)."""
    if runs > 0 and reached == runs:
        return "ok"
    return "partial" if 2 * reached > runs else "not reached"


def unreached_bound(t_end: float, threshold: float = 1.0, t_start: float = 0.0) -> float:
    """``threshold / (t_end - t_start)``: a run whose ``ln|dke(t_start) / dke(t)|`` stayed
    below ``threshold`` up to ``t_end`` decayed by less than this, on average over the run."""
    span = float(t_end) - float(t_start)
    return float(threshold) / span if span > 0 else float("nan")


@dataclass(frozen=True)
class LogFit:
    """Result of :func:`fit_log_decay`: ``rate`` with its standard error ``slope_se``, over
    ``points`` samples of the window ``[t_start, t_end]``; ``weighted`` says whether the
    samples were weighted by their standard errors."""

    rate: float
    slope_se: float
    points: int
    t_start: float
    t_end: float
    weighted: bool


def fit_log_decay(t: np.ndarray, dke: np.ndarray, se: np.ndarray | None = None,
                  t_start: float = 0.0) -> LogFit:
    """Minus the weighted least-squares slope of ``ln|dke|`` on ``[t_start, last sample]``
    (see the module docstring); ``slope_se`` is scaled by the residuals, so that it does
    not rest on the weights' absolute size."""
    t, dke = _curve(t, dke)
    sel = (t >= t_start) & np.isfinite(dke) & (dke != 0)
    w = np.ones_like(t)
    weighted = False
    if se is not None:
        se = np.asarray(se, dtype=float)
        known = sel & np.isfinite(se) & (se > 0)
        if known.sum() >= 3:  # else: no usable errors, every sample counts alike
            sel, weighted = known, True
            w = np.where(known, (dke / np.where(known, se, 1.0)) ** 2, 0.0)
    x, z, w = t[sel], np.log(np.abs(dke[sel])), w[sel]
    n = len(x)
    if n < 3:
        return LogFit(float("nan"), float("nan"), n, float(t_start),
                      float(x[-1]) if n else float("nan"), weighted)
    slope, se_slope = weighted_slope(x, z, w)
    return LogFit(-slope, se_slope, n, float(t_start), float(x[-1]), weighted)


def weighted_slope(x: np.ndarray, z: np.ndarray, w: np.ndarray) -> tuple[float, float]:
    """The weighted least-squares slope of ``z`` against ``x`` (at least 3 points) and its
    standard error, scaled by the residuals (with unit weights: the OLS standard error)."""
    xm = float((w * x).sum() / w.sum())
    sxx = float((w * (x - xm) ** 2).sum())
    zm = float((w * z).sum() / w.sum())
    slope = float((w * (x - xm) * (z - zm)).sum() / sxx)
    resid = z - (zm + slope * (x - xm))
    return slope, float(np.sqrt((w * resid**2).sum() / (len(x) - 2) / sxx))
