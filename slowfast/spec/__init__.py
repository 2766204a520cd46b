"""System descriptions: what a user writes to describe a slow-fast system."""

from .components import Component, Ergodic, Leaky, Trapped
from .orbit import BarPotential
from .parameters import Parameter
from .rules import LeakyCapture, ReturnRelease, Rule, Schedule, Stage
from .symbols import E_p, J, t, v, w, y
from .system import Constraint, System, lazy_table

__all__ = [
    "BarPotential", "Component", "Constraint", "E_p", "Ergodic", "J", "Leaky", "LeakyCapture",
    "Parameter", "ReturnRelease", "Rule", "Schedule", "Stage", "System", "Trapped", "lazy_table",
    "t", "v", "w", "y",
]
