"""The bar alone on its potential: turning points, period and position at a phase.

A :class:`BarPotential` is the description's ``U(y)`` at fixed parameters, with the slow
variable's reachable range (:meth:`slowfast.spec.System.reachable_range`). The bar with
energy ``E_b`` moves between its *ends*: on each side the turning point ``U(y) = E_b``,
or, where a component's volume vanishes before ``U`` confines (a piston held up by its
gas), that end of the range, where the bar turns back as at a wall.

The time along the orbit, ``t = ∫ dy / sqrt(2 (E_b - U))``, is taken with ``y = c + h
sin(theta)`` (``c``, ``h`` the orbit's middle and half-width): the integrand is then
smooth up to both ends, so composite Gauss-Legendre on ``theta`` converges fast. The
position at a given time is the root of that integral (Newton on ``theta``, safeguarded by
bisection), and ``v = ± sqrt(2 (E_b - U(y)))`` puts the state on the level to rounding. A
quadratic ``U = U0 + k (y - c)**2 / 2`` uses its closed forms (``y = c + sqrt(2 (E_b -
U0) / k) cos(phi)``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from functools import cached_property

import numpy as np

from ..errors import ParameterError

#: Gauss-Legendre nodes per panel; panels over ``theta`` in [-pi/2, pi/2] start at 8 and
#: double until two successive half periods agree to 1e-11 (the coarser is kept: near the
#: ends ``E_b - U`` loses digits to cancellation, and fewer nodes sit there)
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(12)
_PANELS = 8
_MAX_PANELS = 1024
#: two successive half periods this close (relative) that the next refinement moves
#: further apart have reached the rounding floor of ``E_b - U``
_FLOOR = 1e-8
#: bar energies, as fractions of ``E - U_min``, at which the shortest period is sought
_PERIOD_LEVELS = tuple(2.0**-j for j in range(11))


def _polish(f: Callable[[float], float], root: float, outward: float) -> float:
    """The float nearest the root with ``f <= 0`` (inside the orbit), by bisection over a
    few ulps: the quadrature near a turning point feels an end misplaced by ``delta``
    as a relative error of about ``delta / h`` times the end panels' weight."""
    step = math.copysign(8 * math.ulp(root) + 8 * math.ulp(0.0), outward - root)
    inside, out = root - step, root + step
    if f(inside) > 0 or f(out) <= 0:
        return root if f(root) <= 0 else inside
    return _last_inside(lambda s: f(s) <= 0, inside, out)


def _last_inside(holds: Callable[[float], bool], inside: float, outside: float) -> float:
    """The last float from ``inside`` (where ``holds``) towards ``outside`` (where it does
    not) at which ``holds`` still holds, by bisection down to adjacent floats."""
    for _ in range(2200):  # more than any two finite doubles need
        mid = 0.5 * (inside + outside)
        if mid in (inside, outside):
            break
        inside, outside = (mid, outside) if holds(mid) else (inside, mid)
    return inside


@dataclass(frozen=True)
class _Orbit:
    """One energy level: its ends, middle and half-width, and the time from the lower
    end to each panel boundary of ``theta``."""

    E_b: float
    ends: tuple[float, float]
    edges: np.ndarray  # (P + 1,) panel boundaries in theta
    cumulative: np.ndarray  # (P + 1,) time from the lower end

    @property
    def half_period(self) -> float:
        return float(self.cumulative[-1])


@dataclass(frozen=True, eq=False)
class BarPotential:
    """The slow potential at fixed parameters, as numbers.

    ``U`` takes and returns numpy arrays; ``y_min`` is where ``U`` is least over the
    range (the range's end where the gas confines and ``U`` falls towards it);
    ``y_range`` the reachable range at the total energy ``E``; ``walls`` says which of
    its ends is a vanishing volume rather than ``U = E``; ``harmonic`` is ``(k, centre,
    U0)`` when ``U`` is exactly ``U0 + k (y - centre)**2 / 2``.
    """

    U: Callable[[np.ndarray], np.ndarray]
    y_min: float
    y_range: tuple[float, float]
    E: float
    walls: tuple[bool, bool] = (False, False)
    harmonic: tuple[float, float, float] | None = None

    @classmethod
    def harmonic_spring(cls, k: float, E: float = 1.0) -> BarPotential:
        """``U = k y**2 / 2`` with total energy ``E`` (a table or a test without a description)."""
        a = math.sqrt(2.0 * E / k)
        return cls(lambda s: 0.5 * k * np.square(s), 0.0, (-a, a), float(E),
                   harmonic=(float(k), 0.0, 0.0))

    @cached_property
    def U_min(self) -> float:
        return float(self.U(np.float64(self.y_min)))

    # ------------------------------------------------------------------ one level
    def _level(self, E_b: float) -> float:
        E_b = float(E_b)
        if not E_b > self.U_min:
            raise ParameterError(
                f"bar energy E_b = {E_b:.6g} must exceed the potential's minimum "
                f"U = {self.U_min:.6g}")
        if E_b > self.E * (1 + 1e-12) + 1e-300:
            raise ParameterError(f"bar energy E_b = {E_b:.6g} exceeds the total energy "
                                 f"E = {self.E:.6g}")
        return E_b

    def turning_points(self, E_b: float) -> tuple[float, float]:
        """The orbit's ends ``(a, b)`` at bar energy ``E_b`` (turning points or walls)."""
        E_b = self._level(E_b)
        if self.harmonic is not None and self.walls == (False, False):
            k, c, U0 = self.harmonic
            amp = math.sqrt(2.0 * (E_b - U0) / k)
            return c - amp, c + amp
        from scipy import optimize

        def f(s: float) -> float:
            return float(self.U(np.float64(s))) - E_b

        out = []
        for end in self.y_range:
            if end == self.y_min or f(end) <= 0.0:
                out.append(float(end))  # a wall, or the level is the range's own end
            else:
                root = optimize.brentq(f, self.y_min, end, xtol=1e-300,
                                       rtol=4 * np.finfo(float).eps)
                out.append(_polish(f, float(root), float(end)))
        return out[0], out[1]

    def _rate(self, E_b: float, c: float, h: float, theta: np.ndarray) -> np.ndarray:
        """``dt/dtheta`` along the orbit ``y = c + h sin(theta)``."""
        y = c + h * np.sin(theta)
        with np.errstate(invalid="ignore", divide="ignore"):
            return h * np.cos(theta) / np.sqrt(2.0 * (E_b - self.U(y)))

    def _orbit(self, E_b: float) -> _Orbit:
        E_b = self._level(E_b)
        a, b = self.turning_points(E_b)
        c, h = 0.5 * (a + b), 0.5 * (b - a)
        previous = older = None
        last_diff = math.inf
        panels = _PANELS
        while True:
            edges = np.linspace(-0.5 * np.pi, 0.5 * np.pi, panels + 1)
            half = 0.5 * np.diff(edges)
            nodes = (edges[:-1] + half)[:, None] + half[:, None] * _NODES[None, :]
            panel = (self._rate(E_b, c, h, nodes) * _WEIGHTS[None, :]).sum(axis=1) * half
            if not np.all(np.isfinite(panel)) or np.any(panel <= 0):
                raise ParameterError(
                    f"the bar's orbit at E_b = {E_b:.6g} between y = {a:.6g} and {b:.6g} is "
                    "not a single well of U(y)")
            orbit = _Orbit(E_b, (a, b), edges, np.concatenate([[0.0], np.cumsum(panel)]))
            diff = math.inf if previous is None else abs(orbit.half_period
                                                         - previous.half_period)
            if diff <= 1e-11 * orbit.half_period:
                return previous
            if diff >= last_diff and last_diff <= _FLOOR * orbit.half_period:
                # refining no longer helps: the rounding of E_b - U near the ends, where
                # U is large beside E_b - U_min (a piston's shallowest orbits against
                # its gas), is what the finer panels add; the coarser of the closest
                # pair is the better estimate
                return older
            if panels >= _MAX_PANELS:
                raise ParameterError(
                    f"the bar's period at E_b = {E_b:.6g} does not converge: U(y) is not "
                    f"smooth enough between y = {a:.6g} and {b:.6g}")
            older, previous, last_diff, panels = previous, orbit, diff, 2 * panels

    def period(self, E_b: float) -> float:
        """``T(E_b) = 2 ∫ dy / sqrt(2 (E_b - U))`` between the ends (closed form if harmonic)."""
        if self.harmonic is not None and self.walls == (False, False):
            self._level(E_b)
            return 2 * math.pi / math.sqrt(self.harmonic[0])
        return 2.0 * self._orbit(E_b).half_period

    def frequency(self) -> float:
        """``2 pi / T`` for the shortest bar period at energies up to ``E``
        (harmonic: ``sqrt(k)``), the rate the model's step must resolve.

        ``T`` is sought at ``E_b - U_min = (E - U_min) 2**-j``, ``j = 0..10``: a hardening
        spring is fastest at ``E``, a softening one near its minimum, a bar bouncing on a
        gas-confined end at the lowest level tried.
        """
        if self.harmonic is not None and self.walls == (False, False):
            return math.sqrt(self.harmonic[0])
        span = self.E - self.U_min
        shortest = min(self.period(self.U_min + span * f) for f in _PERIOD_LEVELS)
        return 2 * math.pi / shortest

    # ------------------------------------------------------------------ states
    def states(self, E_b: float, phi: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Bar states ``(y, v)`` on the level ``E_b`` at phases ``phi`` of its motion.

        ``phi = 0`` is the upper end at rest, ``phi`` in ``(0, pi)`` moving down, ``pi``
        the lower end; the phase is proportional to time along the orbit, so a uniform
        phase is a uniform time (for a harmonic ``U``: ``y = c + A cos(phi)``,
        ``v = -A sqrt(k) sin(phi)``, computed in closed form).
        """
        phi = np.asarray(phi, dtype=float)
        if self.harmonic is not None and self.walls == (False, False):
            k, c, U0 = self.harmonic
            E_b = self._level(E_b)
            y = np.sqrt(2.0 * (E_b - U0) / k) * np.cos(phi)
            if c != 0.0:
                y = c + y
            return y, -np.sqrt(2.0 * (E_b - U0)) * np.sin(phi)
        orb = self._orbit(E_b)
        E_b = orb.E_b
        half = orb.half_period
        t = np.mod(phi, 2 * np.pi) / (2 * np.pi) * (2 * half)
        down = t <= half
        tau = np.where(down, half - t, t - half)  # time since the lower end
        theta = self._invert(orb, tau)
        a, b = orb.ends
        c, h = 0.5 * (a + b), 0.5 * (b - a)
        y = np.clip(c + h * np.sin(theta), a, b)
        speed = np.sqrt(2.0 * np.maximum(E_b - self.U(y), 0.0))
        return y, np.where(down, -speed, speed)

    def _invert(self, orb: _Orbit, tau: np.ndarray) -> np.ndarray:
        """``theta`` with time ``tau`` from the lower end: Newton within the panel that
        holds ``tau``, kept inside a shrinking bracket (bisection where Newton leaves it)."""
        a, b = orb.ends
        c, h = 0.5 * (a + b), 0.5 * (b - a)
        edges, cum = orb.edges, orb.cumulative
        p = np.clip(np.searchsorted(cum, tau, side="right") - 1, 0, len(edges) - 2)
        lo, hi = edges[p].copy(), edges[p + 1].copy()
        base = cum[p]
        frac = (tau - base) / (cum[p + 1] - base)
        theta = lo + np.clip(frac, 0.0, 1.0) * (hi - lo)
        start = edges[p]
        for _ in range(60):
            half = 0.5 * (theta - start)
            nodes = (start + half)[:, None] + half[:, None] * _NODES[None, :]
            with np.errstate(invalid="ignore"):
                # theta on the panel's start: an empty integral (the rate there may be 0/0)
                part = np.where(half == 0.0, 0.0, (self._rate(orb.E_b, c, h, nodes)
                                                   * _WEIGHTS[None, :]).sum(axis=1) * half)
            resid = base + part - tau
            lo = np.where(resid < 0, theta, lo)
            hi = np.where(resid > 0, theta, hi)
            rate = self._rate(orb.E_b, c, h, theta)
            with np.errstate(invalid="ignore", divide="ignore"):
                step = theta - resid / rate
            bad = ~np.isfinite(step) | (step <= lo) | (step >= hi)
            new = np.where(bad, 0.5 * (lo + hi), step)
            done = np.abs(new - theta) <= 4e-16 * np.pi
            theta = np.where(resid == 0, theta, new)
            if np.all(done | (resid == 0)):
                break
        return theta


__all__ = ["BarPotential"]
