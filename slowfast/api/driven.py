"""``drive_runs`` and ``drive_theory``: a system whose slow variable follows a prescribed ``y(t)``.

.. code-block:: python

    import slowfast

    th = slowfast.drive_theory("rob", motion="0.1*sin(9*t)")      # 0.03263 per unit time
    runs = slowfast.drive_runs("rob", motion="0.1*sin(9*t)", members=2000, runs=10)
    runs.log_energy_rate, runs.log_energy_rate_sem, th.log_energy_rate
    runs.plot()                                                   # <ln E_p/E_p(0)>(t)

The motion is an expression in ``t`` (a string, parsed and never evaluated by
:func:`slowfast.spec.expressions.parse_expression`; a sympy expression; or
:func:`slowfast.driven.motion`), with values for any other symbol as
``motion_values`` and an optional ``period`` (else derived by sympy). Runs use the
seeds of the springy runners (run ``r`` draws from ``SeedSequence(seed).spawn(runs)[r]``)
and return a :class:`~slowfast.driven.results.DriveSet` (rates ``log_energy_rate``,
``mean_energy_rate``, ``variance_rate``, each with ``_sem``, its standard error of the
mean over runs, ``_std``, the spread over runs, and ``_err``, an alias of ``_sem``;
xarray/netCDF; figures). ``method="direct"`` (with ``epsilon``, and optionally
``stop_ratio``) runs the direct simulation of the driven wall on the system's table
(:mod:`slowfast.driven.direct`), with the same result type.
"""

from __future__ import annotations

import time
from collections.abc import Mapping
from typing import TYPE_CHECKING

from .. import arguments as A  # noqa: N812
from ..errors import ParameterError
from . import budget
from .runs import _call, check_span, each_run, keep_spool
from .systems import BoundSystem, as_bound, installed

if TYPE_CHECKING:
    from ..driven.motion import PrescribedMotion
    from ..driven.results import DriveSet, DriveTheory
    from ..spec import System

METHODS = ("model", "direct", "theory")


def _motion(motion: object, period: float | None,
            motion_values: Mapping[str, float] | None) -> PrescribedMotion:
    from ..driven.motion import motion as make

    if motion is None:
        raise ParameterError(f"{A.arg('motion')} is required: y(t) as an expression in t, "
                             "e.g. '0.1*sin(9*t)'")
    if period is not None:
        A.positive("period", period)
    return make(motion, period, **dict(motion_values or {}))


def check_stop_ratio(method: str, stop_ratio: float | None) -> float | None:
    """``stop_ratio`` (direct only): a member stops when ``E_p/E_p(0)`` reaches it (> 1)."""
    if stop_ratio is None:
        return None
    x = A.positive("stop_ratio", stop_ratio)
    if not x > 1.0:
        raise ParameterError(f"{A.arg('stop_ratio')} = {stop_ratio} must be > 1 (a ratio "
                             "E_p/E_p(0) at which a direct member stops)")
    if method != "direct":
        raise ParameterError(f"{A.arg('stop_ratio')} applies to the direct simulation only "
                             f"(the {method} never stops a member)")
    return x


def check_epsilon(method: str, epsilon: float | None) -> float | None:
    """``epsilon`` in (0, 1), and only for the direct simulation."""
    if method not in METHODS:
        raise ParameterError(f"{A.arg('method')} = {method!r} must be one of "
                             f"{', '.join(METHODS)}")
    if epsilon is None:
        return None
    eps = A.open_interval("epsilon", epsilon, 0.0, 1.0)
    if method != "direct":
        raise ParameterError(f"{A.arg('epsilon')} applies to the direct simulation only (the "
                             f"{method} is the epsilon -> 0 limit)")
    return eps


def drive_theory(system: BoundSystem | System | str, *, motion: object = None,
                 period: float | None = None,
                 motion_values: Mapping[str, float] | None = None) -> DriveTheory:
    """The growth rates in closed form (:mod:`slowfast.driven.theory`): systems with
    scheduled switches (phase average over the motion's period, and its small-amplitude
    expansion) and systems with no switches (0). Leaky systems raise a one-line
    :class:`~slowfast.errors.ParameterError` (no closed form: use :func:`drive_runs`)."""
    from ..driven.theory import theory

    bound = as_bound(system)
    mot = _motion(motion, period, motion_values)
    t0 = time.perf_counter()
    th = theory(bound.spec, mot, bound.params)
    th.attrs["elapsed_s"] = time.perf_counter() - t0
    th.attrs["call"] = f"slowfast.drive_theory({bound.name!r}, motion={mot.text!r})"
    return th


def drive_runs(system: BoundSystem | System | str, *, motion: object = None,
               method: str = "model", epsilon: float | None = None, members: int = 2000,
               runs: int = 10, t_max: float = 200.0, seed: int = 1,
               period: float | None = None, motion_values: Mapping[str, float] | None = None,
               sample_dt: float | None = None, fit_start: float = 0.0,
               fit_end: float | None = None, phase: str | float = "random",
               initial: str = "volume", snapshots: int = 5,
               stop_ratio: float | None = None, max_events: float | None = None,
               progress: bool | None = None, keep: str = "curves") -> DriveSet:
    """``runs`` independent ensembles of ``members`` driven by ``motion`` up to ``t_max``.

    ``method="model"``: the Markov-switching model on the prescribed path
    (:mod:`slowfast.driven.engine`). ``method="direct"``: the direct simulation of the
    table with its bar moved as prescribed (:mod:`slowfast.driven.direct`), particle
    speed ``max|y'|/epsilon``; a member stops when ``E_p/E_p(0)`` reaches ``stop_ratio``
    (default ``e^18``) and each run's fit window ends before the first stop.
    ``sample_dt``: spacing of the curves (default an eighth of the shortest period, at
    most 4000 samples). The rates are OLS slopes on ``[fit_start, fit_end]`` (default:
    the whole run). ``phase``, ``initial``: the model's conventions
    (:class:`slowfast.driven.engine.DriveConventions`).
    ``snapshots``: how many times (evenly spread, the last at ``t_max``) keep every
    member's ``ln E_p`` (histograms). ``epsilon`` and ``stop_ratio`` (a member stops when
    ``E_p/E_p(0)`` reaches it) are for ``method="direct"`` only. ``max_events``: the
    budget of events (the model's path segments, the direct simulation's boundary
    events) over all members and runs, checked before anything runs (default
    :data:`slowfast.api.budget.DEFAULT_MAX_EVENTS`). ``keep="members"`` also keeps every
    member's ``E_p``, ``J`` and component on the sample grid (the model adds its event
    counts, the direct simulation the wall's work ``W`` and the stopping times) as
    :attr:`DriveSet.members`, written to disk as the runs go and read lazily
    (:mod:`slowfast.analysis.members`).
    """
    eps = check_epsilon(method, epsilon)
    stop = check_stop_ratio(method, stop_ratio)
    if method == "theory":
        raise ParameterError(f"{A.arg('method')} theory: use drive_theory (no runs)")
    bound = as_bound(system)
    # sample_dt goes on as given: the call's provenance and the sample grid use it so
    checked = check_span(members, runs, t_max, seed, sample_dt, fit_start, members_low=2)
    members, runs, t_max, seed, fit_start = (checked[k] for k in (
        "members", "runs", "t_max", "seed", "fit_start"))
    spool = keep_spool(keep, "prescribed", method, runs, members)
    if fit_end is not None and not fit_start < A.positive("fit_end", fit_end) <= t_max:
        raise ParameterError(f"{A.arg('fit_end')} = {fit_end} must lie in "
                             f"({A.arg('fit_start')} = {fit_start:g}, {A.arg('t_max')} = "
                             f"{t_max:g}]")
    budget.max_events(max_events)  # a bad budget is refused before the motion's checks
    snapshots = A.integer("snapshots", snapshots, low=0)
    _check_conventions(phase, initial)
    mot = _motion(motion, period, motion_values)
    lo, hi = bound.reachable_range()
    mot.check(lo, hi, bound.name, t_max)
    if method == "direct" and eps is None:
        raise ParameterError(f"{A.arg('method')} direct needs {A.arg('epsilon')}: the largest "
                             "wall speed over the particle's initial speed, in (0, 1) (e.g. "
                             "0.01)")
    if method == "direct" and not bound.has_table:
        raise ParameterError(f"system {bound.name!r} has no billiard table (System.table): "
                             f"its driven wall can only be modelled ({A.arg('method')} "
                             "model or theory)")
    budget.check_drive_samples(bound, mot, t_max, sample_dt)
    budget.check_drive(bound, mot, method, eps, members, runs, t_max, max_events)
    name = installed(bound)
    from ..driven.results import drive_set

    call = _call(drive_runs, name, motion=mot.text, method=method, epsilon=eps,
                 members=members, runs=runs, t_max=t_max, seed=seed, period=period,
                 sample_dt=sample_dt, fit_start=fit_start, fit_end=fit_end, phase=phase,
                 initial=initial, stop_ratio=stop, keep=keep)
    t0 = time.perf_counter()
    if method == "direct":
        if not bound.has_table:
            raise ParameterError(f"system {name!r} has no billiard table (System.table): "
                                 f"its driven wall can only be modelled ({A.arg('method')} "
                                 "model or theory)")
        if phase != "random" or initial != "volume":
            raise ParameterError(f"{A.arg('phase')} and {A.arg('initial')} are the model's "
                                 "conventions; the direct simulation draws its particles "
                                 "uniformly in the table")
        from ..report.runs import drive_direct_run

        dss = each_run(runs, f"drive {name} direct", progress, lambda r: drive_direct_run(
            bound.spec, mot, eps, members, r, runs, seed, t_max, dict(bound.params),
            sample_dt, stop, snapshots, spool=spool))
    else:
        from ..report.runs import drive_model_run

        dss = each_run(runs, f"drive {name} model", progress, lambda r: drive_model_run(
            bound.spec, mot, members, r, runs, seed, t_max, dict(bound.params), sample_dt,
            phase, initial, snapshots, spool=spool))
    rs = drive_set(dss, fit_start, fit_end)
    rs.members = None if spool is None else spool.dataset()
    rs.attrs.update(call=call, elapsed_s=time.perf_counter() - t0)
    return rs


def _check_conventions(phase, initial) -> None:
    from ..driven.engine import DriveConventions

    try:
        DriveConventions(phase=phase, initial=initial)
    except ParameterError as exc:
        which = next((a for a in ("phase", "initial") if str(exc).startswith(a)), None)
        if which is not None and A.arg(which) != which:
            raise ParameterError(f"{A.arg(which)}: {exc}") from None
        raise


__all__ = ["METHODS", "check_epsilon", "drive_runs", "drive_theory"]
