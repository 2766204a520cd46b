"""The direct simulation of a driven wall: one run as a dataset.

The table is the system's own (``System.table``: the ROB, the stadium, the mushroom,
any plugin's), its bar moved as the motion prescribes -- infinitely heavy, unaffected
by the particle -- and the sliding gap's opening following ``w(y(t))``. The kernels
are the toolkit's driven kernels (:mod:`slowfast.direct.toolkit.driven`): the table's
specialised one if its plugin registers ``"<kernel>:driven"``, else the generic one.

What a run draws, in this order, from ``SeedSequence(seed).spawn(runs)[run]`` (as the
springy direct runs do, with the bar at ``y(0)`` for every member):

1. the particle's position, uniform in the free part of the table at ``y_b = y(0)``;
2. its direction: ``d = 2``, an angle uniform in ``[0, 2 pi)``; ``d = 1`` (ROB),
   ``v_x = +-u_p`` and ``v_y = +-v_0`` with independent fair signs.

The speed ``v_0`` (``d = 1``: the vertical speed, the one that exchanges energy) is set by
``epsilon`` = largest wall speed / ``v_0`` (:func:`slowfast.driven.runs.particle_speed`).

**The stopping rule.** Events per unit time grow like ``sqrt(E_p)``, so a member stops
at the first event after which ``E_p/E_p(0) >= stop_ratio`` (default
:data:`DEFAULT_STOP_RATIO`); its ``ln E_p`` is NaN from the next sample on. A
survivor ensemble is biased (the fastest members are gone), so no fit may use it:
:class:`~slowfast.driven.results.DriveSet` ends each run's fit window at the last
sample at which ``members_in_average`` still equals ``members``
(:func:`~slowfast.driven.results.full_ensemble_end`). Every fitted point is therefore
an average over the whole ensemble; the rule only shortens windows (recorded as
``fit_end``; a window cut short is visible there and in ``count_stopped_members``).
Aborted members (the event limit) leave the averages the same way.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping

import numpy as np

from .. import __version__
from ..analysis.ensembles import run_generators
from ..analysis.members import MemberSpool, invariants
from ..errors import ParameterError
from .motion import PrescribedMotion
from .motion import motion as make_motion
from .runs import _system, default_sample_dt, particle_speed, run_dataset, sample_times

#: default ``stop_ratio``: a member stops once ``E_p/E_p(0)`` reaches ``e^18`` (about 6.6e7,
#: a speed ratio of 8100)
DEFAULT_STOP_RATIO = math.exp(18.0)


def schedule_period(system, params: Mapping[str, float]) -> float:
    """The period of the system's schedule (0 without one): the sample grid's other clock,
    the same number the model uses (:attr:`slowfast.driven.engine.DrivenModel.schedule_period`)."""
    from ..symbolic import codegen

    sched = system.schedule
    return float(codegen.substitute(sched.period, params)) if sched is not None else 0.0


def check_table_range(table, mot: PrescribedMotion, t_max: float) -> None:
    """The motion stays strictly inside the range of bar positions the table supports."""
    lo, hi = table.y_range
    (t_lo, y_lo), (t_hi, y_hi) = mot.extremes(t_max)
    from ..arguments import arg

    for t_at, y_at in ((t_hi, y_hi), (t_lo, y_lo)):
        if not lo < y_at < hi:
            raise ParameterError(
                f"{arg('motion')} y(t) = {mot.text} reaches y = {y_at:.6g} at t = {t_at:.6g}, "
                f"outside the bar positions ({lo:.6g}, {hi:.6g}) the table of {table.name} "
                "supports")


def initial_states(table, mot: PrescribedMotion, epsilon: float, members: int,
                   rng: np.random.Generator, t_max: float | None = None) -> np.ndarray:
    """``(members, 4)`` states ``(x, y, v_x, v_y)`` at ``t = 0``, drawn as the module says."""
    y0 = float(mot.y(0.0))
    v0 = particle_speed(mot, epsilon, t_max)
    px, py = table.sample_positions(rng, np.full(members, y0))
    if table.d == 1:
        sx = rng.choice([-1.0, 1.0], members)
        sy = rng.choice([-1.0, 1.0], members)
        vx = sx * table.horizontal_speed
        vy = sy * v0
    else:
        ang = rng.uniform(0.0, 2.0 * np.pi, members)
        vx = v0 * np.cos(ang)
        vy = v0 * np.sin(ang)
    return np.ascontiguousarray(np.stack([px, py, vx, vy], axis=1))


def direct_run_of(system, mot: PrescribedMotion, epsilon: float, members: int, run: int,
                  runs: int, seed: int, t_max: float, params: Mapping[str, float] | None = None,
                  sample_dt: float | None = None, stop_ratio: float | None = None,
                  snapshots: int = 5, kernel: str | None = None,
                  max_events: float = 1e15, spool: MemberSpool | None = None):
    """Run ``run`` of the driven direct simulation of ``system`` (a
    :class:`~slowfast.spec.System`): a dataset of :func:`slowfast.driven.runs.run_dataset`
    (``method="direct"``), what :func:`slowfast.driven.results.drive_set` gathers;
    ``spool``: every member's ``E_p``, ``W`` and stopping time written there
    (:mod:`slowfast.analysis.members`)."""
    from ..direct.kernels import simulate_driven

    t0 = time.perf_counter()
    params = system.resolve(params)
    table = system.table(params)
    check_table_range(table, mot, t_max)
    stop = DEFAULT_STOP_RATIO if stop_ratio is None else float(stop_ratio)
    sp = schedule_period(system, params)
    if sample_dt:
        dts, stride = float(sample_dt), 1
    else:
        dts, stride = default_sample_dt(mot, sp, t_max)
    t = sample_times(t_max, dts)
    state0 = initial_states(table, mot, epsilon, members, run_generators(seed, runs)[run], t_max)
    c0 = time.process_time()
    k0 = time.perf_counter()
    E_p, W, counters, diag, name = simulate_driven(table, mot, state0, t, stop_ratio=stop,
                                                   max_events=max_events, kernel=kernel,
                                                   t_max=t_max)
    kernel_s = time.perf_counter() - k0
    cpu_s = time.process_time() - c0
    if spool is not None:
        from ..symbolic.numeric import compile_laws

        laws = compile_laws(system, params)  # the direct run knows no components: J where
        spool.write(run, {"W": W, "stop_time": diag["stop_time"], **invariants(  # one is all
            E_p, mot.y(t), laws, None)}, t=t, laws=laws)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_energy = np.log(E_p / E_p[:, :1])
    book = diag["bookkeeping_error"]
    attrs = dict(
        system=system.name, method="direct", **mot.as_dict(), members=int(members),
        run=int(run), runs=int(runs), seed=int(seed), t_max=float(t_max), sample_dt=dts,
        fit_stride=int(stride), epsilon=float(epsilon), stop_ratio=float(stop),
        particle_speed=float(particle_speed(mot, epsilon, t_max)),
        wall_speed=float(mot.max_speed(t_max)), kernel=name, schedule_period=sp,
        **{f"param_{k}": float(v) for k, v in params.items()}, version=__version__,
        wall_time_s=time.perf_counter() - t0, kernel_time_s=kernel_s, kernel_cpu_s=cpu_s,
        max_bookkeeping_error=float(np.nanmax(book)) if len(book) else 0.0,
        max_violation=float(np.nanmax(diag["max_violation"])) if members else 0.0,
        first_stop_time=float(np.nanmin(diag["stop_time"])) if counters["stopped_members"]
        else float("nan"),
        **{f"count_{k}": int(v) for k, v in counters.items()})
    return run_dataset(t, log_energy, snapshots, attrs)


def direct_run(system: str, motion: str, epsilon: float, members: int, run: int, runs: int,
               seed: int, t_max: float, params: dict | None = None,
               period: float | None = None, motion_values: dict | None = None,
               sample_dt: float | None = None, stop_ratio: float | None = None,
               snapshots: int = 5):
    """:func:`direct_run_of` for an installed system by name (what sweep workers call)."""
    mot = make_motion(motion, period, **(motion_values or {}))
    return direct_run_of(_system(system), mot, epsilon, members, run, runs, seed, t_max,
                         params, sample_dt, stop_ratio, snapshots)


__all__ = ["DEFAULT_STOP_RATIO", "check_table_range", "direct_run", "direct_run_of",
           "initial_states", "schedule_period"]
