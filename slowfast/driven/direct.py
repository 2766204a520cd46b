"""The direct simulation of a driven wall: its initial states, checks and stopping rule
(one run of it is :func:`slowfast.report.runs.drive_direct_run`).

The table is the system's own, its bar moved as the motion prescribes (infinitely heavy)
and the sliding gap's opening following ``w(y(t))``. The kernels are the toolkit's driven
kernels (:mod:`slowfast.direct.toolkit.driven`): the plugin's ``"<kernel>:driven"`` if it
registers one, else the generic one.

A run draws from ``SeedSequence(seed).spawn(runs)[run]``, as the springy direct runs do
with the bar at ``y(0)``: the particle's position, uniform in the free part of the table,
then its direction (``d = 2``: an angle uniform in ``[0, 2 pi)``; ``d = 1``, the ROB:
``v_x = +-u_p``, ``v_y = +-v_0`` with independent fair signs). ``v_0`` is set by
``epsilon`` = largest wall speed / ``v_0`` (:func:`particle_speed`).

The stopping rule (default :data:`DEFAULT_STOP_RATIO`) and why the fit windows end where
the ensemble stops being whole are in docs/explanation/driven.md ("What is measured"): a
stopped member's ``ln E_p`` is NaN from the next sample on, and aborted members (the
event limit) leave the averages the same way.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from .motion import PrescribedMotion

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
    mot.check_inside(lo, hi, t_max, f"the bar positions ({lo:.6g}, {hi:.6g}) the table of "
                     f"{table.name} supports")


def initial_states(table, mot: PrescribedMotion, epsilon: float, members: int,
                   rng: np.random.Generator, t_max: float | None = None) -> np.ndarray:
    """``(members, 4)`` states ``(x, y, v_x, v_y)`` at ``t = 0``, drawn as the module says."""
    from ..direct.engine import directions

    y0 = float(mot.y(0.0))
    v0 = particle_speed(mot, epsilon, t_max)
    px, py = table.sample_positions(rng, np.full(members, y0))
    vx, vy = directions(table, v0, members, rng)
    return np.ascontiguousarray(np.stack([px, py, vx, vy], axis=1))


def particle_speed(motion: PrescribedMotion, epsilon: float, t_max: float | None = None) -> float:
    """The particle's initial speed for the direct simulation: ``epsilon`` is the largest
    wall speed over the particle's speed at ``t = 0``, so ``max|y'| / epsilon``
    (the largest speed over one period, or over ``[0, t_max]`` for an aperiodic motion)."""
    return motion.max_speed(t_max) / float(epsilon)


__all__ = ["DEFAULT_STOP_RATIO", "check_table_range", "initial_states", "particle_speed",
           "schedule_period"]
