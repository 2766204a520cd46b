"""The driven experiments of ``slowfast reproduce``: what plugins declare as :class:`Drive`.

Each :class:`~slowfast.spec.experiments.Drive` is run with the methods it names
(through :func:`~slowfast.api.runs.drive_runs` and :func:`~slowfast.api.runs.drive_theory`)
and gives a row of the report's "Driven walls" table, a stored result
(``<system>_driven_<i>.nc`` / ``.json``) and a figure of ``<ln(E_p/E_p(0))>(t)`` with the
theory's slope.
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

from ..errors import ParameterError
from ..io import write_json
from ..spec.experiments import Drive, Experiment

RATE_KEYS = ("log_energy_rate", "mean_energy_rate", "variance_rate")


@dataclass
class DriveRow:
    system: str
    motion: str
    method: str
    members: int = 0
    runs: int = 0
    t_max: float = float("nan")
    rates: dict[str, float] = field(default_factory=dict)
    errors: dict[str, float] = field(default_factory=dict)
    reference: float | None = None
    note: str = ""
    wall_s: float = 0.0

    def as_dict(self) -> dict[str, object]:
        d = {k: v for k, v in self.__dict__.items() if k not in ("rates", "errors")}
        for k in RATE_KEYS:
            d[k] = self.rates.get(k, float("nan"))
            # the standard error of the mean over runs; ``_err`` is its older name
            d[f"{k}_sem"] = d[f"{k}_err"] = self.errors.get(k, float("nan"))
        return {k: None if isinstance(v, float) and not math.isfinite(v) else v
                for k, v in d.items()}


def run_drive(system: str, drive: Drive, index: int, quick: bool, seed: int, out: Path,
              progress: bool = False) -> tuple[list[DriveRow], list]:
    """Every method of one declared driven experiment: rows and results."""
    from .runs import drive_runs, drive_theory

    rows: list[DriveRow] = []
    results = []
    for method in drive.methods:
        t0 = time.perf_counter()
        row = DriveRow(system, drive.motion, method, reference=drive.reference)
        if method == "theory":
            try:
                res = drive_theory(system, motion=drive.motion, period=drive.period)
            except ParameterError as exc:
                row.note = str(exc)
                rows.append(row)
                continue
            res.to_json(out / f"{system}_driven_{index}_theory.json")
        else:
            direct = method == "direct"
            members, runs, t_max = (drive.direct_sizes if direct else drive.sizes)(quick)
            res = drive_runs(system, motion=drive.motion, members=members, runs=runs,
                             t_max=t_max, seed=seed, period=drive.period, progress=progress,
                             **(dict(method="direct", epsilon=drive.epsilon,
                                     stop_ratio=drive.stop_ratio) if direct else {}))
            res.to_netcdf(out / f"{system}_driven_{index}_{method}.nc")
            row.members, row.runs, row.t_max = members, runs, t_max
            row.errors = {k: getattr(res, f"{k}_sem") for k in RATE_KEYS}
            if direct:
                row.note = (f"epsilon {drive.epsilon:g}, stop ratio "
                            f"{float(res.attrs['stop_ratio']):.3g} "
                            f"({int(res.attrs['count_stopped_members'])} stopped; fits end at "
                            f"t = {float(res.windows[:, 1].min()):g} or later)")
        row.rates = {k: getattr(res, k) for k in RATE_KEYS}
        results.append(res)
        row.wall_s = time.perf_counter() - t0
        rows.append(row)
    return rows, results


def figure(system: str, drives: Sequence[tuple[Drive, list]], path: Path) -> Path:
    """``<ln(E_p/E_p(0))>(t)`` of every model and direct result, with the theory's ``lambda t``
    dashed."""
    from matplotlib.figure import Figure

    from ..driven.results import DriveSet, DriveTheory

    fig = Figure(figsize=(6.4, 4.0))
    ax = fig.add_subplot()
    for drive, results in drives:
        th = next((r for r in results if isinstance(r, DriveTheory)), None)
        for rs in results:
            if isinstance(rs, DriveSet):
                ax = rs.plot(ax=ax, label=f"{rs.label}, y = {drive.motion}")
                if th is not None:
                    ax.plot(rs.t, th.log_energy_rate * rs.t, "k--", lw=0.8)
    ax.plot([], [], "k--", lw=0.8, label="theory: lambda t")
    ax.set_title(f"{system}: driven wall, <ln E_p/E_p(0)>(t)")
    ax.legend(fontsize=8)
    from ..io import save_figure

    return save_figure(fig, path, dpi=110, bbox_inches="tight")


def _f(x: float | None, digits: int = 4) -> str:
    return "—" if x is None or not math.isfinite(x) else f"{x:.{digits}g}"


def table(rows: Sequence[DriveRow]) -> list[str]:
    lines = ["| system | motion | method | runs × members, t_max | log_energy_rate | "
             "mean_energy_rate | variance_rate | reference | note |",
             "|---|---|---|---|---|---|---|---|---|"]
    for r in rows:
        size = f"{r.runs} × {r.members}, {r.t_max:g}" if r.runs else "—"
        cells = []
        for k in RATE_KEYS:
            v, e = r.rates.get(k), r.errors.get(k)
            if e is not None and math.isfinite(e):
                cells.append(f"{_f(v)} ± {_f(e, 2)}")
            else:  # the closed form has no error; one run has none either
                cells.append(_f(v) + (" (1 run: no error)" if r.runs == 1 else ""))
        lines.append(f"| {r.system} | `{r.motion}` | {r.method} | {size} | " + " | ".join(cells)
                     + f" | {_f(r.reference)} | {r.note} |")
    return lines


def driven_section(experiments: Sequence[Experiment], quick: bool, seed: int, out: Path,
                   progress: bool = False) -> list[str]:
    """Run every declared driven experiment; the report's markdown lines."""
    rows: list[DriveRow] = []
    figures: list[Path] = []
    for e in experiments:
        if not e.driven:
            continue
        done = []
        for i, drive in enumerate(e.driven):
            r, res = run_drive(e.system, drive, i, quick, seed, out, progress)
            rows += r
            done.append((drive, res))
        write_json(out / f"{e.system}_driven.json",
                   [r.as_dict() for r in rows if r.system == e.system], indent=2)
        if any(any(not hasattr(x, "small_amplitude") for x in res) for _, res in done):
            figures.append(figure(e.system, done, out / f"{e.system}_driven.png"))
    if not rows:
        return []
    lines = ["## Driven walls", "",
             "The slow variable follows the prescribed motion (infinitely heavy bar); rates "
             "per unit time: slopes of <ln E_p>, ln <E_p> and Var(ln E_p), mean over runs ± "
             "its standard error, spread over runs / sqrt(runs) (model, and direct: the "
             "table with its bar moved as prescribed, at the epsilon noted, each run's fits "
             "ending before its first stopped member), closed form where the switches are "
             "scheduled (theory). See docs/explanation/driven.md.", "", *table(rows), ""]
    lines += [f"![{p.stem}]({p.name})" for p in figures]
    notes = [d.note for e in experiments for d in e.driven if d.note]
    lines += ["", *(f"- {n}" for n in notes), ""]
    return lines


__all__ = ["DriveRow", "driven_section", "run_drive"]
