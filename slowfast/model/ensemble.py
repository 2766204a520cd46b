"""Independent runs of the model and their equilibration rates.

Run ``i`` uses the ``i``-th generator of ``SeedSequence(seed).spawn(runs)``
(:func:`slowfast.analysis.ensembles.run_generators`), so a seed fixes every number
whatever the thread count. Members are advanced in chunks of sample times and
reduced to ensemble curves at once, so memory does not grow with ``t_max``.
With ``until_fit`` a run stops as soon as its fit window is complete (the first
time ``ln|Delta KE(0)/Delta KE(t)|`` reaches the threshold) or at ``t_max``.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass

import numpy as np

from .. import __version__
from ..analysis.ensembles import check_fraction, run_generators
from ..analysis.observables import delta_ke, mean_bar_energy
from ..analysis.rates import fit_rate, fit_window_end
from ..analysis.results import RunSet, param_attrs
from ..errors import ParameterError
from ..symbolic.numeric import NumericLaws
from .engine import COUNTERS, Conventions, Model, bar_frequency


def default_sample_dt(model: Model | NumericLaws) -> float:
    """An eighth of the shortest period in play (bar, or schedule).

    Takes the laws alone too, so a direct run can use the model's grid without
    loading the model's kernel.
    """
    laws = model.laws if isinstance(model, Model) else model
    periods = [2 * math.pi / bar_frequency(laws)] + ([laws.period] if laws.period > 0 else [])
    return min(periods) / 8.0


@dataclass(frozen=True)
class RunCurves:
    """One run reduced to ensemble curves on ``t_all[:samples]``, with its counts."""

    delta_ke: np.ndarray
    delta_ke_se: np.ndarray
    mean_Eb: np.ndarray
    samples: int
    steps: int
    events: int
    max_J_drift: float
    max_energy_drift: float
    #: per-member arrays (:func:`slowfast.analysis.members.member_arrays`) when kept
    members: dict[str, np.ndarray] | None = None


def single_run(model: Model, rng: np.random.Generator, fraction: float, members: int,
               t_all: np.ndarray, conv: Conventions, until_fit: bool = False,
               threshold: float = 1.0, fit_start: float = 0.0,
               chunk_samples: int = 200, keep_members: bool = False) -> RunCurves:
    """Draw one ensemble from ``rng`` and advance it over ``t_all`` in chunks of samples.

    With ``until_fit`` it stops after the chunk in which the fit window completes.
    ``keep_members`` also keeps every member's ``E_b``, ``E_p``, ``J``, component and
    event counts (:mod:`slowfast.analysis.members`; memory grows with ``t_max``).
    """
    n_t = len(t_all)
    dke, se, eb = np.empty(n_t), np.empty(n_t), np.empty(n_t)
    state = model.initial_state(rng, fraction, members, conv)
    kept = []
    j = 0
    while j < n_t:
        k = min(n_t, j + chunk_samples)
        ch = model.advance(state, t_all[j:k], conv)
        if keep_members:
            from ..analysis.members import member_arrays

            kept.append(member_arrays(ch.samples, model.laws, ch.components))
        d = delta_ke(ch.samples)
        dke[j:k], se[j:k] = d.value, d.se
        eb[j:k] = mean_bar_energy(ch.samples)[0]
        j = k
        if until_fit and np.isfinite(fit_window_end(t_all[:j], dke[:j], threshold, fit_start)):
            break
    c = ch.samples.counters
    per_member = None
    if keep_members:
        from ..analysis.members import concat_chunks

        per_member = concat_chunks(kept)
        per_member.update({f"n_{k}": state.counts[:, COUNTERS[k]].copy()
                           for k in ("captures", "releases", "splits")})
        first = ch.samples.diagnostics["first_capture_t"]
        per_member["first_capture_t"] = np.where(first < 0, np.nan, first)
    return RunCurves(dke[:j], se[:j], eb[:j], j, int(c["steps"]),
                     int(c["captures"] + c["releases"] + c["splits"]),
                     float(ch.samples.diagnostics["J_drift"].max()),
                     float(ch.samples.diagnostics["energy_drift"].max()), per_member)


def run_ensemble(model: Model, fraction: float, members: int, runs: int, t_max: float,
                 seed: int = 1, conventions: Conventions | None = None,
                 sample_dt: float | None = None, until_fit: bool = False, threshold: float = 1.0,
                 fit_start: float = 0.0, chunk_samples: int = 200,
                 progress: Callable[[int], None] | None = None) -> RunSet:
    """``runs`` independent ensembles of ``members``; rates by :func:`fit_rate`."""
    check_fraction(fraction)
    if members < 1:
        raise ParameterError(f"--members = {members} must be >= 1")
    if runs < 1:
        raise ParameterError(f"--runs = {runs} must be >= 1")
    if not t_max > 0:
        raise ParameterError(f"--t-max = {t_max} must be > 0")
    conv = conventions or Conventions()
    dts = float(sample_dt) if sample_dt else default_sample_dt(model)
    if not dts > 0:
        raise ParameterError(f"sample spacing {dts} must be > 0")
    n_t = int(np.floor(t_max / dts + 1e-9)) + 1
    t_all = np.arange(n_t) * dts
    curves, ses, ebs = (np.full((runs, n_t), np.nan) for _ in range(3))
    fits, ones = [], []
    t0 = time.perf_counter()
    member_time = 0.0
    for r, rng in enumerate(run_generators(seed, runs)):
        one = single_run(model, rng, fraction, members, t_all, conv, until_fit, threshold,
                         fit_start, chunk_samples)
        ones.append(one)
        j = one.samples
        curves[r, :j], ses[r, :j], ebs[r, :j] = one.delta_ke, one.delta_ke_se, one.mean_Eb
        member_time += members * t_all[j - 1]
        fits.append(fit_rate(t_all[:j], curves[r, :j], threshold, fit_start))
        if progress is not None:
            progress(1)
    wall = time.perf_counter() - t0
    attrs: dict[str, object] = {
        "system": model.system.name, "method": "model", "ensemble": float(fraction),
        "members": int(members), "runs": int(runs), "seed": int(seed), "t_max": float(t_max),
        "until_fit": bool(until_fit), "fit_start": float(fit_start), "sample_dt": dts,
        "dt": model.default_dt(conv), **{f"convention_{k}": v for k, v in conv.as_dict().items()},
        **param_attrs(model.params), "version": __version__, "wall_time_s": wall,
        "member_time": member_time, "steps": sum(o.steps for o in ones),
        "events": sum(o.events for o in ones),
        "max_J_drift": max(0.0, *(o.max_J_drift for o in ones)),
        "max_energy_drift": max(0.0, *(o.max_energy_drift for o in ones))}
    return RunSet(t_all, curves, ses, ebs, fits, attrs, threshold)


def model_for(name: str, params: Mapping[str, float] | None = None) -> Model:
    """The compiled model of an installed system (``slowfast.plugins.registry``)."""
    from ..plugins import registry
    from .engine import compile_model

    return compile_model(registry().get(name), params)
