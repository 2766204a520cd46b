"""Figures: Delta KE overlays, rates against sqrt(m), level-set portraits.

``plot_*`` draw on the ``ax`` they are given (default: a new pyplot figure, so notebooks
show it inline) and return it; nothing here chooses a backend. :func:`delta_ke_overlay`,
:func:`rates_vs_sqrt_m` and :func:`level_set_portrait` write the reports' PNG files, the
same drawing on a :class:`matplotlib.figure.Figure` made without pyplot (no global state,
any backend). Error bars, bands and legends' ± follow :mod:`slowfast.analysis.uncertainty`.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..analysis.plots import new_axes as _new_axes
from ..analysis.plots import plot_delta_ke

if TYPE_CHECKING:
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from ..analysis.extrapolation import FormFit
    from ..analysis.results import RunSet

#: The portrait's colours, one per component's level lines.
_LEVEL_COLORS = ("tab:blue", "tab:red", "tab:purple", "tab:orange")


def _figure(figsize: tuple[float, float]) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=figsize)


def _save(fig: Figure, path: str | Path, dpi: int = 120, tight: bool = True) -> Path:
    if tight:
        fig.tight_layout()
    from ..io import save_figure

    return save_figure(fig, Path(path), dpi=dpi)  # atomic: a failed write keeps the old PNG


def plot_rates_vs_sqrt_m(points: Mapping[float, Sequence[tuple[float, float, float]]],
                         fits: Mapping[float, FormFit | None], ax: Axes | None = None, *,
                         model: Mapping[float, tuple[float, float]] | None = None,
                         references: Mapping[float, float] | None = None,
                         title: str | None = None) -> Axes:
    """Per ensemble: direct rates ``(m, mean, s.e.m.)`` against sqrt(m) with the linear fit.

    Error bars are one standard error of the mean over runs; the fit's m = 0 value is given
    ± its standard error. ``model`` puts the model's rate ``(mean, s.e.m.)`` at sqrt(m) = 0
    (filled square),
    ``references`` the paper's extrapolated value there (open diamond).
    """
    ax = _new_axes(ax)
    for i, (ens, pts) in enumerate(sorted(points.items())):
        color = f"C{i}"
        pts = sorted(pts)
        x = np.sqrt([p[0] for p in pts])
        ax.errorbar(x, [p[1] for p in pts], yerr=[p[2] for p in pts], fmt="o", color=color,
                    capsize=3, label=f"direct, E_b(0)={ens:g}E (± s.e.m.)")
        fit = fits.get(ens)
        if fit is not None:
            xs = np.linspace(0, x.max() * 1.05, 50)
            ax.plot(xs, fit.params["c"] + fit.params["b"] * xs, color=color, lw=1,
                    label=f"fit: {fit.params['c']:.2e} ± {fit.errors['c']:.1e} (fit s.e.) at m=0")
        if model and ens in model:
            ax.errorbar([0], [model[ens][0]], yerr=[model[ens][1]], fmt="s", color=color,
                        capsize=3, label=f"model, E_b(0)={ens:g}E (± s.e.m.)")
        if references and ens in references:
            ax.plot([0], [references[ens]], "D", mfc="none", color=color, ms=8,
                    label=f"paper m->0, E_b(0)={ens:g}E")
    ax.set(xlabel="sqrt(m)", ylabel="equilibration rate (1 / time unit)")
    if title:
        ax.set_title(title)
    ax.axhline(0, color="k", lw=0.5)
    ax.legend(fontsize=7)
    return ax


def plot_level_sets(grid: Mapping[str, object], trajectories: Sequence[tuple[np.ndarray, ...]],
                    ax: Axes | None = None, *,
                    episodes: Sequence[Sequence[tuple[int, int]]] | None = None,
                    title: str | None = None) -> Axes:
    """Bar trajectories ``(t, y, v, E_b)`` in the ``(y, v)`` plane over the level lines
    of ``grid`` (:func:`slowfast.report.portrait.invariant_grid`).

    ``episodes`` (per trajectory, sample intervals) marks captures (triangle up) and
    releases (triangle down).
    """
    ax = _new_axes(ax, (6.0, 4.6))
    Y, V = grid["Y"], grid["V"]
    for i, (name, Z) in enumerate(grid["invariants"].items()):
        color = _LEVEL_COLORS[i % len(_LEVEL_COLORS)]
        ax.contour(Y, V, Z, levels=14, colors=color, linewidths=0.6)
        ax.plot([], [], color=color, lw=0.8, label=f"J_{name}")
    if grid.get("free") is not None:
        ax.contour(Y, V, grid["free"], levels=10, colors="tab:green", linewidths=0.6)
        ax.plot([], [], color="tab:green", lw=0.8, label="free bar (E_b)")
    for n, (_t, y, v, _eb) in enumerate(trajectories):
        ax.plot(y, v, color="k", lw=0.5)
        for a, b in (episodes[n] if episodes else ()):
            ax.plot(y[a], v[a], "^", color="tab:orange", ms=5)
            ax.plot(y[b], v[b], "v", color="tab:cyan", ms=5)
    if episodes and any(episodes):
        ax.plot([], [], "^", color="tab:orange", label="capture")
        ax.plot([], [], "v", color="tab:cyan", label="release")
    ax.set(xlabel="y (bar position)", ylabel="v (bar velocity)")
    if title:
        ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc="upper right")
    return ax


def plot_bar_energy(trajectories: Sequence[tuple[np.ndarray, ...]],
                    ax: Axes | None = None) -> Axes:
    """``E_b(t)`` of each trajectory ``(t, y, v, E_b)``."""
    ax = _new_axes(ax, (4.0, 4.6))
    for t, _y, _v, eb in trajectories:
        ax.plot(t, eb, lw=0.7)
    ax.set(xlabel="t (time unit)", ylabel="E_b(t) (energy unit)")
    return ax


# ---------------------------------------------------------------------- report files
def delta_ke_overlay(runsets: Sequence[RunSet], path: str | Path, title: str) -> Path:
    """Write :func:`plot_delta_ke` of ``runsets`` to the PNG file ``path``."""
    fig = _figure((6.4, 4.2))
    plot_delta_ke(runsets, fig.subplots(), title=title)
    return _save(fig, path)


def rates_vs_sqrt_m(points: Mapping[float, Sequence[tuple[float, float, float]]],
                    fits: Mapping[float, FormFit | None], path: str | Path, title: str,
                    model: Mapping[float, tuple[float, float]] | None = None,
                    references: Mapping[float, float] | None = None) -> Path:
    """Write :func:`plot_rates_vs_sqrt_m` to the PNG file ``path``."""
    fig = _figure((6.4, 4.2))
    plot_rates_vs_sqrt_m(points, fits, fig.subplots(), model=model, references=references,
                         title=title)
    return _save(fig, path)


def level_set_portrait(grid: Mapping[str, object], trajectories: Sequence[tuple[np.ndarray, ...]],
                       path: str | Path, title: str,
                       episodes: Sequence[Sequence[tuple[int, int]]] | None = None) -> Path:
    """Write the portrait (:func:`plot_level_sets`) beside ``E_b(t)`` (:func:`plot_bar_energy`)
    to the PNG file ``path``."""
    fig = _figure((9, 4.6))
    plot_level_sets(grid, trajectories, fig.add_axes((0.07, 0.12, 0.55, 0.78)),
                    episodes=episodes, title=title)
    plot_bar_energy(trajectories, fig.add_axes((0.7, 0.12, 0.27, 0.78)))
    return _save(fig, path, dpi=130, tight=False)
