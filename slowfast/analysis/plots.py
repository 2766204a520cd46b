"""The figures a result draws of itself (:meth:`RunSet.plot`, :meth:`DriveSet.plot`).

They sit below the report's figures (:mod:`slowfast.report.figures`, which re-exports
:func:`plot_delta_ke`) so that a result can draw without importing the report. Each draws on
the matplotlib ``ax`` it is given (default: a new figure from ``matplotlib.pyplot``, so
notebooks show it inline) and returns the axes; nothing here chooses a backend.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from .stored import Results


def new_axes(ax: Axes | None, figsize: tuple[float, float] = (6.4, 4.2)) -> Axes:
    if ax is not None:
        return ax
    import matplotlib.pyplot as plt  # only now: the user's backend, inline in notebooks

    # a figure made here is laid out to fit its labels (log ticks within one decade are
    # wide); an axes the caller passed keeps the caller's layout
    return plt.subplots(figsize=figsize, layout="constrained")[1]


def plot_delta_ke(runsets: Sequence[Results], ax: Axes | None = None, *,
                  labels: Sequence[str] | None = None, title: str | None = None,
                  band: bool = True) -> Axes:
    """``|<Delta KE>(t)|`` of every :class:`~slowfast.analysis.results.RunSet`, averaged
    over runs, on a log scale.

    The band is +- one standard error of the mean over the runs that reach each time
    (over members for a single run); the legend gives each rate ± its standard error of
    the mean over runs, or, where too few runs reached the fit threshold for a rate, in how
    many they did and the bound on the rate; the dotted vertical line is the mean end of
    the fit window, where it was reached.
    """
    ax = new_axes(ax)
    lowest = np.inf
    for i, rs in enumerate(runsets):
        curves = rs.delta_ke
        mean = np.abs(np.nanmean(curves, axis=0))
        positive = mean[np.isfinite(mean) & (mean > 0)]
        lowest = min(lowest, float(positive.min())) if positive.size else lowest
        half = (sem_over_runs(curves) if curves.shape[0] > 1
                else np.nanmean(rs.delta_ke_se, axis=0))
        name = labels[i] if labels is not None else rs.label
        if rs.rate_status == "not reached":  # no rate from the runs that crossed on noise
            rate = f"no rate: {rs.rate_flag}, rate < {rs.rate_bound:.2g}/t"
        else:
            rate = (f"{rs.rate_mean:.3g} ± {rs.rate_sem:.1g}/t" if np.isfinite(rs.rate_sem)
                    else f"{rs.rate_mean:.3g}/t" + ("; 1 run: no error" if rs.rate_runs == 1
                                                    else ""))
        line, = ax.plot(rs.t, mean, lw=1.2, label=f"{name} ({rate})")
        if band:
            ax.fill_between(rs.t, np.maximum(mean - half, 1e-12), mean + half,
                            color=line.get_color(), alpha=0.25, lw=0)
        reached = rs.fit_T[np.isfinite(rs.fit_T)]
        if reached.size:
            ax.axvline(float(reached.mean()), color=line.get_color(), ls=":", lw=0.8)
    ax.set_yscale("log")
    if np.isfinite(lowest):
        # a band that reaches zero runs off the bottom instead of stretching the axis
        ax.set_ylim(bottom=0.3 * lowest)
    ax.set(xlabel="t (time unit)", ylabel="|Delta KE| (energy unit)")
    if title:
        ax.set_title(title)
    ax.legend(fontsize=8)
    return ax


def sem_over_runs(curves: np.ndarray) -> np.ndarray:
    """Standard error of the mean over runs at each time, counting only the runs that
    reach it (runs stopped early are NaN-padded); NaN where fewer than 2 do."""
    ok = np.isfinite(curves)
    n = ok.sum(axis=0)
    x = np.where(ok, curves, 0.0)
    mean = x.sum(axis=0) / np.maximum(n, 1)
    var = (np.where(ok, curves - mean, 0.0) ** 2).sum(axis=0) / np.maximum(n - 1, 1)
    return np.where(n > 1, np.sqrt(var / np.maximum(n, 1)), np.nan)
