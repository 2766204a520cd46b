"""The table's slow wall from the description's potential ``U(y)`` (Python side).

A plugin's table says where the bar is, and :func:`wall_for` makes its wall from
``System.potential`` (:func:`slowfast.direct.engine.system_table` puts the two
together). ``y`` is the bar's displacement from its rest height, so the potential's
minimum must lie at ``y = 0``, else the table is refused.

* :class:`Harmonic` -- ``U`` quadratic in ``y``: ``k = U''``, the exact rotation
  numerics (:mod:`slowfast.direct.toolkit.wall_harmonic`).
* :class:`Smooth` -- any other confining polynomial with one well at the rest: Taylor
  series of ``y'' = -U'(y)`` (:mod:`slowfast.direct.toolkit.wall_smooth`, compiled once
  per degree). A linear ``U = g y`` (a piston under a constant force) is the same wall;
  having no well, it needs every component's volume to vanish at the end ``U`` falls
  towards, so that the particle holds the bar back, else it is refused.

A kernel reads ``packed.wall.kind``; the specialised kernels support ``"harmonic"``
only, the generic kernel both. See ``docs/toolkit.md``, "The slow wall".
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np
import sympy as sp

from ..errors import ParameterError
from ..spec.symbols import y as y_symbol

#: the template of the general wall (bound per degree)
SMOOTH = "slowfast.direct.toolkit.wall_smooth"

_DISAGREE = "a table that disagrees with the description cannot be built"


@dataclass(frozen=True)
class Harmonic:
    """``U = k y^2/2`` about the bar's rest."""

    k: float
    kind: str = field(default="harmonic", init=False)

    def __post_init__(self) -> None:
        if not (math.isfinite(self.k) and self.k >= 0):
            raise ParameterError(f"spring constant k must be finite and >= 0, got {self.k}")

    def U(self, y: np.ndarray | float) -> np.ndarray | float:
        """``k y^2/2``."""
        return 0.5 * self.k * np.asarray(y, float) ** 2

    def reach(self, E: float) -> tuple[float, float]:
        """The bar positions with ``U(y) <= E``."""
        a = math.sqrt(2.0 * E / self.k) if self.k > 0 else math.inf
        return -a, a


@dataclass(frozen=True)
class Smooth:
    """A polynomial potential ``U(y) = sum_j coef[j] y^j`` with one well at ``y = 0``
    (``U(0) = 0``: energies are measured from the bar's rest)."""

    coef: tuple[float, ...]
    #: the table's length scale (the series' absolute tolerance is relative to it)
    scale: float = 1.0
    #: where the potential came from, for messages
    text: str = ""
    #: the system's total energy: the bar's reach at it bounds the well's frequency that
    #: sets the sticking threshold (:meth:`omega`; None: the table's scale bounds it)
    energy: float | None = None
    #: where a vanishing volume holds the bar back whatever ``U`` does (a linear ``U``'s
    #: open side: the particle stands between the bar and that end); infinite otherwise
    held: tuple[float, float] = (-math.inf, math.inf)
    kind: str = field(default="smooth", init=False)

    def U(self, y: np.ndarray | float) -> np.ndarray | float:
        """``U(y)``."""
        return np.polynomial.polynomial.polyval(np.asarray(y, float), self.coef)

    @property
    def dU(self) -> tuple[float, ...]:
        """The coefficients of ``U'(y) = sum_j dU[j] y^j``."""
        return tuple(float((j + 1) * c) for j, c in enumerate(self.coef[1:]))

    def reach(self, E: float) -> tuple[float, float]:
        """The bar positions with ``U(y) <= E`` (the real roots of ``U = E`` about 0) within
        :attr:`held`."""
        c = np.array(self.coef, float)
        c[0] -= E
        r = np.polynomial.polynomial.polyroots(c)
        r = r[np.abs(r.imag) <= 1e-9 * np.maximum(1.0, np.abs(r.real))].real
        lo, hi = r[r < 0], r[r > 0]
        return (max(float(lo.max()) if lo.size else -math.inf, self.held[0]),
                min(float(hi.min()) if hi.size else math.inf, self.held[1]))

    @property
    def linear(self) -> bool:
        """``U = g y``: a constant force, no well."""
        return len(self.coef) == 2

    def omega(self) -> float:
        """A frequency of the well: ``sqrt(max U'')`` over the bar's reach at ``energy``
        (``|y| <= scale`` without one). It only sets the sticking threshold, ``STICK_DT``
        of its period, as the spring's ``sqrt(k)`` does; taken at the reach, not the whole
        scale, so that chattering particles do stick. A linear ``U = g y``: ``sqrt(|g| /
        scale)``, the rate of a fall over the table's scale."""
        if self.linear:
            return math.sqrt(abs(self.coef[1]) / self.scale)
        d2 = np.polynomial.polynomial.polyder(np.array(self.coef, float), 2)
        lo, hi = -self.scale, self.scale
        if self.energy is not None:
            r_lo, r_hi = self.reach(self.energy)
            lo, hi = max(lo, r_lo), min(hi, r_hi)
        ys = np.linspace(lo, hi, 401)
        return math.sqrt(max(float(np.max(np.polynomial.polynomial.polyval(ys, d2))), 1e-300))

    def consts(self) -> np.ndarray:
        """The potential packed for the general wall's kernels
        (:func:`slowfast.direct.toolkit.wall_smooth.unpack`): ``scale, lo, hi, omega, D``,
        then the coefficients of ``U``, ``U'`` (degree ``D``) and ``U''``, rising powers."""
        u = np.array(self.coef, float)
        c = u[1:] * np.arange(1, u.size)
        c2 = c[1:] * np.arange(1, c.size) if c.size > 1 else np.zeros(1)
        head = [self.scale, self.held[0], self.held[1], self.omega(), c.size - 1]
        return np.concatenate([np.array(head, float), u, c, c2])

    def module(self) -> str:
        """Name of the general wall's module for this potential's degree (compiled once per
        degree; the coefficients are run-time constants, :meth:`consts`)."""
        return _smooth_module(len(self.coef) - 2)


@functools.lru_cache(maxsize=16)
def _smooth_module(D: int) -> str:
    """:meth:`Smooth.module`, once per process and degree ``D`` of ``U'``."""
    from ..cache import generated_module, specialise

    text = ('"""The degree of a general wall\'s U\' (generated by slowfast.direct.walls; do not '
            'edit)."""\n\n' + f"D = {int(D)}\n")
    deg = generated_module("degree", text).__name__
    return specialise(SMOOTH, {"degree": deg}, stem="wall_smooth").__name__


Wall = Harmonic | Smooth


def wall_for(potential: sp.Expr, params: Mapping[str, float], table: str = "table",
             scale: float = 1.0, energy: float | None = None,
             held: Callable[[], tuple[float, float]] | None = None) -> Wall:
    """The slow wall of ``potential`` at ``params`` for the table named ``table``.

    Quadratic in ``y``: :class:`Harmonic` with ``k = U''``; a confining polynomial with one
    well: :class:`Smooth` (``energy``: the system's total energy, for
    :meth:`Smooth.omega`). Linear in ``y``: :class:`Smooth` held within the range
    ``held()`` returns (refused without ``held``). The minimum must be at ``y = 0``;
    otherwise, or for a potential the general wall cannot integrate (not a polynomial in
    ``y``, not confining, more than one well), :class:`ParameterError` with one line.
    """
    subs = {s: params[s.name] for s in sp.sympify(potential).free_symbols if s.name in params}
    U = sp.expand(sp.sympify(potential).subs(subs))
    free = {s.name for s in U.free_symbols} - {y_symbol.name}
    if free:
        raise ParameterError(f"the potential {U} of table {table} still depends on "
                             f"{sorted(free)}: give their values")
    try:
        poly = sp.Poly(U, y_symbol)
        coef = [float(c) for c in reversed(poly.all_coeffs())]
    except (sp.PolynomialError, TypeError) as exc:
        raise ParameterError(f"the potential U = {U} of table {table} is not a polynomial in "
                             "y: the direct simulation's general wall integrates polynomial "
                             "potentials only") from exc
    coef = (coef + [0.0, 0.0, 0.0])[: max(len(coef), 3)]
    deg = max((j for j, c in enumerate(coef) if c != 0.0), default=0)
    if deg == 1:
        if held is None:
            raise ParameterError(f"the potential U = {U} of table {table} is linear in y: the "
                                 "bar has no well, and no vanishing volume is given to hold "
                                 "it back (the direct simulation needs U to confine the bar)")
        lo, hi = held()
        falls_up = coef[1] < 0.0  # U falls towards +inf: the vanishing volume is above
        return Smooth((0.0, coef[1]), float(scale), str(U),
                      None if energy is None else float(energy),
                      (-math.inf, float(hi)) if falls_up else (float(lo), math.inf))
    if deg < 2 or deg % 2 or coef[deg] <= 0.0:
        raise ParameterError(f"the potential U = {U} of table {table} does not confine the "
                             "bar (the direct simulation needs a polynomial of even degree "
                             "with a positive leading coefficient)")
    d1 = np.polynomial.polynomial.polyder(np.array(coef[: deg + 1]))
    roots = np.polynomial.polynomial.polyroots(d1)  # deg >= 2: d1 has a root
    real = roots[np.abs(roots.imag) <= 1e-7 * np.maximum(1.0, np.abs(roots.real))].real
    tol = 1e-9 * max(scale, 1.0)
    at = np.polynomial.polynomial.polyval(real, coef) if real.size else np.zeros(0)
    lowest = real[np.argmin(at)] if real.size else math.nan
    if abs(coef[1]) > 1e-12 * max(1.0, *map(abs, coef[2:])) or (
            real.size and abs(lowest) > tol and at.min() < coef[0]):
        raise ParameterError(f"the description's potential U = {U} has its minimum at "
                             f"y = {lowest:.6g}, table {table}'s bar rests at y = 0: "
                             f"{_DISAGREE}")
    others = real[np.abs(real) > tol]
    if others.size:
        raise ParameterError(f"the potential U = {U} of table {table} has a second stationary "
                             f"point at y = {others[0]:.6g}: the direct simulation needs one "
                             "well, at the bar's rest y = 0")
    if deg == 2:
        return Harmonic(2.0 * coef[2])
    return Smooth(tuple([0.0] + coef[1: deg + 1]), float(scale), str(U),
                  None if energy is None else float(energy))


__all__ = ["Harmonic", "Smooth", "Wall", "wall_for"]
