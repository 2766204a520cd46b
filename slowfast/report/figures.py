"""Figures: Delta KE overlays, rates against sqrt(m), level-set portraits (PNG, Agg)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..analysis.extrapolation import FormFit  # noqa: E402
from ..analysis.results import RunSet  # noqa: E402


def _save(fig, path: str | Path, dpi: int = 120, tight: bool = True) -> Path:
    if tight:
        fig.tight_layout()
    path = Path(path)
    fig.savefig(path, dpi=dpi)
    plt.close(fig)
    return path


def _label(rs: RunSet) -> str:
    a = rs.attrs
    if a.get("method") == "model":
        return "model"
    return f"direct m={float(a['m']):.0e}"


def delta_ke_overlay(runsets: Sequence[RunSet], path: str | Path, title: str) -> Path:
    """``|<Delta KE>(t)|`` of every case, averaged over runs; band = +- one SE over runs."""
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for rs in runsets:
        curves = rs.delta_ke
        mean = np.abs(np.nanmean(curves, axis=0))
        n = max(int(np.sum(np.isfinite(curves[:, 0]))), 1)
        band = np.nanstd(curves, axis=0, ddof=1) / np.sqrt(n) if n > 1 else \
            np.nanmean(rs.delta_ke_se, axis=0)
        line, = ax.plot(rs.t, mean, lw=1.2, label=f"{_label(rs)} ({rs.rate_mean:.3g}/t)")
        ax.fill_between(rs.t, np.maximum(mean - band, 1e-12), mean + band,
                        color=line.get_color(), alpha=0.25, lw=0)
        reached = rs.fit_T[np.isfinite(rs.fit_T)]
        if reached.size:
            T = float(reached.mean())
            ax.axvline(T, color=line.get_color(), ls=":", lw=0.8)
    ax.set_yscale("log")
    ax.set_xlabel("t")
    ax.set_ylabel("|Delta KE|")
    ax.set_title(title)
    ax.legend(fontsize=8)
    return _save(fig, path)


def rates_vs_sqrt_m(points: Mapping[float, Sequence[tuple[float, float, float]]],
                    fits: Mapping[float, FormFit | None], path: str | Path, title: str,
                    model: Mapping[float, tuple[float, float]] | None = None,
                    references: Mapping[float, float] | None = None) -> Path:
    """Per ensemble: direct rates (m, mean, std) against sqrt(m) with the linear fit.

    ``model`` puts the model's rate at sqrt(m) = 0 (filled square), ``references``
    the paper's extrapolated value there (open diamond).
    """
    fig, ax = plt.subplots(figsize=(6.4, 4.2))
    for i, (ens, pts) in enumerate(sorted(points.items())):
        color = f"C{i}"
        pts = sorted(pts)
        x = np.sqrt([p[0] for p in pts])
        ax.errorbar(x, [p[1] for p in pts], yerr=[p[2] for p in pts], fmt="o", color=color,
                    capsize=3, label=f"direct, E_b(0)={ens:g}E")
        fit = fits.get(ens)
        if fit is not None:
            xs = np.linspace(0, x.max() * 1.05, 50)
            ax.plot(xs, fit.params["c"] + fit.params["b"] * xs, color=color, lw=1,
                    label=f"fit: {fit.params['c']:.2e} +- {fit.errors['c']:.1e} at m=0")
        if model and ens in model:
            ax.errorbar([0], [model[ens][0]], yerr=[model[ens][1]], fmt="s", color=color,
                        capsize=3, label=f"model, E_b(0)={ens:g}E")
        if references and ens in references:
            ax.plot([0], [references[ens]], "D", mfc="none", color=color, ms=8,
                    label=f"paper m->0, E_b(0)={ens:g}E")
    ax.set_xlabel("sqrt(m)")
    ax.set_ylabel("equilibration rate (per unit time)")
    ax.set_title(title)
    ax.axhline(0, color="k", lw=0.5)
    ax.legend(fontsize=7)
    return _save(fig, path)


def level_set_portrait(grid: Mapping[str, object], trajectories: Sequence[tuple[np.ndarray, ...]],
                       path: str | Path, title: str,
                       episodes: Sequence[Sequence[tuple[int, int]]] | None = None) -> Path:
    """Bar trajectories ``(t, y, v, E_b)`` over the level lines in ``grid`` (see portrait.py).

    ``episodes`` (per trajectory, sample intervals) marks captures (triangle up) and
    releases (triangle down).
    """
    fig = plt.figure(figsize=(9, 4.6))
    ax = fig.add_axes([0.07, 0.12, 0.55, 0.78])
    Y, V = grid["Y"], grid["V"]
    colors = ["tab:blue", "tab:red", "tab:purple", "tab:orange"]
    for i, (name, Z) in enumerate(grid["invariants"].items()):
        ax.contour(Y, V, Z, levels=14, colors=colors[i % len(colors)], linewidths=0.6)
        ax.plot([], [], color=colors[i % len(colors)], lw=0.8, label=f"J_{name}")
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
    ax.set_xlabel("y (bar position)")
    ax.set_ylabel("v (bar velocity)")
    ax.set_title(title, fontsize=10)
    ax.legend(fontsize=7, loc="upper right")
    ax2 = fig.add_axes([0.7, 0.12, 0.27, 0.78])
    for t, _y, _v, eb in trajectories:
        ax2.plot(t, eb, lw=0.7)
    ax2.set_xlabel("t")
    ax2.set_ylabel("E_b(t)")
    return _save(fig, path, dpi=130, tight=False)
