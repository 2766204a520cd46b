"""Everything the theory derives from a description, as sympy expressions.

For a component with ``J = E_p**(d/2) G(y)``:

* ergodic ``G = V_c``; leaky ``G = exp(integral_0^y V'/V_c)``; trapped ``G = 1``
  (no force: ``E_p`` is conserved);
* ``g = G'/G`` is always closed form (``V_c'/V_c`` or ``V'/V_c``), so the force
  ``F = (2/d) E_p g`` and the averaged equation never need ``G`` itself;
* ``U_eff = U + (J/G)**(2/d)``; the pressure equilibrium ``y_f`` maximises
  ``J(y) = (E - U(y))**(d/2) G(y)`` and ``J_f`` is that maximum.

Where sympy cannot integrate ``g`` (anything but a rational function of ``y``),
``G`` appears as an undefined function ``G_<name>(y)`` and :mod:`.quadrature`
tabulates it numerically; :attr:`ComponentLaw.G_closed` says which.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property

import numpy as np
import sympy as sp

from ..spec import Ergodic, Leaky, LeakyCapture, ReturnRelease, System, Trapped
from ..spec.symbols import E_p, J, v, w, y
from . import quadrature


@dataclass(frozen=True)
class ComponentLaw:
    name: str
    kind: str  # "ergodic" | "leaky" | "trapped"
    volume: sp.Expr  # volume used for split probabilities (V_c); 0 for trapped
    dlogG: sp.Expr  # g(y) = G'(y)/G(y)
    G: sp.Expr  # closed form, or G_<name>(y) when only numeric
    G_closed: bool
    J: sp.Expr  # in E_p and y
    force: sp.Expr  # in E_p and y
    U_eff: sp.Expr  # in J and y
    acceleration: sp.Expr  # y'' in y and v, with E_p = E - v**2/2 - U

    @property
    def exerts_force(self) -> bool:
        return sp.simplify(self.dlogG) != 0


@dataclass(frozen=True)
class SplitLaw:
    """At the start of a schedule stage: probability of each component."""

    stage: int
    components: tuple[str, ...]
    probabilities: tuple[sp.Expr, ...]


@dataclass(frozen=True)
class CaptureLaw:
    """Hazard per unit time of capture from ``source`` into ``target``."""

    source: str
    target: str
    hazard: sp.Expr  # in y, v
    rate_density: sp.Expr  # V_ell'(y)/V_c(y): hazard = max(0, rate_density * v)


@dataclass(frozen=True)
class ReleaseLaw:
    """Release from ``source`` into ``target`` when ``control`` returns to its capture value."""

    source: str
    target: str
    control: sp.Expr  # w(y)
    label_density: sp.Expr  # in w: -dV_ell/dw, density of release labels of trapped orbits


class Derivation:
    """All derived laws of one system (symbolic; parameters stay symbols)."""

    def __init__(self, system: System):
        from ..cache import memo

        self.system = system
        # the laws depend on the description alone: kept in the compile cache
        # (sympy's simplifications are most of a cold `slowfast derive`)
        (self.U, self.E_p_of_state, self.components, self.splits, self.captures,
         self.releases) = memo("derivation", (system,), self._derive)

    def _derive(self) -> tuple:
        system = self.system
        d = sp.Integer(system.d)
        U = system.potential
        self.U = U
        self.E_p_of_state = system.energy - v**2 / 2 - U
        laws = {c.name: self._component(c, d, U) for c in system.components}
        self.components: dict[str, ComponentLaw] = laws
        rules = system.rules
        captures = tuple(self._capture(r) for r in rules if isinstance(r, LeakyCapture))
        releases = tuple(self._release(r) for r in rules if isinstance(r, ReturnRelease))
        return U, self.E_p_of_state, laws, self._splits(), captures, releases

    # ------------------------------------------------------------------ laws
    def _component(self, c, d, U) -> ComponentLaw:
        if isinstance(c, Trapped):
            g, G, closed, vol = sp.Integer(0), sp.Integer(1), True, sp.Integer(0)
        elif isinstance(c, Ergodic):
            vol = c.volume
            g = sp.simplify(sp.diff(vol, y) / vol)
            G, closed = vol, True
        elif isinstance(c, Leaky):
            vol = c.chaotic_volume
            g = sp.diff(c.volume, y) / vol
            G, closed = _integrate_log(g, c.name)
        else:  # pragma: no cover - System validates kinds
            raise TypeError(c)
        force = 2 / d * E_p * g
        return ComponentLaw(c.name, type(c).__name__.lower(), vol, g, G, closed,
                            J=E_p ** (d / 2) * G, force=force, U_eff=U + (J / G) ** (2 / d),
                            acceleration=-sp.diff(U, y) + force.subs(E_p, self.E_p_of_state))

    def _splits(self) -> tuple[SplitLaw, ...]:
        sched = self.system.schedule
        if sched is None:
            return ()
        out = []
        for i, stage in enumerate(sched.stages):
            vols = [self.components[c].volume for c in stage.components]
            total = sum(vols)
            out.append(SplitLaw(i, stage.components, tuple(sp.simplify(v_ / total) for v_ in vols)))
        return tuple(out)

    def _capture(self, r: LeakyCapture) -> CaptureLaw:
        c: Leaky = self.system.component(r.source)
        dVell_dw = sp.simplify(sp.diff(c.lost_volume, w))
        # chain rule through the control keeps the simplified dV_ell/dw (finite where
        # the unsimplified derivative of e.g. sqrt(1 - w**2) divides by zero)
        density = dVell_dw.subs(w, c.control) * sp.diff(c.control, y) / c.chaotic_volume
        return CaptureLaw(r.source, r.target, sp.Max(0, density * v), density)

    def _release(self, r: ReturnRelease) -> ReleaseLaw:
        c: Leaky = self.system.component(r.target)
        return ReleaseLaw(r.source, r.target, c.control, sp.simplify(-sp.diff(c.lost_volume, w)))

    # ------------------------------------------------------------------ numbers
    def logG_table(self, name: str, params: Mapping[str, float]) -> quadrature.LogGTable:
        """Numeric ``log G`` of component ``name`` over the reachable range (padded 1%)."""
        key = (name, tuple(sorted(params.items())))
        cache = self.__dict__.setdefault("_tables", {})
        if key not in cache:
            lo, hi = padded_range(self.system, params)
            law = self.components[name]
            g_expr = _numeric(law.dlogG, self.system, params)
            g = sp.lambdify(y, g_expr, "numpy")
            gv = lambda s, g=g: np.broadcast_to(np.asarray(g(s), dtype=float), np.shape(s))  # noqa: E731
            cache[key] = quadrature.tabulate(gv, lo, hi, quadrature.kinks(g_expr, y, lo, hi))
        return cache[key]

    def log_G(self, name: str, params: Mapping[str, float]):
        """A vectorised numeric ``log G(y)``: closed form if there is one, else the table."""
        law = self.components[name]
        if law.G_closed:
            f = sp.lambdify(y, sp.log(_numeric(law.G, self.system, params)), "numpy")
            return lambda s: np.broadcast_to(np.asarray(f(s), dtype=float), np.shape(s))
        return self.logG_table(name, params)

    def equilibrium(self, name: str, params: Mapping[str, float]) -> tuple[float, float]:
        """``(y_f, J_f)``: where ``J(y) = (E - U(y))**(d/2) G(y)`` is largest, and its value."""
        sysm = self.system
        d = sysm.d
        E = sysm.total_energy(params)
        U = sp.lambdify(y, _numeric(self.U, sysm, params), "math")
        dU = sp.lambdify(y, _numeric(sp.diff(self.U, y), sysm, params), "math")
        g = sp.lambdify(y, _numeric(self.components[name].dlogG, sysm, params), "math")
        lo, hi = sysm.reachable_range(params)
        # d ln J / dy = -(d/2) U'/(E - U) + g runs from +inf at lo to -inf at hi
        f = lambda s: -0.5 * d * dU(s) / (E - U(s)) + g(s)  # noqa: E731
        eps = 1e-9 * (hi - lo)
        from scipy import optimize

        y_f = optimize.brentq(f, lo + eps, hi - eps, xtol=1e-14, rtol=1e-14)
        logG = float(self.log_G(name, params)(np.asarray(y_f)))
        return float(y_f), float((E - U(y_f)) ** (d / 2) * np.exp(logG))

    @cached_property
    def forcing_components(self) -> tuple[str, ...]:
        """Components whose ``g = G'/G`` is not identically 0 (they exert a force).

        Computed on demand (``sympy.simplify`` of every ``g``: seconds for the mushroom,
        which the model never needs) and kept in the compile cache.
        """
        from ..cache import memo

        return memo("forcing", (self.system,), lambda: tuple(
            n for n, law in self.components.items() if law.exerts_force))


def _integrate_log(g: sp.Expr, name: str) -> tuple[sp.Expr, bool]:
    """``exp(integral_0^y g)`` in closed form when ``g`` is rational in ``y``."""
    s = sp.Dummy("s")
    if g.is_rational_function(y):
        try:
            val = sp.integrate(g.subs(y, s), (s, 0, y))
            if not val.has(sp.Integral):
                return sp.simplify(sp.exp(val)), True
        except (NotImplementedError, ValueError):  # pragma: no cover - sympy gave up
            pass
    return sp.Function(f"G_{name}")(y), False


def padded_range(system: System, params: Mapping[str, float]) -> tuple[float, float]:
    """The reachable range padded by 1% on each side, where the numeric tables reach."""
    lo, hi = system.reachable_range(params)
    pad = 0.01 * (hi - lo)
    return lo - pad, hi + pad


def _numeric(expr: sp.Expr, system: System, params: Mapping[str, float]) -> sp.Expr:
    return expr.subs({p.symbol: params[p.name] for p in system.parameters})
