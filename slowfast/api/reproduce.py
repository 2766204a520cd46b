"""``slowfast.reproduce``: every experiment the installed plugins declare, and a report.

.. code-block:: python

    import slowfast

    rep = slowfast.reproduce(systems=["rob"], members=200, runs=2, out_dir="repro")
    rep.rows()                       # one rate per (system, method, m, ensemble)
    rep.write_report("repro")        # report.md, <system>_rates.json, the figures

The experiments' cases run as one sweep (:mod:`slowfast.sweeps`), each finished run
stored at once so that an interrupted reproduction resumes where it stopped. The quick
sizes (the default) finish in minutes; ``full`` uses the published sizes and every mass.
"""

from __future__ import annotations

import contextlib
import time
from collections.abc import Sequence
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import TYPE_CHECKING

from .. import arguments as A  # noqa: N812
from ..errors import ParameterError
from .cluster import default_workers, sweep_cluster, sweep_store
from .runs import check_lane_width, lanes_kernel_name, progress_enabled
from .systems import as_bound, registry

if TYPE_CHECKING:
    from ..analysis.results import RunSet
    from ..report.plan import Case
    from ..spec.experiments import Experiment

#: the size overrides, as the arguments of :func:`reproduce` name them
SIZES = ("members", "runs", "model_members", "model_runs")


@dataclass
class Reproduction:
    """The runs of every declared experiment: one :class:`RunSet` per case."""

    experiments: list[Experiment]
    results: dict[Case, RunSet]
    quick: bool = True
    seed: int = 1
    #: the lane width asked for (``None``: one member at a time), and which systems use it
    lanes: int | None = None
    lanes_by_system: dict[str, int | None] = field(default_factory=dict)
    overrides: dict[str, int] = field(default_factory=dict)
    dashboard: str | None = None
    #: when the work started (:func:`time.perf_counter`), for the report's wall time
    started: float = field(default_factory=time.perf_counter)
    #: the wall time of the whole reproduction, set by :meth:`write_report`
    wall_s: float = float("nan")

    def rows(self) -> list[dict[str, object]]:
        """One row per case: system, method, m, ensemble, rate (mean over runs),
        ``rate_err`` its standard error of the mean, runs and members."""
        return [{"system": c.system, "method": c.method, "m": c.m, "ensemble": c.ensemble,
                 "rate": rs.rate, "rate_err": rs.rate_err, "runs": rs.delta_ke.shape[0],
                 "members": c.members} for c, rs in self.results.items()]

    def write_report(self, out_dir: str | Path, *, portraits: bool = True,
                     driven: bool = True, progress: bool | None = None) -> Path:
        """Write ``report.md`` (each number beside the published one),
        ``<system>_rates.json`` and the PNG figures into ``out_dir``; ``portraits``: the
        level-set portraits (direct bar trajectories); ``driven``: also run the
        driven-wall experiments the plugins declare, with their rows, files and figures.
        Returns the report's path."""
        from ..report import figures
        from ..report.compare import system_report
        from ..report.markdown import write_report
        from ..report.portrait import bar_trajectories, free_episodes, invariant_grid
        from ..spec import LeakyCapture
        from .drive_report import driven_section

        out = Path(out_dir)
        reg = registry()
        reports = []
        for e in self.experiments:
            system = reg.get(e.system)
            rep = system_report(system, self.results, out, e.references, e.extrapolate)
            if e.note:
                rep.notes.append(f"Expected: {e.note}.")
            if self.lanes and system.table is not None:
                rep.notes.append(f"Direct runs with lanes (K = {self.lanes})."
                                 if self.lanes_by_system.get(e.system) else
                                 "Direct runs one member at a time: its kernel has no lanes "
                                 "version.")
            if e.portrait_m and system.table is not None and portraits:
                p = system.resolve()
                traj = bar_trajectories(system, p, e.portrait_m, e.ensembles, e.portrait_t,
                                        n_t=int(max(4000, 100 * e.portrait_t)), seed=self.seed)
                # captures show as free-bar episodes; only leaky systems have them
                marks = ([free_episodes(t, eb) for t, _y, _v, eb in traj]
                         if any(isinstance(r, LeakyCapture) for r in system.rules) else None)
                rep.figures.append(figures.level_set_portrait(
                    invariant_grid(system, p), traj, out / f"{system.name}_level_sets.png",
                    f"{system.name}: direct bar trajectories, m = {e.portrait_m:g}, over level "
                    "lines of the piecewise invariants", marks))
            reports.append(rep)
        drives = (driven_section(self.experiments, self.quick, self.seed, out,
                                 progress_enabled(progress)) if driven else [])
        from .. import __version__

        self.wall_s = time.perf_counter() - self.started
        sizes = "".join(f" --{k.replace('_', '-')} {v}" for k, v in self.overrides.items())
        sizes += f" --lanes {self.lanes}" if self.lanes else ""
        pre = [f"slowfast {__version__}, `slowfast reproduce "
               f"{'--quick' if self.quick else '--full'}{sizes}`, "
               f"seed {self.seed}, wall time {self.wall_s:.0f} s. Rates are per unit time (the "
               "paper's definition: minus the least-squares slope of ln|Delta KE| on [0, T]); "
               "'rate × bar period' tests the reading that some published rates are per bar "
               "period. The published numbers are printed beside ours, never used."]
        return write_report(reports, out / "report.md", "Reproduction report", pre, drives)


def experiments(systems: Sequence[str] | None = None) -> list[Experiment]:
    """The declared experiments of ``systems`` (default: every system that declares one);
    an empty or repeated name, or one without experiments, is a one-line error."""
    exps = list(registry().experiments)
    if systems is None:
        return exps
    # strict: an empty or repeated entry is a typo, not a request
    wanted = set(A.distinct("systems", list(systems), key=str))
    if not wanted:
        raise ParameterError(f"{A.arg('systems')} names no system")
    unknown = wanted - {e.system for e in exps}
    if unknown:
        raise ParameterError(f"{A.arg('systems')}: no experiments declared for "
                             f"{sorted(unknown)}; available: {sorted(e.system for e in exps)}")
    return [e for e in exps if e.system in wanted]


def reproduce(systems: Sequence[str] | None = None, *, full: bool = False,
              members: int | None = None, runs: int | None = None,
              model_members: int | None = None, model_runs: int | None = None,
              seed: int = 1, lanes: int | None = None, max_events: float | None = None,
              out_dir: str | Path | None = None, store: str | Path | None = None,
              scheduler: str | None = None, workers: int | None = None, local: bool = False,
              dashboard: bool = False, connect_timeout: float = 10.0,
              progress: bool | None = None) -> Reproduction:
    """Run every experiment the plugins declare for ``systems`` (default: all of them).

    ``full``: the published ensemble sizes and every mass (hours), else the quick sizes.
    ``members``, ``runs``, ``model_members``, ``model_runs`` override every experiment's
    sizes (the report says so). ``lanes``: the direct runs use the lanes version of that
    width where the system's kernel has one. ``max_events``: the budget of each case,
    checked before any work. ``out_dir``: where :meth:`Reproduction.write_report` will
    write, checked before any work, and the store's default parent (``out_dir/store``);
    ``store`` keeps every finished run (default: that, else a temporary directory).
    ``scheduler``, ``workers``, ``local``, ``dashboard``, ``connect_timeout``: where the
    sweep runs, as for :func:`slowfast.compare`.
    """
    from ..report.compare import run_cases
    from ..report.plan import experiment_cases
    from .budget import check_case

    reg = registry()
    exps = experiments(systems)
    quick = not full
    if out_dir is not None:
        from ..io import check_directory

        check_directory(out_dir, A.arg("out_dir"),
                        ("report.md", *(f"{e.system}_rates.json" for e in exps)))
    started = time.perf_counter()
    given = dict(zip(SIZES, (members, runs, model_members, model_runs), strict=True))
    overrides = {k: A.integer(k, v) for k, v in given.items() if v is not None}
    seed = A.integer("seed", seed, low=0)
    width = check_lane_width(lanes)
    by_system = {e.system: width if width and reg.get(e.system).table is not None
                 and lanes_kernel_name(as_bound(reg.get(e.system))) else None for e in exps}
    sized = [replace(e, quick=replace(e.quick, **overrides), full=replace(e.full, **overrides))
             for e in exps]
    cases = [c for e in sized for c in experiment_cases(
        e, quick, seed, reg.get(e.system).table is not None, by_system[e.system])]
    for c in cases:  # each case as its own command would be, before any work
        check_case(c, max_events)
    workers = default_workers(workers)
    with contextlib.ExitStack() as stack:
        cluster = stack.enter_context(sweep_cluster(
            scheduler, workers=workers, local=local, dashboard=dashboard,
            connect_timeout=connect_timeout))
        store = sweep_store(stack, store, out_dir)
        if out_dir is not None:
            Path(out_dir).mkdir(parents=True, exist_ok=True)
        results = run_cases(cases, store, scheduler=cluster.scheduler, workers=workers,
                            local=local, progress=progress_enabled(progress))
    return Reproduction(exps, results, quick, seed, width, by_system, overrides,
                        cluster.dashboard, started)


__all__ = ["Reproduction", "experiments", "reproduce"]
