"""How much work a run asks for, estimated before it starts, and the budget it must fit.

Every runner estimates its *events* from its arguments alone (no compile, no run):

- the direct simulation: boundary events per member and unit time are about
  ``v P / (pi A)`` for a table of free area ``A`` and boundary length ``P`` (the mean
  free path of a billiard is ``pi A / P``; ``v P / (2 A)`` for a table whose particle
  exchanges energy by its vertical motion only), with ``v = sqrt(2 E / m)`` the speed
  of a particle holding all the energy -- an upper end, since the rate grows as
  ``m^(-1/2)``; times members, runs and ``t_max``;
- the model: RK4 steps, ``t_max / dt`` per member (``dt`` given, or the bar period
  over 24), times members and runs; a given ``dt`` below a millionth of the bar period
  is refused outright (RK4 reaches round-off long before);
- a driven model: path segments, the motion's turning points per period (and the
  schedule's stages per schedule period) over ``t_max``; a driven direct run: boundary
  events at the particle's speed ``max|y'| / epsilon``.

An estimate above ``max_events`` (default :data:`DEFAULT_MAX_EVENTS`, ``--max-events``;
for the sweep commands, per case: one method, mass or variant and ensemble, all its runs)
is a one-line :class:`~slowfast.errors.ParameterError` naming the estimate and the
argument that raises the budget, so a typo such as ``m = 1e-300`` is refused at once
instead of running for ever. The estimates are orders of magnitude, not predictions.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

from .. import arguments as A  # noqa: N812
from ..errors import ParameterError

if TYPE_CHECKING:
    from ..driven.motion import PrescribedMotion
    from .systems import BoundSystem

#: Default budget: about 14 h of the direct kernels on one core (2e7 events/s).
DEFAULT_MAX_EVENTS = 1e12
#: Steps per bar period of the model's default ``dt`` (:class:`slowfast.model.Conventions`).
STEPS_PER_PERIOD = 24
#: Most RK4 steps per bar period a given ``dt`` may ask for.
MAX_STEPS_PER_PERIOD = 1e6


def max_events(value: object) -> float:
    """The budget: ``None`` is the default, else a finite number > 0."""
    return DEFAULT_MAX_EVENTS if value is None else A.positive("max_events", value)


def check(estimate: float, budget: object, what: str) -> float:
    """Refuse ``estimate`` events beyond the budget (one line); the estimate otherwise."""
    limit = max_events(budget)
    if not estimate <= limit:  # NaN too: an estimate that overflowed
        shown = "more than 1e308" if not math.isfinite(estimate) else f"{estimate:.3g}"
        raise ParameterError(
            f"{what}: about {shown} events, beyond the budget of {limit:.3g}; check the "
            f"arguments, or raise the budget with {A.arg('max_events')}")
    return estimate


def _product(*xs: float) -> float:
    """A product that overflows to inf, not to an exception (floats, not integers)."""
    return math.prod(map(float, xs))


def event_rate(table, energy: float, m: float) -> float:
    """Boundary events per member and unit time at mass ratio ``m`` (an upper end)."""
    return _rate_at(math.sqrt(2.0 * energy) / math.sqrt(m), table)  # no overflow of 2E/m


def _rate_at(speed: float, table) -> float:
    area = float(table.area_fn(0.0))
    perimeter = float(table.perimeter_fn(0.0))
    if not (area > 0 and math.isfinite(area) and math.isfinite(perimeter)):
        return speed  # a table without a usable area: one length unit per event
    per_length = perimeter / (2.0 * area) if table.d == 1 else perimeter / (math.pi * area)
    return speed * per_length


def _direct_events(bound: BoundSystem, m: float, members: int, runs: int,
                   t_max: float) -> float:
    return _product(event_rate(bound.table(), bound.energy, m), members, runs, t_max)


def _model_events(bound: BoundSystem, t_max: float, members: int, runs: int) -> float:
    """RK4 steps at the model's default step."""
    return _product(t_max / (bar_period(bound) / STEPS_PER_PERIOD), members, runs)


def check_direct(bound: BoundSystem, m: float, members: int, runs: int, t_max: float,
                 budget: object) -> float:
    """The direct simulation's events, checked against the budget."""
    return check(_direct_events(bound, m, members, runs, t_max), budget, f"{A.arg('m')} = {m:g} "
                 f"with {members} members x {runs} runs to {A.arg('t_max')} = {t_max:g}")


def bar_period(bound: BoundSystem) -> float:
    """The bar's shortest period alone on ``U`` (:meth:`slowfast.spec.System.bar_period`,
    no compile): the period the model's default step is a fraction of."""
    return bound.spec.bar_period(bound.params)


def check_model(bound: BoundSystem, dt: float | None, members: int, runs: int,
                t_max: float, budget: object) -> float:
    """The model's RK4 steps (every member steps on its own), checked against the budget."""
    period = bar_period(bound)
    if dt is not None and not float(dt) >= period / MAX_STEPS_PER_PERIOD:
        raise ParameterError(
            f"{A.arg('dt')} = {dt:g} must be at least the bar period {period:.3g} / "
            f"{MAX_STEPS_PER_PERIOD:g}: RK4 reaches round-off far sooner, so smaller steps "
            "only cost time")
    step = float(dt) if dt is not None else period / STEPS_PER_PERIOD
    est = _product(t_max / step, members, runs)
    shown = f"{A.arg('dt')} = {dt:g}" if dt is not None else f"the default step {step:.3g}"
    return check(est, budget, f"the model with {shown}, {members} members x {runs} runs to "
                              f"{A.arg('t_max')} = {t_max:g}")


def check_comparison(bound: BoundSystem, masses, ensembles: int, members: int, runs: int,
                     t_max: float, model_members: int, model_runs: int,
                     model_t_max: float | None, budget: object) -> float:
    """A comparison's cases (one method, mass and ensemble, all its runs), each checked
    against the budget as one ``direct``/``model`` command would be; their total."""
    total = 0.0
    if bound.has_table:
        for m in masses:
            total += ensembles * check(
                _direct_events(bound, m, members, runs, t_max), budget,
                f"the direct runs at {A.arg('masses')} {m:g} ({members} members x {runs} "
                f"runs to t_max {t_max:g})")
    mt = model_t_max if model_t_max is not None else t_max
    total += ensembles * check(
        _model_events(bound, mt, model_members, model_runs), budget,
        f"the model runs ({model_members} members x {model_runs} runs to t_max {mt:g})")
    return total


def check_case(case, budget: object) -> float:
    """One planned case of a sweep (:class:`slowfast.report.plan.Case`), as
    :func:`check_comparison` checks each of its own."""
    from .systems import system

    bound = system(case.system, **case.params)
    size = f"{case.members} members x {case.runs} runs to t_max {case.t_max:g}"
    if case.method == "direct":
        return check(_direct_events(bound, case.m, case.members, case.runs, case.t_max), budget,
                     f"{case.system}: the direct runs at m = {case.m:g} ({size})")
    return check(_model_events(bound, case.t_max, case.members, case.runs), budget,
                 f"{case.system}: the model runs ({size})")


def check_samples(bound: BoundSystem, t_max: float, sample_dt: float | None) -> None:
    """Refuse a ``t_max`` below the default sample spacing (an eighth of the shortest
    period, bar or schedule): a run must reach its second sample for a rate to be fitted."""
    if sample_dt is not None:
        return  # checked against t_max by the runners
    from ..driven.direct import schedule_period

    P = schedule_period(bound.spec, bound.params)
    dts = min(bar_period(bound), P if P > 0 else math.inf) / 8.0
    _check_first_sample(t_max, dts, "an eighth of the shortest period")


def _check_first_sample(t_max: float, dts: float, spacing: str) -> None:
    """No rate can be fitted to a run that ends before its first sample after t = 0."""
    if not t_max >= dts * (1 - 1e-9):
        raise ParameterError(
            f"{A.arg('t_max')} = {t_max:g} ends before the first sample after t = 0 (the "
            f"default spacing is {dts:.3g}, {spacing}): no rate can be estimated; give a "
            f"{A.arg('t_max')} of at least {dts:.3g}, or a smaller {A.arg('sample_dt')}")


def check_drive_samples(bound: BoundSystem, motion: PrescribedMotion, t_max: float,
                        sample_dt: float | None) -> None:
    """:func:`check_samples` for a driven run (spacing of
    :func:`slowfast.report.runs.drive_sample_dt`)."""
    if sample_dt is not None:
        return
    from ..driven.direct import schedule_period
    from ..report.runs import drive_sample_dt

    dts, _ = drive_sample_dt(motion, schedule_period(bound.spec, bound.params), t_max)
    _check_first_sample(t_max, dts, "from the motion's and the schedule's periods")


def check_drive(bound: BoundSystem, motion: PrescribedMotion, method: str, epsilon: float | None,
                members: int, runs: int, t_max: float, budget: object) -> float:
    """A driven run's events (path segments of the model, boundary events of the direct
    simulation), checked against the budget."""
    from ..driven.direct import particle_speed, schedule_period

    if method == "direct":
        speed = particle_speed(motion, float(epsilon), t_max)
        rate = _rate_at(speed, bound.table())
        what = (f"the direct simulation at particle speed {speed:.3g} ({A.arg('motion')} and "
                f"{A.arg('epsilon')})")
    else:
        turns = (max(len(motion.turning_times()), 2) / float(motion.period)
                 if motion.period is not None else (len(motion.turning_times(t_max)) + 1) / t_max)
        P = schedule_period(bound.spec, bound.params)  # each stage change starts a segment
        rate = turns + (len(bound.spec.schedule.stages) / P if P > 0 else 0.0)
        what = (f"the driven model over {A.arg('t_max')} = {t_max:g} (about {rate:.3g} path "
                "segments per unit time: turns of y(t) and schedule stages)")
    return check(_product(rate, members, runs, t_max), budget,
                 f"{what}, {members} members x {runs} runs")


__all__ = ["DEFAULT_MAX_EVENTS", "MAX_STEPS_PER_PERIOD", "bar_period", "check",
           "check_case", "check_comparison", "check_direct", "check_drive", "check_drive_samples",
           "check_model", "check_samples", "event_rate", "max_events"]
