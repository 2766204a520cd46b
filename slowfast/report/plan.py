"""Which runs a comparison or a reproduction needs, as sweep tasks.

A :class:`Case` is one (system, method, m, ensemble) with its ensemble size; it
expands into one :class:`~slowfast.sweeps.Task` per run. Model and direct cases
of the same ensemble share the seed, so their bars start from the same draws.
"""

from __future__ import annotations

from dataclasses import dataclass, field

from ..spec.experiments import Experiment
from ..sweeps import Task


@dataclass(frozen=True)
class Case:
    system: str
    method: str  # "model" | "direct"
    ensemble: float
    members: int
    runs: int
    t_max: float
    seed: int = 1
    m: float | None = None
    params: dict = field(default_factory=dict, compare=False, hash=False)
    sample_dt: float | None = None
    lanes: int | None = None  # direct: the kernel's lanes version of this width

    @property
    def label(self) -> str:
        mass = "" if self.m is None else f"-m{self.m:g}"
        return f"{self.system}-{self.method}{mass}-Eb{self.ensemble:g}"

    def tasks(self) -> list[Task]:
        common = dict(system=self.system, ensemble=self.ensemble, members=self.members,
                      runs=self.runs, seed=self.seed, t_max=self.t_max,
                      params=dict(sorted(self.params.items())), sample_dt=self.sample_dt)
        if self.method == "model":
            fn = "slowfast.report.runs:model_run"
        else:
            fn = "slowfast.report.runs:direct_run"
            common["m"] = self.m
            if self.lanes:  # only when asked: a plain run keeps its task key
                common["lanes"] = self.lanes
        return [Task(fn, {**common, "run": r}, label=f"{self.label}-r{r}")
                for r in range(self.runs)]


def comparison_cases(system: str, masses, ensembles, *, members: int, runs: int,
                     model_members: int, model_runs: int, t_max: float,
                     model_t_max: float | None = None, seed: int = 1, params=None,
                     model: bool = True, direct: bool = True,
                     sample_dt: float | None = None, lanes: int | None = None) -> list[Case]:
    params = dict(params or {})
    cases = []
    for e in ensembles:
        if model:
            cases.append(Case(system, "model", e, model_members, model_runs,
                              model_t_max or t_max, seed, None, params, sample_dt))
        if direct:
            cases += [Case(system, "direct", e, members, runs, t_max, seed, m, params, sample_dt,
                           lanes) for m in masses]
    return cases


def experiment_cases(exp: Experiment, quick: bool, seed: int = 1, has_table: bool = True,
                     lanes: int | None = None) -> list[Case]:
    s = exp.sizes(quick)
    t_max = (exp.quick_t_max or exp.t_max) if quick else exp.t_max
    model_t = exp.model_t_max or t_max
    return comparison_cases(
        exp.system, exp.mass_list(quick), exp.ensembles, members=s.members, runs=s.runs,
        model_members=s.model_members, model_runs=s.model_runs, t_max=t_max,
        model_t_max=model_t, seed=seed, model=exp.model, direct=has_table,
        sample_dt=max(t_max, model_t) / 1500 if max(t_max, model_t) > 200 else None,
        lanes=lanes)
