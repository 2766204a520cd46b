"""Named numeric parameters of a system, with defaults and allowed ranges."""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping
from dataclasses import dataclass

import sympy as sp

from ..errors import DescriptionError, ParameterError
from .symbols import RESERVED


@dataclass(frozen=True)
class Parameter:
    """A named real parameter; ``low <= value <= high`` (open ends where ``*_open``)."""

    name: str
    default: float
    low: float = -math.inf
    high: float = math.inf
    doc: str = ""
    low_open: bool = False
    high_open: bool = False

    def __post_init__(self) -> None:
        if not self.name.isidentifier() or self.name in RESERVED:
            raise DescriptionError(f"parameter name {self.name!r} must be an identifier other "
                                   f"than {sorted(RESERVED)}")
        if not self.low <= self.high:
            raise DescriptionError(f"parameter {self.name}: low {self.low} > high {self.high}")
        object.__setattr__(self, "default", float(self.default))
        self.check(self.default)

    @property
    def symbol(self) -> sp.Symbol:
        return sp.Symbol(self.name, real=True)

    @property
    def range_text(self) -> str:
        lo = "(" if self.low_open or math.isinf(self.low) else "["
        hi = ")" if self.high_open or math.isinf(self.high) else "]"
        return f"{lo}{self.low:g}, {self.high:g}{hi}"

    def check(self, value: float) -> float:
        """``value`` as a float, or a :class:`ParameterError` naming the parameter and range."""
        try:
            x = float(value)
        except (TypeError, ValueError):
            raise ParameterError(f"parameter {self.name} = {value!r} is not a number; "
                                 f"allowed range {self.range_text}") from None
        below = x <= self.low if self.low_open else x < self.low
        above = x >= self.high if self.high_open else x > self.high
        # an infinite bound is open (range_text prints it so): inf itself is never a value
        if not math.isfinite(x) or below or above:
            raise ParameterError(
                f"parameter {self.name} = {value} is outside its allowed range {self.range_text}")
        return x


def resolve(parameters: Iterable[Parameter], values: Mapping[str, float] | None
            ) -> dict[str, float]:
    """Defaults overridden by ``values``, every value checked; unknown names are errors."""
    known = {p.name: p for p in parameters}
    values = dict(values or {})
    unknown = sorted(set(values) - set(known))
    if unknown:
        raise ParameterError(
            f"unknown parameter(s) {', '.join(unknown)}; known: {', '.join(sorted(known))}")
    return {name: p.check(values.get(name, p.default)) for name, p in known.items()}
