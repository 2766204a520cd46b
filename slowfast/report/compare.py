"""Run a list of cases as one sweep, aggregate them, and write tables and figures.

This is the engine behind ``slowfast compare`` and ``slowfast reproduce``; both go
through :func:`run_cases` (dask sweep with a resumable store) and
:func:`system_report` (rates, m -> 0 fits, figures, and the published numbers a
plugin declared, side by side).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ..analysis.extrapolation import FormFit, compare_forms
from ..analysis.results import RunSet
from ..io import write_json
from ..spec import System
from ..spec.experiments import Reference
from ..sweeps import Store, run_sweep
from . import figures
from .aggregate import runset
from .plan import Case


def run_cases(cases: Sequence[Case], store_dir: str | Path, *, scheduler: str | None = None,
              workers: int = 2, local: bool = False, progress: bool = True,
              threshold: float = 1.0) -> dict[Case, RunSet]:
    """Compute every case's runs (finished runs in the store are reused)."""
    store = Store(store_dir)
    tasks = [t for c in cases for t in c.tasks()]
    run_sweep(tasks, store, scheduler=scheduler, workers=workers, local=local,
              progress=progress)
    return {c: runset([store.get(t) for t in c.tasks()], threshold) for c in cases}


def bar_period(system: System, params: dict) -> float:
    """The bar's period alone on ``U`` (:meth:`slowfast.spec.System.bar_period`; ``2 pi /
    sqrt(k)`` for a spring): the unit of a per-bar-period reading."""
    return system.bar_period(system.resolve(params))


def whole_run_slope(rs: RunSet) -> float:
    """Minus the slope of ln|mean Delta KE| over the whole run (for unreached windows)."""
    z = np.log(np.abs(np.nanmean(rs.delta_ke, axis=0)))
    ok = np.isfinite(z)
    return float(-np.polyfit(rs.t[ok], z[ok], 1)[0]) if ok.sum() > 2 else float("nan")


@dataclass
class Row:
    """One (method, m, ensemble) of a report: ``rate`` is the mean over runs, ``sem`` its
    standard error (the ± of the tables), ``std`` the spread over runs and ``rated`` how
    many runs have a rate (:mod:`slowfast.analysis.uncertainty`). ``rate`` is NaN where
    too few runs reached the fit threshold (``status`` ``"not reached"``, ``bound`` the
    upper bound, ``flag`` in how many runs); ``logfit`` and ``logfit_sem`` are the
    threshold-free log fit's rate and its s.e.m. over runs
    (:mod:`slowfast.analysis.rates`)."""

    method: str
    m: float | None
    ensemble: float
    runs: int
    members: int
    rate: float
    std: float
    fit_T: float
    reached: int
    whole_slope: float
    per_period: float
    paper: Reference | None = None
    wall_s: float = 0.0
    drift: float | None = None
    sem: float = float("nan")
    rated: int = 0
    status: str = "ok"
    flag: str = ""
    bound: float = float("nan")
    logfit: float = float("nan")
    logfit_sem: float = float("nan")

    def as_dict(self) -> dict:
        d = {k: v for k, v in self.__dict__.items() if k != "paper"}
        if self.paper is not None:
            d["paper_rate"], d["paper_err"] = self.paper.rate, self.paper.err
        return {k: (None if isinstance(v, float) and not math.isfinite(v) else v)
                for k, v in d.items()}


@dataclass
class SystemReport:
    system: str
    rows: list[Row]
    fits: dict[float, list[FormFit]] = field(default_factory=dict)
    limits_paper: dict[float, Reference] = field(default_factory=dict)
    figures: list[Path] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)


def _reference(refs: Sequence[Reference], method: str, ensemble: float, m: float | None):
    for r in refs:
        if r.method == method and abs(r.ensemble - ensemble) < 1e-12 and (
                m is None or r.m is None or abs(r.m - m) <= 1e-12 * m):
            return r
    return None


def system_report(system: System, results: dict[Case, RunSet], out_dir: str | Path,
                  references: Sequence[Reference] = (), extrapolate: bool = True,
                  params: dict | None = None) -> SystemReport:
    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    period = bar_period(system, params or {})
    rep = SystemReport(system.name, [])
    mine = {c: rs for c, rs in results.items() if c.system == system.name}
    for c, rs in sorted(mine.items(), key=lambda kv: (kv[0].ensemble, kv[0].method,
                                                      -(kv[0].m or 1.0))):
        n_reached = int(np.sum(rs.reached))
        rate = rs.rate_mean
        rep.rows.append(Row(
            c.method, c.m, c.ensemble, rs.delta_ke.shape[0], c.members, rate, rs.rate_std,
            float(np.nanmean(rs.fit_T)) if n_reached else float("nan"), n_reached,
            whole_run_slope(rs), rate * period,
            _reference(references, c.method, c.ensemble, c.m),
            float(rs.attrs.get("wall_time_s", 0.0)), rs.attrs.get("max_energy_drift"),
            sem=rs.rate_sem, rated=rs.rate_runs, status=rs.rate_status, flag=rs.rate_flag,
            bound=rs.rate_bound, logfit=rs.rate_logfit, logfit_sem=rs.rate_logfit_sem))
    for ens in sorted({c.ensemble for c in mine}):
        rss = [rs for c, rs in mine.items() if c.ensemble == ens]
        rss.sort(key=lambda rs: (rs.attrs.get("method") != "model", -float(rs.attrs.get("m")
                                                                          or 0)))
        rep.figures.append(figures.delta_ke_overlay(
            rss, out / f"{system.name}_delta_ke_Eb{ens:g}.png",
            f"{system.name}: E_b(0) = {ens:g} E"))
        ref = _reference(references, "limit", ens, None)
        if ref is not None:
            rep.limits_paper[ens] = ref
    direct = [r for r in rep.rows if r.method == "direct"]
    if extrapolate and len({r.m for r in direct}) >= 2:
        points, best, model_pts = {}, {}, {}
        for ens in sorted({r.ensemble for r in direct}):
            rows = [r for r in direct if r.ensemble == ens]
            usable = [r for r in rows if math.isfinite(r.rate)]
            # each rate weighted by its standard error of the mean over runs
            points[ens] = [(r.m, r.rate, r.sem) for r in usable]
            if len(usable) >= 2:
                forms = compare_forms(*(np.array(col) for col in zip(*points[ens],
                                                                     strict=True)))
                rep.fits[ens] = forms
                best[ens] = next(f for f in forms if f.name == "c + b sqrt(m)")
            mrow = next((r for r in rep.rows if r.method == "model" and r.ensemble == ens),
                        None)
            if mrow is not None and math.isfinite(mrow.rate):
                model_pts[ens] = (mrow.rate, mrow.sem if math.isfinite(mrow.sem) else 0.0)
        rep.figures.append(figures.rates_vs_sqrt_m(
            points, best, out / f"{system.name}_rates_vs_sqrt_m.png",
            f"{system.name}: equilibration rate against sqrt(m)", model_pts,
            {e: r.rate for e, r in rep.limits_paper.items()}))
    write_json(out / f"{system.name}_rates.json",
               {"system": system.name, "rows": [r.as_dict() for r in rep.rows],
                "bar_period": period,
                "fits": {str(e): [{"form": f.name, "params": f.params, "errors": f.errors,
                                   "chi2": f.chi2, "dof": f.dof, "aic": f.aic} for f in fs]
                         for e, fs in rep.fits.items()}}, indent=2)
    return rep
