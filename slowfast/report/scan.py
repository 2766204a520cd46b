"""One-at-a-time sensitivity scans of the model's rate.

Starting from a baseline (the defaults), each ``--vary KEY=V1,V2`` changes one
thing: a convention of the model (``phase``, ``initial``, ``dt``), of the rate
estimator (``threshold``, ``fit_start``), or a system parameter. Every variant
runs the same seeds, so differences are the variant's effect plus run-to-run
noise (reported as the spread over runs). This is how the report explains which
conventions move a published number; nothing here is fitted to one.
"""

from __future__ import annotations

from dataclasses import dataclass

from ..errors import ParameterError
from ..sweeps import Task

MODEL_KEYS = ("phase", "initial", "dt", "bar_phase")
FIT_KEYS = ("threshold", "fit_start")


@dataclass(frozen=True)
class Variant:
    key: str  # "" for the baseline
    value: object
    ensemble: float

    @property
    def label(self) -> str:
        return "baseline" if not self.key else f"{self.key}={self.value}"


def variants(system, vary: dict[str, list[str]], ensembles) -> list[Variant]:
    names = {p.name for p in system.parameters}
    out = [Variant("", None, e) for e in ensembles]
    for key, values in vary.items():
        if key not in MODEL_KEYS + FIT_KEYS and key not in names:
            known = ", ".join(MODEL_KEYS + FIT_KEYS)
            raise ParameterError(f"--vary {key}: not a convention ({known}) nor a parameter "
                                 f"of {system.name} ({', '.join(sorted(names))})")
        for raw in values:
            val: object = raw if key in ("phase", "initial", "bar_phase") else float(raw)
            out += [Variant(key, val, e) for e in ensembles]
    return out


def variant_tasks(system_name: str, v: Variant, members: int, runs: int, t_max: float,
                  seed: int, params: dict) -> list[Task]:
    kw: dict = dict(system=system_name, ensemble=v.ensemble, members=members, runs=runs,
                    seed=seed, t_max=t_max, params=dict(params))
    if v.key in MODEL_KEYS:
        kw[v.key] = v.value
    elif v.key and v.key not in FIT_KEYS:
        kw["params"] = {**params, v.key: v.value}
    return [Task("slowfast.report.runs:model_run", {**kw, "run": r},
                 label=f"{system_name}-scan-r{r}") for r in range(runs)]
