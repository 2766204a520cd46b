"""Driven walls (Fermi acceleration): the slow variable's motion ``y(t)`` is prescribed.

* :mod:`.motion` -- :func:`motion`, a checked ``y(t)`` (sympy expression in ``t``);
* :mod:`.engine` -- the Markov-switching model on the prescribed path
  (:class:`~.engine.DrivenModel`, the model kernel with the prescribed slow law);
* :mod:`.theory` -- the growth rates in closed form where the switches are scheduled;
* :mod:`.results` -- :class:`~.results.DriveSet` (runs of the model and of the direct
  simulation) and :class:`~.results.DriveTheory`;
* :mod:`.direct` -- the direct simulation's initial states, checks and stopping rule
  (one run of either method is :mod:`slowfast.report.runs`, as a springy wall's is).

Nothing here imports numba until a model is built.
"""

from .motion import PrescribedMotion, motion

__all__ = ["PrescribedMotion", "motion"]
