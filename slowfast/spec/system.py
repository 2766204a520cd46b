"""A whole slow-fast system: slow potential, energy, fast components, rules.

A :class:`System` is data: frozen, printable, comparable. It checks its own
structure when built (names, kinds, symbols) and its numbers when bound to
parameter values (:meth:`System.resolve`): every volume positive over the
slow variable's reachable range, lost volumes between 0 and the total, every
declared :class:`Constraint` positive.
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from ..errors import DescriptionError, ParameterError
from .components import Component, Ergodic, Leaky, Trapped
from .parameters import Parameter, resolve
from .rules import LeakyCapture, ReturnRelease, Rule, Schedule
from .symbols import w as w_symbol
from .symbols import y as y_symbol

#: Points at which volumes and constraints are checked across the reachable range.
_CHECK_POINTS = 2001
#: (system, parameter values) whose check passed in this process
_CHECKED: dict[tuple, bool] = {}


def lazy_table(module: str) -> Callable[[Mapping[str, float]], Any]:
    """``module.build_table``, imported on first use.

    Descriptions load with every command; a billiard table pulls in the compiled
    direct simulation, which only ``direct``/``compare``/``reproduce`` need.
    """

    def build(params: Mapping[str, float]) -> Any:
        return importlib.import_module(module).build_table(params)

    build.__qualname__ = build.__name__ = f"lazy_table({module!r})"
    return build


def _symbol_hint(name: str) -> str:
    if name in (y_symbol.name, w_symbol.name):
        return f"`from slowfast.spec import {name}` instead of a symbol of your own"
    return f"sympy.Symbol({name!r}, real=True) (or Parameter.symbol)"


@dataclass(frozen=True)
class Constraint:
    """``expr`` (in ``y`` and parameters) must be positive wherever the bar can be."""

    expr: sp.Expr
    message: str

    def __post_init__(self) -> None:
        object.__setattr__(self, "expr", sp.sympify(self.expr))


@dataclass(frozen=True)
class System:
    """Description of a slow-fast system.

    ``potential`` is the slow potential ``U(y)``, ``energy`` the total energy ``E``
    (usually a parameter symbol), ``d`` the number of fast degrees of freedom that
    exchange energy. ``table`` optionally builds the billiard table for the direct
    simulation from resolved parameters.
    """

    name: str
    summary: str
    d: int
    parameters: tuple[Parameter, ...]
    potential: sp.Expr
    energy: sp.Expr
    components: tuple[Component, ...]
    rules: tuple[Rule, ...] = ()
    constraints: tuple[Constraint, ...] = ()
    table: Callable[[Mapping[str, float]], Any] | None = field(default=None, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "parameters", tuple(self.parameters))
        object.__setattr__(self, "components", tuple(self.components))
        object.__setattr__(self, "rules", tuple(self.rules))
        object.__setattr__(self, "constraints", tuple(self.constraints))
        object.__setattr__(self, "potential", sp.sympify(self.potential))
        object.__setattr__(self, "energy", sp.sympify(self.energy))
        self._check_structure()

    # ------------------------------------------------------------------ structure
    def _check_structure(self) -> None:
        if not self.name.replace("-", "_").isidentifier():
            raise DescriptionError(f"system name {self.name!r} must be an identifier")
        if not isinstance(self.d, int) or self.d < 1:
            raise DescriptionError(f"{self.name}: d = {self.d!r} must be a positive integer")
        pnames = [p.name for p in self.parameters]
        if len(set(pnames)) != len(pnames):
            raise DescriptionError(f"{self.name}: duplicate parameter names in {pnames}")
        cnames = [c.name for c in self.components]
        if len(set(cnames)) != len(cnames):
            raise DescriptionError(f"{self.name}: duplicate component names in {cnames}")
        if not self.components:
            raise DescriptionError(f"{self.name}: a system needs at least one component")
        canonical = {p.name: p.symbol for p in self.parameters}
        canonical.update({y_symbol.name: y_symbol, w_symbol.name: w_symbol})
        for where, expr in self._expressions():
            extra = {s.name for s in expr.free_symbols} - set(canonical)
            if extra:
                raise DescriptionError(
                    f"{self.name}: {where} uses unknown symbol(s) {sorted(extra)}; "
                    f"declare them as parameters"
                )
            # sympy tells Symbol('k') from Symbol('k', real=True): a symbol with the
            # right name but other assumptions is never substituted, and would only
            # fail much later as "Cannot convert expression to float"
            for s in sorted(expr.free_symbols, key=lambda s: s.name):
                if s != canonical[s.name]:
                    raise DescriptionError(
                        f"{self.name}: {where} uses the symbol {s.name!r} without the "
                        f"system's assumptions; write {_symbol_hint(s.name)}"
                    )
        self._check_rules()

    def _expressions(self):
        yield "potential", self.potential
        yield "energy", self.energy
        for c in self.components:
            if isinstance(c, Ergodic):
                yield f"{c.name}.volume", c.volume
            elif isinstance(c, Leaky):
                yield f"{c.name}.volume", c.volume
                yield f"{c.name}.lost_volume", c.lost_volume
                yield f"{c.name}.control", c.control
        for r in self.rules:
            if isinstance(r, Schedule):
                yield "schedule.period", r.period
                for i, s in enumerate(r.stages):
                    yield f"schedule.stages[{i}].fraction", s.fraction
        for i, c in enumerate(self.constraints):
            yield f"constraints[{i}]", c.expr

    def _check_rules(self) -> None:
        kinds = {c.name: type(c) for c in self.components}

        def need(name: str, kind: type, rule: str) -> None:
            if name not in kinds:
                raise DescriptionError(f"{self.name}: {rule} names unknown component {name!r}")
            if kinds[name] is not kind:
                raise DescriptionError(
                    f"{self.name}: {rule} needs {name!r} to be {kind.__name__}, "
                    f"not {kinds[name].__name__}"
                )

        schedules = [r for r in self.rules if isinstance(r, Schedule)]
        if len(schedules) > 1:
            raise DescriptionError(f"{self.name}: at most one schedule")
        for r in self.rules:
            if isinstance(r, Schedule):
                for c in r.components:
                    if c not in kinds:
                        raise DescriptionError(
                            f"{self.name}: schedule names unknown component {c!r}"
                        )
                    if kinds[c] is not Ergodic:
                        raise DescriptionError(
                            f"{self.name}: scheduled components must be Ergodic, {c!r} is not"
                        )
            elif isinstance(r, LeakyCapture):
                need(r.source, Leaky, "LeakyCapture.source")
                need(r.target, Trapped, "LeakyCapture.target")
            elif isinstance(r, ReturnRelease):
                need(r.source, Trapped, "ReturnRelease.source")
                need(r.target, Leaky, "ReturnRelease.target")
            else:
                raise DescriptionError(f"{self.name}: unknown rule {r!r}")
        if schedules and any(not isinstance(r, Schedule) for r in self.rules):
            raise DescriptionError(f"{self.name}: schedules cannot be mixed with capture rules yet")
        if not schedules and len(self.components) > 1:
            starts = {r.source for r in self.rules if isinstance(r, LeakyCapture)}
            if not starts:
                raise DescriptionError(
                    f"{self.name}: several components but no rule moves between them"
                )

    # ------------------------------------------------------------------ accessors
    @property
    def schedule(self) -> Schedule | None:
        return next((r for r in self.rules if isinstance(r, Schedule)), None)

    def component(self, name: str) -> Component:
        for c in self.components:
            if c.name == name:
                return c
        raise KeyError(name)

    @property
    def symbols(self) -> dict[str, sp.Symbol]:
        return {p.name: p.symbol for p in self.parameters}

    # ------------------------------------------------------------------ numbers
    def resolve(self, values: Mapping[str, float] | None = None) -> dict[str, float]:
        """Parameter values (defaults filled in), checked against ranges and the physics.

        A check that passed is remembered (in this process, and in the compile cache
        for later ones): commands resolve the same values several times.
        """
        params = resolve(self.parameters, values)
        key = (self, tuple(sorted(params.items())))
        if key not in _CHECKED:
            from ..cache import memo

            memo("checked-values", key, lambda: self.check_values(params) or True)
            _CHECKED[key] = True
        return dict(params)

    def total_energy(self, params: Mapping[str, float]) -> float:
        return float(self._num(self.energy, params))

    def reachable_range(self, params: Mapping[str, float]) -> tuple[float, float]:
        """The interval where ``U(y) <= E``: every position the slow variable can reach."""
        from scipy import optimize

        U = sp.lambdify(y_symbol, self._subs(self.potential, params), "math")
        E = self.total_energy(params)
        res = optimize.minimize_scalar(U, bracket=(-1.0, 0.0, 1.0))
        y0 = float(res.x)
        if U(y0) > E:
            raise ParameterError(f"{self.name}: the total energy E = {E} is below min U = {U(y0)}")

        def edge(direction: float) -> float:
            step = 1e-3
            while U(y0 + direction * step) <= E:
                step *= 2
                if step > 1e9:
                    raise DescriptionError(f"{self.name}: U(y) does not confine the slow variable")
            return optimize.brentq(lambda s: U(y0 + direction * s) - E, 0.0, step, xtol=1e-15)

        return y0 - edge(-1.0), y0 + edge(1.0)

    def check_values(self, params: Mapping[str, float]) -> None:
        lo, hi = self.reachable_range(params)
        ys = np.linspace(lo, hi, _CHECK_POINTS)
        for c in self.components:
            if isinstance(c, Ergodic):
                self._positive(c.volume, ys, params, f"volume V_{c.name}(y)")
            elif isinstance(c, Leaky):
                self._positive(c.volume, ys, params, f"volume V_{c.name}(y)")
                lost = self._grid(c.lost_volume_of_y, ys, params)
                if np.any(lost < -1e-12) or not np.all(np.isfinite(lost)):
                    raise ParameterError(
                        f"{self.name}: lost volume of {c.name} is negative or undefined on "
                        f"[{lo:.4g}, {hi:.4g}]"
                    )
                self._positive(c.chaotic_volume, ys, params, f"chaotic volume of {c.name}")
        sched = self.schedule
        if sched is not None:
            if self._num(sched.period, params) <= 0:
                raise ParameterError(f"{self.name}: schedule period must be positive")
            for s in sched.stages:
                f = self._num(s.fraction, params)
                if not 0.0 <= f <= 1.0:
                    raise ParameterError(
                        f"{self.name}: stage fraction {s.fraction} = {f} is outside [0, 1]"
                    )
        for con in self.constraints:
            self._positive(con.expr, ys, params, con.message)

    def _positive(self, expr, ys, params, what: str) -> None:
        vals = self._grid(expr, ys, params)
        if not np.all(np.isfinite(vals)) or np.any(vals <= 0):
            bad = ys[np.argmax(~np.isfinite(vals) | (vals <= 0))]
            raise ParameterError(
                f"{self.name}: {what} is not positive over the reachable range "
                f"[{ys[0]:.4g}, {ys[-1]:.4g}] (fails at y = {bad:.4g}) with these parameters"
            )

    def _subs(self, expr, params):
        return expr.subs({p.symbol: params[p.name] for p in self.parameters})

    def _num(self, expr, params) -> float:
        return float(self._subs(expr, params))

    def _grid(self, expr, ys, params) -> np.ndarray:
        """``expr`` on the grid ``ys``; NaN where it is not real (the callers then name it)."""
        f = sp.lambdify(y_symbol, self._subs(expr, params), "numpy")
        with np.errstate(all="ignore"):
            vals = np.asarray(f(ys))
            # a substituted square root of a negative number is sympy's I: complex values
            # mean the description is undefined there, not a crash
            if np.iscomplexobj(vals):
                real = vals.real
                vals = np.where(np.abs(vals.imag) <= 1e-12 * (1.0 + np.abs(real)), real, np.nan)
            return np.broadcast_to(np.asarray(vals, dtype=float), ys.shape)

    # ------------------------------------------------------------------ text
    def __str__(self) -> str:
        comps = ", ".join(f"{c.name} ({type(c).__name__.lower()})" for c in self.components)
        return f"{self.name} (d={self.d}): {self.summary} [components: {comps}]"
