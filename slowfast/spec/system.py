"""A whole slow-fast system: slow potential, energy, fast components, rules.

A :class:`System` is data: frozen, printable, comparable. It checks its own
structure when built (names, kinds, symbols) and its numbers when bound to
parameter values (:meth:`System.resolve`): every volume positive over the
slow variable's reachable range, lost volumes between 0 and the total, every
declared :class:`Constraint` positive.
"""

from __future__ import annotations

import importlib
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import sympy as sp

from ..errors import DescriptionError, ParameterError
from .components import Component, Ergodic, Leaky, Trapped
from .orbit import BarPotential, _last_inside
from .parameters import Parameter, resolve
from .rules import LeakyCapture, ReturnRelease, Rule, Schedule
from .symbols import w as w_symbol
from .symbols import y as y_symbol

#: Points at which volumes and constraints are checked across the reachable range.
_CHECK_POINTS = 2001
#: (system, parameter values) whose check passed in this process
_CHECKED: dict[tuple, bool] = {}
#: (system, parameter values) -> its BarPotential, found once per process
_BARS: dict[tuple, BarPotential] = {}
#: Where U and the volumes are sampled to find the minimum and the volumes' zeros
_SAMPLES = np.unique(np.concatenate([-np.logspace(-8, 8, 1601), [0.0], np.logspace(-8, 8, 1601),
                                     np.linspace(-4.0, 4.0, 801)]))


def _vectorised(f: Callable) -> Callable[[np.ndarray], np.ndarray]:
    """A numpy-lambdified ``U`` that returns an array of the argument's shape (a constant
    expression lambdifies to a scalar)."""

    def U(s):
        s = np.asarray(s, dtype=float)
        with np.errstate(all="ignore"):
            out = np.asarray(f(s), dtype=float)
        return np.broadcast_to(out, s.shape) if out.shape != s.shape else out

    return U


def _quadratic(expr: sp.Expr) -> tuple[float, float] | None:
    """``(k, centre)`` if ``expr`` is exactly ``U0 + k (y - centre)**2 / 2`` with ``k > 0``."""
    try:
        poly = sp.Poly(expr, y_symbol)
    except (sp.PolynomialError, sp.GeneratorsNeeded):
        return None
    if poly.degree() != 2:
        return None
    try:
        a2, a1, _ = (float(c) for c in poly.all_coeffs())
    except TypeError:
        return None
    if not a2 > 0:
        return None
    return 2.0 * a2, (-a1 / (2.0 * a2) if a1 != 0 else 0.0)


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
        for name in ("parameters", "components", "rules", "constraints"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        for name in ("potential", "energy"):
            object.__setattr__(self, name, sp.sympify(getattr(self, name)))
        self._check_structure()

    # ------------------------------------------------------------------ structure
    def _check_structure(self) -> None:
        if not self.name.replace("-", "_").isidentifier():
            raise DescriptionError(f"system name {self.name!r} must be an identifier")
        if not isinstance(self.d, int) or self.d < 1:
            raise DescriptionError(f"{self.name}: d = {self.d!r} must be a positive integer")
        for kind, items in (("parameter", self.parameters), ("component", self.components)):
            names = [x.name for x in items]
            if len(set(names)) != len(names):
                raise DescriptionError(f"{self.name}: duplicate {kind} names in {names}")
        if not self.components:
            raise DescriptionError(f"{self.name}: a system needs at least one component")
        canonical = {**self.symbols, y_symbol.name: y_symbol, w_symbol.name: w_symbol}
        for where, expr in self._expressions():
            extra = {s.name for s in expr.free_symbols} - set(canonical)
            if extra:
                raise DescriptionError(f"{self.name}: {where} uses unknown symbol(s) "
                                       f"{sorted(extra)}; declare them as parameters")
            # sympy tells Symbol('k') from Symbol('k', real=True): a symbol with the
            # right name but other assumptions is never substituted, and would only
            # fail much later as "Cannot convert expression to float"
            for s in sorted(expr.free_symbols, key=lambda s: s.name):
                if s != canonical[s.name]:
                    raise DescriptionError(
                        f"{self.name}: {where} uses the symbol {s.name!r} without the "
                        f"system's assumptions; write {_symbol_hint(s.name)}")
        self._check_rules()

    def _expressions(self):
        yield "potential", self.potential
        yield "energy", self.energy
        for c in self.components:
            if isinstance(c, (Ergodic, Leaky)):
                yield f"{c.name}.volume", c.volume
            if isinstance(c, Leaky):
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

        def need(name: str, kind: type, rule: str, wrong: str = "") -> None:
            if name not in kinds:
                raise DescriptionError(f"{self.name}: {rule} names unknown component {name!r}")
            if kinds[name] is not kind:
                raise DescriptionError(f"{self.name}: " + (wrong or f"{rule} needs {name!r} to "
                                       f"be {kind.__name__}, not {kinds[name].__name__}"))

        schedules = [r for r in self.rules if isinstance(r, Schedule)]
        if len(schedules) > 1:
            raise DescriptionError(f"{self.name}: at most one schedule")
        for r in self.rules:
            if isinstance(r, Schedule):
                for c in r.components:
                    need(c, Ergodic, "schedule",
                         f"scheduled components must be Ergodic, {c!r} is not")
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
        if (not schedules and len(self.components) > 1
                and not any(isinstance(r, LeakyCapture) for r in self.rules)):
            raise DescriptionError(
                f"{self.name}: several components but no rule moves between them")

    # ------------------------------------------------------------------ accessors
    @property
    def schedule(self) -> Schedule | None:
        return next((r for r in self.rules if isinstance(r, Schedule)), None)

    def component(self, name: str) -> Component:
        return {c.name: c for c in self.components}[name]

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
        """The interval where ``U(y) <= E``: every position the slow variable can reach.

        The minimum of ``U`` is found from ``U`` sampled from ``-1e8`` to ``1e8`` (finer
        near 0) and refined as a root of ``U'`` (or by Brent's method where ``U'`` does
        not change sign); each end is then the root of ``U(y) = E`` bracketed by steps
        doubling outward from the minimum. A quadratic ``U`` has its minimum in closed
        form.

        Where ``U`` alone does not confine on one side (``g*y`` for a piston held up by its
        gas), the range ends on that side at the last position where every volume is still
        positive: the fast energy would be infinite beyond, so the gas holds the bar back.
        Where ``U`` confines, :meth:`resolve` checks that volumes stay positive up to ``U =
        E``, so a gas never shortens a range that ``U`` sets. A potential that confines on
        neither count raises :class:`~slowfast.errors.DescriptionError` naming the system.
        """
        return self.bar_potential(params).y_range

    def bar_potential(self, params: Mapping[str, float]) -> BarPotential:
        """``U`` at these parameter values with its minimum and reachable range (the bar's
        turning points, period and phase states: :class:`~slowfast.spec.orbit.BarPotential`)."""
        key = (self, tuple(sorted((k, float(v)) for k, v in params.items())))
        if key not in _BARS:
            _BARS[key] = self._find_bar_potential(params)
        return _BARS[key]

    def _find_bar_potential(self, params: Mapping[str, float]) -> BarPotential:
        from scipy import optimize

        expr = self._subs(self.potential, params)
        E = self.total_energy(params)
        U_math = sp.lambdify(y_symbol, expr, "math")
        U_vec = _vectorised(sp.lambdify(y_symbol, expr, "numpy"))

        def U(s: float) -> float:
            try:
                val = U_math(s)
            except (ArithmeticError, ValueError):
                return math.nan
            return float(val) if not isinstance(val, complex) else math.nan

        quad = _quadratic(expr)
        walls = [False, False]
        ends: list[float | None] = [None, None]
        if quad is not None:
            k, y0 = quad
        else:
            ys = _SAMPLES
            vals = self._grid(expr, ys, params)
            fin = np.isfinite(vals)
            if not fin.any():
                raise DescriptionError(f"{self.name}: the potential U(y) = {self.potential} "
                                       "is nowhere finite")
            i = int(np.argmin(np.where(fin, vals, np.inf)))
            falls = [i == 0 or not fin[i - 1], i == len(ys) - 1 or not fin[i + 1]]
            if not any(falls):
                y0 = self._refine_minimum(expr, U, ys[i - 1], ys[i], ys[i + 1])
            else:
                # U falls without bound (or to where it is undefined) on one side: only a
                # vanishing volume can stop the bar there
                side = 0 if falls[0] else 1
                inside = self._inside(ys, params) & fin
                cand = np.flatnonzero(inside)
                if len(cand) == 0:
                    raise self._unconfined(side, E)
                j = int(cand[np.argmin(vals[cand])])
                nxt = j - 1 if side == 0 else j + 1
                if not 0 <= nxt < len(ys) or inside[nxt]:
                    raise self._unconfined(side, E)
                y0 = self._wall(ys[j], ys[nxt], params)
                walls[side], ends[side] = True, y0
        U0 = U(y0)
        if not U0 <= E:
            raise ParameterError(f"{self.name}: the total energy E = {E} is below min U = {U0}")

        def edge(direction: float) -> float | None:
            step = 1e-3
            while True:
                val = U(y0 + direction * step)
                if val > E:
                    return optimize.brentq(lambda s: U(y0 + direction * s) - E, 0.0, step,
                                           xtol=1e-15)
                if not val <= E or step > 1e9:
                    return None
                step *= 2

        for side, direction in ((0, -1.0), (1, 1.0)):
            if ends[side] is None:
                s = edge(direction)
                if s is not None:
                    ends[side] = y0 + direction * s
                else:
                    ends[side], walls[side] = self._wall_towards(side, y0, params, E), True
        harmonic = None if quad is None else (quad[0], float(y0), float(U0))
        return BarPotential(U_vec, float(y0), (float(ends[0]), float(ends[1])), float(E),
                            (walls[0], walls[1]), harmonic)

    def _refine_minimum(self, expr, U, a: float, b: float, c: float) -> float:
        """The minimum between grid points ``a < b < c`` (``U(b)`` least of the three)."""
        from scipy import optimize

        dU = sp.lambdify(y_symbol, sp.diff(expr, y_symbol), "math")
        try:
            da, dc = float(dU(a)), float(dU(c))
        except (ArithmeticError, ValueError, TypeError):
            da = dc = math.nan
        if da < 0.0 < dc:
            # a root of U' is exact to rounding; Brent's minimiser only to sqrt(eps)
            return float(optimize.brentq(dU, a, c, xtol=1e-300, rtol=4 * np.finfo(float).eps))
        res = optimize.minimize_scalar(U, bounds=(a, c), method="bounded",
                                       options={"xatol": 1e-12 * max(1.0, abs(b))})
        return float(res.x)

    def volumes(self, params: Mapping[str, float], ys: np.ndarray) -> dict[str, np.ndarray]:
        """Each component's phase volume at the slow positions ``ys`` (NaN where it is not
        real), by name."""
        ys = np.asarray(ys, dtype=float)
        return {c.name: self._grid(c.volume, ys, params) for c in self.components
                if isinstance(c, (Ergodic, Leaky))}

    def _inside(self, ys: np.ndarray, params) -> np.ndarray:
        """Where every component's volume is positive and finite."""
        ok = np.ones(ys.shape, dtype=bool)
        for vals in self.volumes(params, ys).values():
            ok &= np.isfinite(vals) & (vals > 0)
        return ok

    def _wall(self, inside: float, outside: float, params) -> float:
        """The last position with every volume positive, between ``inside`` and ``outside``
        (bisection down to adjacent floats)."""
        volumes = [sp.lambdify(y_symbol, self._subs(c.volume, params), "math")
                   for c in self.components if isinstance(c, (Ergodic, Leaky))]

        def positive(s: float) -> bool:
            try:
                vals = [complex(f(s)) for f in volumes]
            except (ArithmeticError, ValueError):
                return False
            return all(abs(v.imag) <= 1e-12 * (1 + abs(v.real)) and math.isfinite(v.real)
                       and v.real > 0 for v in vals)

        return _last_inside(positive, float(inside), float(outside))

    def _wall_towards(self, side: int, y0: float, params, E: float) -> float:
        """The nearest vanishing volume beyond ``y0`` on ``side``, where ``U`` stays below ``E``."""
        grid = _SAMPLES
        ys = grid[grid < y0][::-1] if side == 0 else grid[grid > y0]
        inside = self._inside(ys, params)
        out = np.flatnonzero(~inside)
        if len(out) == 0:
            raise self._unconfined(side, E)
        j = int(out[0])
        wall = self._wall(y0 if j == 0 else ys[j - 1], ys[j], params)
        beyond = ys[:j]
        if len(beyond) and np.nanmax(self._grid(self.potential, beyond, params)) > E:
            raise self._unconfined(side, E)
        return wall

    def _unconfined(self, side: int, E: float) -> DescriptionError:
        towards = "-inf" if side == 0 else "+inf"
        return DescriptionError(
            f"{self.name}: the potential U(y) = {self.potential} does not confine the slow "
            f"variable towards y = {towards} at E = {E:g}: U stays below E there and no "
            "component's volume vanishes on that side")

    def bar_period(self, params: Mapping[str, float]) -> float:
        """The shortest period of the bar alone on ``U`` at energies up to ``E``, by
        quadrature (``2 pi / sqrt(k)`` for a quadratic ``U``); see
        :meth:`~slowfast.spec.orbit.BarPotential.frequency`."""
        return 2 * math.pi / self.bar_potential(params).frequency()

    def check_values(self, params: Mapping[str, float]) -> None:
        lo, hi = self.reachable_range(params)
        ys = np.linspace(lo, hi, _CHECK_POINTS)
        for c in self.components:
            if isinstance(c, (Ergodic, Leaky)):
                self._positive(c.volume, ys, params, f"volume V_{c.name}(y)")
            if isinstance(c, Leaky):
                lost = self._grid(c.lost_volume_of_y, ys, params)
                if np.any(lost < -1e-12) or not np.all(np.isfinite(lost)):
                    raise ParameterError(
                        f"{self.name}: lost volume of {c.name} is negative or undefined on "
                        f"[{lo:.4g}, {hi:.4g}]")
                self._positive(c.chaotic_volume, ys, params, f"chaotic volume of {c.name}")
        sched = self.schedule
        if sched is not None:
            if self._num(sched.period, params) <= 0:
                raise ParameterError(f"{self.name}: schedule period must be positive")
            for s in sched.stages:
                f = self._num(s.fraction, params)
                if not 0.0 <= f <= 1.0:
                    raise ParameterError(
                        f"{self.name}: stage fraction {s.fraction} = {f} is outside [0, 1]")
        for con in self.constraints:
            self._positive(con.expr, ys, params, con.message)

    def _positive(self, expr, ys, params, what: str) -> None:
        vals = self._grid(expr, ys, params)
        if not np.all(np.isfinite(vals)) or np.any(vals <= 0):
            bad = ys[np.argmax(~np.isfinite(vals) | (vals <= 0))]
            raise ParameterError(
                f"{self.name}: {what} is not positive over the reachable range "
                f"[{ys[0]:.4g}, {ys[-1]:.4g}] (fails at y = {bad:.4g}) with these parameters")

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
