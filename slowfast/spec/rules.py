"""Rules by which the fast motion moves between components.

* :class:`Schedule` -- *scheduled splits*: time is cut into stages that repeat
  with ``period``; at the start of each stage the fast motion enters one of the
  stage's components, component ``c`` with probability ``V_c(y) / sum V(y)`` over
  the stage's components, and its invariant is fixed at that instant (ROB).
* :class:`LeakyCapture` -- a :class:`~slowfast.spec.components.Leaky` source loses
  its member to a :class:`~slowfast.spec.components.Trapped` target with hazard
  ``max(0, dV_ell/dt) / V_c`` per unit time (mushroom).
* :class:`ReturnRelease` -- a trapped member is released into the leaky
  component at the first time the control ``w(y)`` returns to the value it had
  at capture (for members that start trapped: reaches their release label).
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..errors import DescriptionError


@dataclass(frozen=True)
class Stage:
    """One stage of a schedule: lasts ``fraction`` of the period, in one of ``components``."""

    fraction: sp.Expr
    components: tuple[str, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "fraction", sp.sympify(self.fraction))
        object.__setattr__(self, "components", tuple(self.components))
        if not self.components:
            raise DescriptionError("a schedule stage needs at least one component")


@dataclass(frozen=True)
class Schedule:
    """Stages of fractions summing to one that repeat with ``period`` (an expression)."""

    period: sp.Expr
    stages: tuple[Stage, ...]

    def __post_init__(self) -> None:
        object.__setattr__(self, "period", sp.sympify(self.period))
        object.__setattr__(self, "stages", tuple(self.stages))
        if len(self.stages) < 1:
            raise DescriptionError("a schedule needs at least one stage")
        total = sp.simplify(sum(s.fraction for s in self.stages))
        if total.is_number and abs(float(total) - 1.0) > 1e-12:
            raise DescriptionError(f"schedule stage fractions sum to {total}, not 1")

    @property
    def components(self) -> tuple[str, ...]:
        return tuple(c for s in self.stages for c in s.components)


@dataclass(frozen=True)
class LeakyCapture:
    """Capture from leaky ``source`` into trapped ``target`` (hazard from the volumes)."""

    source: str
    target: str


@dataclass(frozen=True)
class ReturnRelease:
    """Release from trapped ``source`` into leaky ``target`` when its control returns."""

    source: str
    target: str


Rule = Schedule | LeakyCapture | ReturnRelease
