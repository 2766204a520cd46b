"""A prescribed slow motion ``y(t)``: what a driven run is given, not part of any plugin.

A :class:`PrescribedMotion` is a sympy expression in the time symbol :data:`slowfast.spec.t`
(text is read by :func:`slowfast.spec.expressions.parse_expression`, never evaluated)
with every other symbol given a value (``motion("A*sin(Omega*t)", A=0.1, Omega=9)`` or
``motion("0.1*sin(9*t)")``). Its period is derived by :func:`sympy.periodicity` or given,
and checked numerically on a grid. :meth:`PrescribedMotion.check` requires it real and
finite with a finite derivative, inside the open reachable range of the system's slow
variable (``U(y) < E``), where every component's constraints were checked and the laws
are tabulated; every check raises a one-line :class:`~slowfast.errors.ParameterError`
naming the motion and the allowed range.

The engines get numpy functions ``y``, ``dy`` (and ``d2y``) and
:meth:`PrescribedMotion.module`, a generated module with the jitted ``y_of_t(t)``,
``dy_of_t(t)``, ``d2y_of_t(t)`` and ``d3y_of_t(t)`` that kernel templates bind with
``import motion  # slowfast: bind`` (the constants ``mp`` as an array argument); also
:meth:`~PrescribedMotion.turning_times`, :meth:`~PrescribedMotion.crossing_times` and
:meth:`~PrescribedMotion.max_speed` (from which ``epsilon`` sets the particle's speed).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from typing import Any

import numpy as np
import sympy as sp
from scipy import optimize
from sympy.core.function import AppliedUndef

from ..arguments import arg as _arg
from ..errors import ParameterError
from ..spec.expressions import parse_expression
from ..spec.symbols import t as t_symbol

#: grid points per period (or per unit time for an aperiodic motion, at least 4096 in all)
GRID_PER_PERIOD = 4096
#: a given or derived period must reproduce y to this (relative to the motion's size)
PERIOD_TOL = 1e-9
#: most grid points a check of an aperiodic motion may take (200 per unit time)
MAX_GRID = 10**7


def _fmt(x: float) -> str:
    return f"{x:.6g}"


@dataclass(frozen=True)
class PrescribedMotion:
    """``y(t)`` with numbers only; ``period`` ``None`` when it is not periodic (or sympy
    cannot tell and none was given)."""

    expr: sp.Expr
    text: str
    period: float | None = None
    period_source: str = ""  # "derived" | "given" | ""
    values: dict[str, float] = field(default_factory=dict, compare=False)

    # ------------------------------------------------------------------ numbers
    @cached_property
    def _funcs(self) -> tuple[Any, Any, Any]:
        d1 = sp.diff(self.expr, t_symbol)
        d2 = sp.diff(d1, t_symbol)
        return tuple(_vectorised(e) for e in (self.expr, d1, d2))

    def y(self, t: np.ndarray | float) -> np.ndarray:
        return self._funcs[0](t)

    def dy(self, t: np.ndarray | float) -> np.ndarray:
        return self._funcs[1](t)

    def d2y(self, t: np.ndarray | float) -> np.ndarray:
        return self._funcs[2](t)

    def span(self, t_max: float | None = None) -> tuple[float, float]:
        """The times a check covers: one period, else ``[0, t_max]``."""
        if self.period is not None:
            return 0.0, float(self.period)
        if t_max is None:
            raise ParameterError(f"{_arg('motion')} y(t) = {self.text} is not periodic (no "
                                 "period derived or given): give a period, or a t_max to "
                                 "check it over")
        return 0.0, float(t_max)

    def grid(self, t_max: float | None = None) -> np.ndarray:
        a, b = self.span(t_max)
        if self.period is not None:
            return np.linspace(a, b, GRID_PER_PERIOD + 1)
        want = (b - a) * 200
        if not want <= MAX_GRID:  # before the grid is allocated
            raise ParameterError(
                f"{_arg('motion')} y(t) = {self.text} is not periodic, so it is checked at "
                f"200 points per unit time over [0, {_arg('t_max')}]: {want:.3g} points for "
                f"{_arg('t_max')} = {b:g}, more than {MAX_GRID:g}; give its {_arg('period')} "
                f"if it has one, or a {_arg('t_max')} of at most {MAX_GRID / 200:g}")
        return np.linspace(a, b, max(GRID_PER_PERIOD + 1, int(math.ceil(want)) + 1))

    def turning_times(self, t_max: float | None = None) -> np.ndarray:
        """Times in the span where ``y'`` changes sign (sorted; refined to round-off).

        Periodic motions: in ``[0, P)``, a turning point at ``t = 0`` included.
        """
        return self._roots(self.dy, t_max)

    def crossing_times(self, level: float, t_max: float | None = None) -> np.ndarray:
        """Times in the span where ``y(t) - level`` changes sign (as :meth:`turning_times`)."""
        return self._roots(lambda s: self.y(s) - level, t_max)

    def _roots(self, f, t_max: float | None) -> np.ndarray:
        ts = self.grid(t_max)
        if self.period is None:
            return _sign_changes(f, ts)
        P = float(self.period)
        h = ts[1] - ts[0]
        # one grid cell before 0, so that a root at t = 0 (= P) is bracketed once
        roots = np.mod(_sign_changes(f, np.concatenate([[-h], ts[:-1]])), P)
        roots[roots > P * (1.0 - 1e-13)] = 0.0  # a root at P is the root at 0
        return np.unique(roots)

    def extremes(self, t_max: float | None = None) -> tuple[tuple[float, float],
                                                             tuple[float, float]]:
        """``((t_min, y_min), (t_max, y_max))`` over the span (grid, ends and turning points)."""
        ts = np.concatenate([self.grid(t_max), self.turning_times(t_max)])
        ys = self.y(ts)
        i, j = int(np.argmin(ys)), int(np.argmax(ys))
        return (float(ts[i]), float(ys[i])), (float(ts[j]), float(ys[j]))

    def max_speed(self, t_max: float | None = None) -> float:
        """``max |y'(t)|`` over the span (grid maximum refined by a bounded search)."""
        return self.derivative_bound(1, t_max)

    def derivative_bound(self, order: int, t_max: float | None = None) -> float:
        """``max |d^order y / dt^order|`` over the span (one period, else ``[0, t_max]``):
        the grid maximum refined by a bounded search around it. Direct kernels bound the
        wall's speed and acceleration with these (conservative root searches)."""
        f = self._funcs[order] if order <= 2 else _vectorised(sp.diff(self.expr, t_symbol, order))
        ts = self.grid(t_max)
        vals = np.abs(f(ts))
        i = int(np.argmax(vals))
        lo, hi = ts[max(i - 1, 0)], ts[min(i + 1, len(ts) - 1)]
        best = float(vals[i])
        if hi > lo:
            res = optimize.minimize_scalar(lambda s: -abs(float(f(s))), bounds=(lo, hi),
                                           method="bounded", options={"xatol": 1e-13})
            best = max(best, -float(res.fun))
        return best

    def mean(self) -> float:
        """Time average over one period (periodic motions only): the mean over a uniform
        grid of the period, exact for trigonometric polynomials of degree below 4096 and
        spectrally accurate for smooth periodic motions."""
        P = self.need_period("its mean")
        ys = self.y(np.linspace(0.0, P, 4 * GRID_PER_PERIOD, endpoint=False))
        val = float(np.mean(ys))
        return 0.0 if abs(val) < 1e-13 * max(float(np.max(np.abs(ys))), 1e-300) else val

    def need_period(self, what: str) -> float:
        """The period, or a one-line error saying that ``what`` needs one."""
        if self.period is None:
            raise ParameterError(
                f"{_arg('motion')} y(t) = {self.text} is not periodic (sympy finds no period "
                f"and none was given), but {what} needs a period; give one with "
                f"{_arg('period')} if it has one")
        return float(self.period)

    # ------------------------------------------------------------------ checks
    def check(self, lo: float, hi: float, where: str, t_max: float | None = None) -> None:
        """Real, finite, differentiable, and strictly inside ``(lo, hi)`` over the span.

        ``where`` names the system in the message (``"rob"``).
        """
        ts = self.grid(t_max)
        with np.errstate(all="ignore"):
            ys = self.y(ts)
            vs = self.dy(ts)
        for name, vals in (("y(t)", ys), ("y'(t)", vs)):
            bad = ~np.isfinite(vals)
            if bad.any():
                t_bad = float(ts[np.argmax(bad)])
                raise ParameterError(
                    f"{_arg('motion')} y(t) = {self.text}: {name} is not a finite real number "
                    f"at t = {_fmt(t_bad)}; a motion must be finite and differentiable")
        self.check_inside(lo, hi, t_max, f"the allowed range ({_fmt(lo)}, {_fmt(hi)}) of "
                          f"{where} (its reachable range U(y) < E, where every component's "
                          "volume and the table are checked)")

    def check_inside(self, lo: float, hi: float, t_max: float | None, within: str) -> None:
        """``y(t)`` strictly inside ``(lo, hi)`` over the span (the higher end is checked
        first); ``within`` names the range in the message."""
        (t_lo, y_lo), (t_hi, y_hi) = self.extremes(t_max)
        for t_at, y_at in ((t_hi, y_hi), (t_lo, y_lo)):
            if not lo < y_at < hi:
                raise ParameterError(
                    f"{_arg('motion')} y(t) = {self.text} reaches y = {_fmt(y_at)} at t = "
                    f"{_fmt(t_at)}, outside {within}")

    @cached_property
    def structure(self) -> tuple[sp.Expr, tuple[sp.Symbol, ...], np.ndarray]:
        """``(expr, symbols, values)``: ``y(t)`` with every float constant replaced by a
        symbol ``p<i>`` (in the order they appear), and those constants' values.

        The generated module is made from the structure alone, so motions that differ
        only in their float constants (``0.05*sin(9*t)``, ``0.1*sin(9*t)``) share one
        module and one compiled kernel; the values travel as an array argument.
        """
        floats = list(dict.fromkeys(a for a in sp.preorder_traversal(self.expr)
                                    if isinstance(a, sp.Float)))
        syms = tuple(sp.Symbol(f"p{i}", real=True) for i in range(len(floats)))
        struct = self.expr.xreplace(dict(zip(floats, syms, strict=True)))
        return struct, syms, np.array([float(f) for f in floats], dtype=np.float64)

    @property
    def constants(self) -> np.ndarray:
        """The values of :attr:`structure`'s symbols: the array kernels pass as ``mp``."""
        return np.ascontiguousarray(self.structure[2])

    def module(self):
        """The generated module of jitted ``y_of_t(t, mp)``, ``dy_of_t(t, mp)``,
        ``d2y_of_t(t, mp)``, ``d3y_of_t(t, mp)`` (``mp`` = :attr:`constants`), made from
        :attr:`structure`."""
        from ..cache import generated_module
        from ..symbolic import codegen

        struct, syms, _ = self.structure
        args = (t_symbol, *syms)
        unpack = "".join(f", mp[{i}]" for i in range(len(syms)))
        src, e = [], struct
        for name in ("y_of_t", "dy_of_t", "d2y_of_t", "d3y_of_t"):  # y and its derivatives
            src.append(codegen.function_source(f"_{name}", e, args))
            src.append(f"@jit\ndef {name}(t, mp):\n    return _{name}(t{unpack})\n")
            e = sp.diff(e, t_symbol)
        header = (f'"""Prescribed motion y(t) = {sp.sstr(struct)} (constants p_i passed as '
                  'mp).\n\nGenerated by slowfast.driven.motion; do not edit.\n"""\n')
        return generated_module("motion", header + codegen.MODULE_HEADER
                                + f"\nN_CONSTANTS = {len(syms)}\n\n" + "\n".join(src))

    def as_dict(self) -> dict[str, object]:
        return {"motion": self.text, "motion_expr": sp.sstr(self.expr),
                "motion_period": float("nan") if self.period is None else float(self.period),
                "motion_period_source": self.period_source or "none",
                **{f"motion_{k}": float(v) for k, v in self.values.items()}}

    def scaled(self, s: float, about: float) -> PrescribedMotion:
        """``about + s (y(t) - about)``: the same shape with its deviation scaled by ``s``."""
        e = sp.Float(about) + sp.Float(s) * (self.expr - sp.Float(about))
        return PrescribedMotion(e, f"{about:g} + {s:g}*(({self.text}) - {about:g})", self.period,
                      self.period_source, dict(self.values))

    def __str__(self) -> str:
        per = "" if self.period is None else f", period {self.period:.6g}"
        return f"y(t) = {self.text}{per}"


def _vectorised(expr: sp.Expr):
    try:
        f = sp.lambdify(t_symbol, expr, "numpy")
    except Exception as exc:  # sympy cannot print it as numpy code
        raise ParameterError(f"{_arg('motion')} y(t) = {sp.sstr(expr)} cannot be evaluated "
                             f"numerically ({type(exc).__name__})") from None

    def g(t):
        arr = np.asarray(t, dtype=float)
        with np.errstate(all="ignore"):
            out = np.asarray(f(arr))
        if np.iscomplexobj(out):
            out = np.where(np.abs(out.imag) > 0, np.nan, out.real)
        return np.broadcast_to(out.astype(float), arr.shape).copy() if arr.shape else float(out)

    return g


def _sign_changes(f, ts: np.ndarray) -> np.ndarray:
    """Roots (by bisection to round-off) of sign changes of ``f`` between grid points,
    zeros on the grid kept as they are; stretches where ``f`` is 0 do not count."""
    s = np.sign(np.asarray(f(ts), dtype=float))
    nonzero = np.nonzero(s != 0)[0]
    out: list[float] = []
    for i, j in zip(nonzero[:-1], nonzero[1:], strict=True):
        if s[i] != s[j]:
            if i < j - 1:  # zeros in between: the change is inside that stretch
                out.append(float(0.5 * (ts[i + 1] + ts[j - 1])))
            else:
                out.append(_bisect_sign(f, ts[i], ts[j], s[i]))
    return np.array(sorted(out))


def _bisect_sign(f, a: float, b: float, sa: float) -> float:
    for _ in range(200):
        m = 0.5 * (a + b)
        if m <= a or m >= b:
            break
        fm = float(f(m))
        if fm == 0.0:
            return m
        a, b = (m, b) if np.sign(fm) == sa else (a, m)
    return 0.5 * (a + b)


def _parse(text: str | sp.Expr) -> sp.Expr:
    if isinstance(text, sp.Basic):
        expr = text
    else:
        # parsed, never evaluated: a motion may come from someone else's spec
        expr = parse_expression(text, what=_arg("motion"), symbols={"t": t_symbol},
                                kind="an expression in t, e.g. '0.1*sin(9*t)'")
    if not isinstance(expr, sp.Expr):
        raise ParameterError(f"{_arg('motion')} = {text!r} is not an expression in t")
    # a symbol named t but without real=True (sympy.Symbol('t')) is the time all the same
    ts = [s for s in expr.free_symbols if s.name == "t" and s != t_symbol]
    return expr.subs({s: t_symbol for s in ts})


def motion(text: str | sp.Expr | PrescribedMotion, period: float | None = None,
           **values: float) -> PrescribedMotion:
    """A checked :class:`PrescribedMotion` from an expression in ``t`` and values for its other
    symbols; ``period`` overrides sympy's (checked numerically either way)."""
    if isinstance(text, PrescribedMotion):
        if values:
            raise ParameterError(f"{_arg('motion')}: values {sorted(values)} given for a "
                                 "motion that has none left to set")
        if period is None or (text.period is not None and abs(period - text.period) == 0):
            return text
        return motion(text.expr, period, **text.values)
    raw = _parse(text)
    shown = text if isinstance(text, str) else sp.sstr(text)
    names = {s.name: s for s in raw.free_symbols}
    unused = sorted(set(values) - set(names))
    if unused:
        raise ParameterError(f"{_arg('motion')} y(t) = {shown}: value(s) given for "
                             f"{', '.join(unused)}, which the expression does not use")
    nums: dict[str, float] = {}
    for k, v in values.items():
        try:
            x = float(v)
        except (TypeError, ValueError):
            raise ParameterError(f"{_arg('motion')} parameter {k} = {v!r} must be a "
                                 "number") from None
        if not math.isfinite(x):
            raise ParameterError(f"{_arg('motion')} parameter {k} = {v} must be finite")
        nums[k] = x
    expr = raw.subs({names[k]: sp.Float(v) if not float(v).is_integer() else sp.Integer(int(v))
                     for k, v in nums.items()})
    extra = sorted(s.name for s in expr.free_symbols if s != t_symbol)
    if extra:
        raise ParameterError(
            f"{_arg('motion')} y(t) = {shown} uses unknown symbol(s) {', '.join(extra)}; a "
            f"motion is a function of t alone (give the others values with "
            f"{_arg('motion_values')}, e.g. {extra[0]}=0.1)")
    undefined = sorted({type(f).__name__ for f in expr.atoms(AppliedUndef)})
    if undefined:
        raise ParameterError(
            f"{_arg('motion')} y(t) = {shown} uses unknown function(s) {', '.join(undefined)}; "
            "use sympy's functions (sin, cos, exp, Abs, Piecewise, ...)")
    if t_symbol not in expr.free_symbols:
        raise ParameterError(f"{_arg('motion')} y(t) = {shown} does not depend on t: "
                             "nothing moves the wall")
    if expr.has(sp.zoo, sp.oo, -sp.oo, sp.nan):
        raise ParameterError(f"{_arg('motion')} y(t) = {shown} is not finite")
    d = expr
    for order in (1, 2, 3):  # the kernels evaluate the first three derivatives as functions
        d = sp.diff(d, t_symbol)
        if d.has(sp.DiracDelta):
            raise ParameterError(
                f"{_arg('motion')} y(t) = {shown} has a jump in "
                f"{'y(t) itself' if order == 1 else f'its derivative of order {order - 1}'} "
                "(sign, Abs, Min or Max of a function that changes sign); a wall's motion "
                "must have continuous derivatives up to the second")
    if period is not None:
        try:
            P = float(period)
        except (TypeError, ValueError):
            raise ParameterError(f"{_arg('period')} = {period!r} must be a number") from None
        if not (math.isfinite(P) and P > 0):
            raise ParameterError(f"{_arg('period')} = {period} must be a finite number > 0")
        source = "given"
    else:
        P = _derived_period(expr)
        source = "derived" if P is not None else ""
    m = PrescribedMotion(expr, shown, P, source, nums)
    if P is not None:
        _check_period(m, P, source)
    return m


#: sympy's periodicity is asked only of motions with at most this many trigonometric
#: functions, each of ``a*t + b`` with ``|a|`` and its denominator at most MAX_COEFFICIENT:
#: beyond, its simplification can run for minutes (``0.1*sin(2**100*t)``, a sum of 100
#: harmonics), and :func:`_trig_period` derives the period instead.
MAX_TRIG_ATOMS = 12
MAX_COEFFICIENT = 10**6
_TRIG = (sp.sin, sp.cos, sp.tan, sp.cot, sp.sec, sp.csc)


def _trig_period(expr: sp.Expr, atoms: list) -> float | None:
    """The period of a function of ``sin/cos/... (a_i t + b_i)`` alone: the least common
    multiple of the ``2 pi / |a_i|`` (``pi / |a_i|`` for tan and cot) when their ratios are
    rational with small denominators, else ``None``. A multiple of the least period where
    sympy would find a smaller one (``sin(t)**2``); the period is checked numerically
    either way."""
    if not atoms:
        return None
    dummies = {a: sp.Dummy() for a in atoms}
    if t_symbol in expr.xreplace(dummies).free_symbols:
        return None  # t outside the trigonometric functions: not periodic this way
    periods = []
    for a in atoms:
        arg = a.args[0]
        rate = sp.diff(arg, t_symbol)
        if rate.free_symbols or sp.diff(rate, t_symbol) != 0:
            return None
        try:
            w = abs(float(rate))
        except (TypeError, ValueError):
            return None
        if not (math.isfinite(w) and w > 0):
            return None
        periods.append((math.pi if isinstance(a, (sp.tan, sp.cot)) else 2 * math.pi) / w)
    from fractions import Fraction

    base = periods[0]
    num, den = 1, 0
    for P in periods:
        r = Fraction(P / base).limit_denominator(1000)
        if r == 0 or abs(float(r) - P / base) > 1e-12 * (P / base):
            return None
        num = math.lcm(num, r.numerator)
        den = math.gcd(den, r.denominator)
        if num > MAX_COEFFICIENT:
            return None
    return base * num / den


def _derived_period(expr: sp.Expr) -> float | None:
    atoms = sorted(expr.atoms(*_TRIG), key=sp.default_sort_key)
    for a in atoms:
        rate = sp.diff(a.args[0], t_symbol)
        big = len(atoms) > MAX_TRIG_ATOMS or (rate.is_Number and (
            abs(rate) > MAX_COEFFICIENT or (rate.is_Rational and rate.q > MAX_COEFFICIENT)))
        if big:
            return _trig_period(expr, atoms)
    try:
        per = sp.periodicity(expr, t_symbol)
    except (NotImplementedError, ValueError, TypeError, RecursionError):
        return None
    try:
        P = float(per)  # None: TypeError; 0 is refused below
    except (TypeError, ValueError):
        return None
    return P if math.isfinite(P) and P > 0 else None


def _check_period(m: PrescribedMotion, P: float, source: str) -> None:
    ts = np.linspace(0.0, P, GRID_PER_PERIOD + 1)
    with np.errstate(all="ignore"):
        a, b = m.y(ts), m.y(ts + P)
    scale = 1.0 + float(np.nanmax(np.abs(a))) if np.isfinite(a).any() else 1.0
    diff = np.abs(a - b)
    if not np.all(np.isfinite(diff)):
        return  # the finiteness check (PrescribedMotion.check) says where
    worst = int(np.argmax(diff))
    which = f"{_arg('period')}" if source == "given" else "period"
    if diff[worst] > PERIOD_TOL * scale:
        raise ParameterError(
            f"{_arg('motion')} y(t) = {m.text} is not periodic with the {source} "
            f"{which} {_fmt(P)}: y(t + P) - y(t) = {diff[worst]:.3g} at t = "
            f"{_fmt(float(ts[worst]))}")
    # y(t + P) = y(t) holds trivially where t + P rounds to t: a period far below the
    # motion's time scale passes the test above. Over one period a periodic motion takes
    # every value it ever takes, so a wider window must not leave the period's range.
    tw = np.linspace(0.0, 2.0 * P + 1.0, GRID_PER_PERIOD + 1)
    with np.errstate(all="ignore"):
        yw = m.y(tw)
    if not np.isfinite(yw).all():
        return
    lo, hi = float(np.min(a)), float(np.max(a))
    out = np.maximum(yw - hi, lo - yw)
    i = int(np.argmax(out))
    if out[i] > 1e-3 * max(float(np.ptp(yw)), 1e-300):
        raise ParameterError(
            f"{_arg('motion')} y(t) = {m.text} is not periodic with the {source} {which} "
            f"{_fmt(P)}: y({_fmt(float(tw[i]))}) = {_fmt(float(yw[i]))} lies outside the "
            f"values [{_fmt(lo)}, {_fmt(hi)}] it takes over one period")


def free_bar_motion(k: float, y_b: float, v_b: float) -> PrescribedMotion:
    """The harmonic motion a free springy bar of spring constant ``k`` makes from
    ``(y_b, v_b)``: ``R cos(w t + phi)``, ``w = sqrt(k)`` (a bar at rest gets a small
    motion through its rest point). ``slowfast stress --driven`` moves its walls so: the
    springy cases' hard states (a bar at its turning point, a particle riding it) carry
    over."""
    w = math.sqrt(k)
    R = math.hypot(y_b, v_b / w)
    if not R > 0.0:
        R, phi = 1e-3, 0.5 * math.pi
    else:
        phi = math.atan2(-v_b / w, y_b)
    if phi <= 0.0:
        phi += 2.0 * math.pi  # a float phase that is not 0, so every motion has one structure
    return motion(sp.Float(R) * sp.cos(sp.Float(w) * t_symbol + sp.Float(phi)),
                  period=2 * math.pi / w)


__all__ = ["PrescribedMotion", "free_bar_motion", "motion"]
