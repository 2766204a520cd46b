"""``slowfast.scan``: what moves the model's equilibration rate, one thing at a time.

.. code-block:: python

    import slowfast

    sc = slowfast.scan("rob", vary={"phase": ["random"], "k": [60, 100]}, members=500,
                       runs=3, t_max=20, local=True)
    for row in sc.rows:
        print(row["variant"], row["ensemble"], row["rate_mean"], row["rate_sem"])

Each variant changes one convention of the model (``phase``, ``initial``, ``dt``,
``bar_phase``), of the rate estimator (``threshold``, ``fit_start``) or one parameter
(:mod:`slowfast.report.scan`); every variant runs the same seeds, as one sweep whose runs
are stored at once (an interrupted scan resumes where it stopped).
"""

from __future__ import annotations

import contextlib
import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING

from .. import arguments as A  # noqa: N812
from ..errors import ParameterError
from .cluster import default_workers, sweep_cluster, sweep_store
from .compare import SPREAD
from .runs import _check_conventions, progress_enabled
from .systems import BoundSystem, as_bound, installed, overrides, registry

if TYPE_CHECKING:
    from ..spec import System


@dataclass
class Scan:
    """The rate of every variant and ensemble: ``rows`` of mean over runs, its standard
    error ``rate_sem``, the spread ``rate_std``, the runs with a rate, whether a rate is
    reported, the log-fit rate, the mean fit window end ``fit_T`` and the per-run rates."""

    system: str
    members: int
    runs: int
    rows: list[dict[str, object]] = field(default_factory=list)
    dashboard: str | None = None

    def to_json(self, path: str | Path) -> Path:
        """Write :attr:`rows` to ``path`` atomically (:func:`slowfast.io.write_json`)."""
        from ..io import write_json

        return write_json(path, self.rows, indent=2)


def scan(system: BoundSystem | System | str, *, params: Mapping[str, float] | None = None,
         vary: Mapping[str, Sequence[object]] | None = None,
         ensembles: Sequence[float] = (0.9, 0.1), members: int = 3000, runs: int = 5,
         t_max: float = 60.0, seed: int = 1, max_events: float | None = None,
         out_dir: str | Path | None = None, store: str | Path | None = None,
         scheduler: str | None = None, workers: int | None = None, local: bool = False,
         dashboard: bool = False, connect_timeout: float = 10.0,
         progress: bool | None = None) -> Scan:
    """The model's rate of ``system`` for the baseline and every value in ``vary``
    (``{key: [values]}``, each key a convention or a parameter), per ensemble.

    ``params``: parameters of every variant (a :class:`BoundSystem` brings those that
    differ from the defaults). ``members``, ``runs``, ``t_max``, ``seed`` size each
    variant's runs; ``max_events``: the budget of model steps of each variant, checked
    before any work. ``out_dir``: where ``<system>_scan.json`` will be written, checked
    before any work and the store's default parent (``out_dir/store``); ``store`` keeps
    every finished run (default: that, else a temporary directory). ``scheduler``,
    ``workers``, ``local``, ``dashboard``, ``connect_timeout``: where the sweep runs, as
    for :func:`slowfast.compare`.
    """
    from ..report.aggregate import runset
    from ..report.scan import FIT_KEYS, variant_tasks, variants
    from ..sweeps import Store, run_sweep

    members, runs = A.integer("members", members), A.integer("runs", runs)
    t_max, seed = A.positive("t_max", t_max), A.integer("seed", seed, low=0)
    if isinstance(system, str):
        spec, given = registry().get(system), {}
    else:  # the tasks rebuild the system by name: it must be installed
        bound = as_bound(system)
        installed(bound)
        spec, given = bound.spec, overrides(bound) if isinstance(system, BoundSystem) else {}
    params = {**given, **dict(params or {})}
    spec.resolve(params)
    checked = {key: _values(key, values) for key, values in dict(vary or {}).items()}
    ens = tuple(ensembles)
    for e in ens:  # the API's check: a subnormal fraction is refused as in model
        A.open_interval("ensembles", e, 0.0, 1.0)
    vs = variants(spec, checked, ens)
    for v in vs:  # each value checked now: a bad one would fail only after a compile
        _check_variant(spec, params, v, t_max)
    _check_budget(spec, params, vs, members, runs, t_max, max_events)
    if out_dir is not None:
        from ..io import check_directory

        check_directory(out_dir, A.arg("out_dir"), (f"{spec.name}_scan.json",))
    plan = {v: variant_tasks(spec.name, v, members, runs, t_max, seed, params) for v in vs}
    workers = default_workers(workers)
    with contextlib.ExitStack() as stack:
        with sweep_cluster(scheduler, workers=workers, local=local, dashboard=dashboard,
                           connect_timeout=connect_timeout) as cluster:
            kept = Store(sweep_store(stack, store, out_dir))
            run_sweep([t for ts in plan.values() for t in ts], kept, scheduler=cluster.scheduler,
                      workers=workers, local=local, progress=progress_enabled(progress))
        rows = []
        for v, ts in plan.items():
            fit = {v.key: float(v.value)} if v.key in FIT_KEYS else {}  # else runset's defaults
            rs = runset([kept.get(t) for t in ts], **fit)
            rows.append({"variant": v.label, "ensemble": v.ensemble, "rate_mean": rs.rate_mean,
                         "rate_sem": rs.rate_sem, **{k: getattr(rs, k) for k in SPREAD},
                         "fit_T": float(sum(rs.fit_T) / len(rs.fit_T)),
                         "rates": [float(x) for x in rs.rates]})
    return Scan(spec.name, members, runs, rows, cluster.dashboard)


def _values(key: str, values: Sequence[object]) -> list[str]:
    """The values of one varied key as text (how the tasks store them), checked: numbers
    for parameters, ``dt``, ``threshold`` and ``fit_start``; none given twice."""
    label = f"{A.arg('vary')} {key}"
    vals = [str(v) for v in values]
    if not vals:
        raise ParameterError(f"{label} is empty")
    if key in ("phase", "initial", "bar_phase"):
        A.distinct(label, vals, key=_convention_value)
        return vals
    for v in vals:
        try:
            x = float(v)
        except ValueError:
            raise ParameterError(f"{label}={v}: the value must be a number") from None
        if not math.isfinite(x):
            raise ParameterError(f"{label}={v}: the value must be a finite number")
    A.distinct(label, vals)
    return vals


def _check_budget(system, params: dict, vs, members: int, runs: int, t_max: float,
                  max_events: float | None) -> None:
    """Every variant's model steps (per ensemble, all its runs) within the budget before
    any work."""
    from . import budget
    from .systems import system as bind

    base = bind(system, **params)
    for v in vs:
        bound = bind(system, **{**params, v.key: v.value}) if v.key and v.key in {
            p.name for p in system.parameters} else base
        dt = float(v.value) if v.key == "dt" else None
        try:
            budget.check_model(bound, dt, members, runs, t_max, max_events)
        except ParameterError as exc:
            raise ParameterError(f"{A.arg('vary')} {v.label}: {exc}" if v.key
                                 else str(exc)) from None


def _convention_value(text: str) -> object:
    """A convention's value as the model reads it: ``0.5`` and ``0.50`` are one phase."""
    try:
        return float(text)
    except ValueError:
        return text


def _check_variant(system, params: dict, v, t_max: float) -> None:
    from ..report.scan import FIT_KEYS, MODEL_KEYS

    if not v.key:
        return
    conv: dict = {"phase": "synchronised", "initial": "volume", "dt": None,
                  "bar_phase": "uniform"}
    try:
        if v.key in MODEL_KEYS:
            conv[v.key] = v.value
            if v.key == "dt":
                A.positive("dt", v.value, high=t_max)
            _check_conventions(**conv)
        elif v.key == "threshold":
            A.positive("threshold", v.value)
        elif v.key == "fit_start" and not 0 <= A.non_negative("fit_start", v.value) < t_max:
            raise ParameterError(f"must be below {A.arg('t_max')} = {t_max:g}")
        elif v.key not in FIT_KEYS:
            system.resolve({**params, v.key: v.value})
    except ParameterError as exc:
        raise ParameterError(f"{A.arg('vary')} {v.key}={v.value}: {exc}") from None


__all__ = ["Scan", "scan"]
