"""``slowfast.compare``: the model and the direct simulation on the same ensembles and seeds.

Every (method, m, ensemble) is a :class:`~slowfast.report.plan.Case` whose runs are
sweep tasks (:mod:`slowfast.sweeps`): they run in this process, on a local dask
cluster or on an existing scheduler, and each finished run is stored at once under
``store`` so that an interrupted comparison resumes where it stopped.
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from .. import arguments as A  # noqa: N812
from ..errors import ParameterError
from .cluster import default_workers, sweep_cluster, sweep_store
from .runs import check_lanes, progress_enabled
from .systems import BoundSystem, as_bound, installed, overrides, registry

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..analysis.results import RunSet
    from ..report.plan import Case
    from ..spec import System
    from ..spec.experiments import Experiment, Reference


#: what a row of rates gives after the rate and its s.e.m., as :class:`RunSet` names it
SPREAD = ("rate_std", "rate_runs", "rate_status", "rate_flag", "rate_bound", "rate_logfit",
          "rate_logfit_sem")


@dataclass
class Comparison:
    """Rates of both methods for one system: one :class:`RunSet` per (method, m, ensemble)."""

    system: BoundSystem
    results: dict[Case, RunSet]
    references: tuple[Reference, ...] = ()
    extrapolate: bool = True
    dashboard: str | None = None
    notes: list[str] = field(default_factory=list)

    @property
    def ensembles(self) -> list[float]:
        return sorted({c.ensemble for c in self.results})

    @property
    def masses(self) -> list[float]:
        return sorted({c.m for c in self.results if c.m is not None}, reverse=True)

    def model(self, ensemble: float) -> RunSet:
        """The model's result for ``E_b(0) = ensemble * E``."""
        return self._one("model", None, ensemble)

    def direct(self, m: float, ensemble: float) -> RunSet:
        """The direct simulation's result at mass ratio ``m``."""
        return self._one("direct", m, ensemble)

    def _one(self, method: str, m: float | None, ensemble: float) -> RunSet:
        for c, rs in self.results.items():
            if (c.method == method and math.isclose(c.ensemble, ensemble)
                    and (m is None or (c.m is not None and math.isclose(c.m, m)))):
                return rs
        raise KeyError(f"no {method} result for m={m}, ensemble={ensemble}")

    def rows(self) -> list[dict[str, object]]:
        """One row per result: method, m, ensemble, rate (mean over runs), ``rate_sem`` its
        standard error of the mean, ``rate_std`` the spread over runs, ``rate_runs`` the
        runs with a rate, ``rate_status``/``rate_flag``/``rate_bound`` whether a rate is
        reported (:mod:`slowfast.analysis.rates`), ``rate_logfit`` and its s.e.m., sizes;
        ``rate_err`` is an alias of ``rate_sem``."""
        return [{"method": c.method, "m": c.m, "ensemble": c.ensemble, "rate": rs.rate,
                 "rate_sem": rs.rate_sem, "rate_err": rs.rate_sem,
                 **{k: getattr(rs, k) for k in SPREAD}, "runs": rs.delta_ke.shape[0],
                 "members": c.members}
                for c, rs in sorted(self.results.items(), key=lambda kv: _order(kv[0]))]

    def plot(self, ensemble: float | None = None, ax: Axes | None = None) -> Axes:
        """``|Delta KE|(t)`` of the model and of every mass for one ensemble, on ``ax``."""
        from ..report.figures import plot_delta_ke

        ens = self.ensembles[0] if ensemble is None else ensemble
        rss = [rs for c, rs in sorted(self.results.items(), key=lambda kv: _order(kv[0]))
               if math.isclose(c.ensemble, ens)]
        return plot_delta_ke(rss, ax=ax, title=f"{self.system.name}: E_b(0) = {ens:g} E")

    def write_report(self, out_dir: str | Path, title: str | None = None) -> list[Path]:
        """Write ``report.md``, ``<system>_rates.json`` and the PNG figures into
        ``out_dir`` (created if missing); return their paths, the report first."""
        from ..report.compare import system_report
        from ..report.markdown import write_report

        out = Path(out_dir)
        rep = system_report(self.system.spec, self.results, out, self.references,
                            self.extrapolate, self.system.params)
        rep.notes.extend(self.notes)
        md = write_report([rep], out / "report.md",
                          title or f"slowfast compare {self.system.name}")
        return [md, out / f"{self.system.name}_rates.json", *rep.figures]


def _order(c: Case) -> tuple:
    return (c.ensemble, c.method != "model", -(c.m or 0.0))


def experiment(name: str) -> Experiment | None:
    """The published experiment a plugin declares for system ``name``, if any."""
    return next((e for e in registry().experiments if e.system == name), None)


def compare(system: BoundSystem | System | str, *, masses: Sequence[float] | None = None,
            ensembles: Sequence[float] = (0.9, 0.1), members: int = 1000, runs: int = 3,
            model_members: int = 4000, model_runs: int = 5, t_max: float | None = None,
            model_t_max: float | None = None, seed: int = 1,
            store: str | Path | None = None, scheduler: str | None = None,
            workers: int | None = None, local: bool = False, dashboard: bool = False,
            connect_timeout: float = 10.0, lanes: int | None = None,
            max_events: float | None = None, progress: bool | None = None) -> Comparison:
    """Model and direct simulation of ``system`` for every ensemble and mass ratio.

    ``masses`` defaults to the plugin's published ones (else 1e-4, 1e-5), ``t_max`` to
    its experiment's (else 60). ``members``/``runs`` size each direct case,
    ``model_members``/``model_runs`` the model's. ``store``: a directory keeping every
    finished run (default: a temporary one, removed afterwards). ``scheduler``: an
    existing dask scheduler (checked within ``connect_timeout`` s); ``local``: no dask;
    otherwise a local cluster of ``workers`` processes (default: one per core), with
    its dashboard link logged if ``dashboard``. ``lanes``: the direct runs use the
    kernel's lanes version of that width (:func:`slowfast.direct_runs`). ``max_events``:
    the budget of events over every direct and model run, checked before any work
    (:mod:`slowfast.api.budget`).
    """
    from ..report.compare import run_cases
    from ..report.plan import comparison_cases

    bound = as_bound(system)
    name = installed(bound)
    exp = experiment(name)
    if masses is not None and not bound.has_table:
        raise ParameterError(f"system {name!r} has no billiard table: {A.arg('masses')} "
                             "cannot be simulated directly")
    if masses is None:
        masses = exp.masses if exp is not None and exp.masses else (1e-4, 1e-5)
    masses = _values("masses", masses)
    ensembles = _values("ensembles", ensembles)
    sizes = {k: A.integer(k, v) for k, v in (("members", members), ("runs", runs),
                                              ("model_members", model_members),
                                              ("model_runs", model_runs))}
    t_max = A.positive("t_max", t_max if t_max is not None else (exp.t_max if exp else 60.0))
    if model_t_max is not None:
        model_t_max = A.positive("model_t_max", model_t_max)
    elif exp is not None:
        model_t_max = exp.model_t_max
    seed = A.integer("seed", seed, low=0)
    workers = A.integer("workers", default_workers(workers))
    lanes = check_lanes(lanes, bound)
    from .budget import check_comparison

    check_comparison(bound, masses, len(ensembles), sizes["members"], sizes["runs"], t_max,
                     sizes["model_members"], sizes["model_runs"], model_t_max, max_events)
    cases = comparison_cases(
        name, masses, ensembles, **sizes, t_max=t_max, model_t_max=model_t_max, seed=seed,
        params=overrides(bound), direct=bound.has_table,
        # long runs: about 1500 samples, not one per eighth of a bar period
        sample_dt=t_max / 1500 if t_max > 200 else None, lanes=lanes)
    with contextlib.ExitStack() as stack:
        store = sweep_store(stack, store)
        cluster = stack.enter_context(sweep_cluster(
            scheduler, workers=workers, local=local, dashboard=dashboard,
            connect_timeout=connect_timeout))
        results = run_cases(cases, store, scheduler=cluster.scheduler, workers=workers,
                            local=local, progress=progress_enabled(progress))
    cmp = Comparison(bound, results, exp.references if exp else (), True, cluster.dashboard)
    if not bound.has_table:
        cmp.notes.append(f"{name} has no billiard table: model only.")
    return cmp


def _values(name: str, values: Sequence[float]) -> tuple[float, ...]:
    vals = tuple(values)
    if not vals:
        raise ParameterError(f"{A.arg(name)} is empty")
    return tuple(A.distinct(name, [A.open_interval(name, v, 0.0, 1.0) for v in vals]))
