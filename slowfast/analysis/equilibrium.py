"""Liouville equilibrium of the full system on its energy surface.

On ``E_b + E_p = E`` the fast phase volume below ``E_p`` is ``E_p**(d/2) V(y)``,
``V`` the *total* fast volume at ``y`` (all components of a schedule stage, or a
leaky zone's ``V`` with its trapped part included). The microcanonical density
of the slow state is therefore

    rho(y, v)  proportional to  V(y) (E - v**2/2 - U(y))**(d/2 - 1)  on  E_b < E,

ROB (d = 1, V constant): ``(E - E_b)**(-1/2)``, ``<E_b> = 2E/3``; d = 2: ``V(y)``.
Moments are computed by quadrature for any ``d``, ``U`` and ``V`` with
``v = sqrt(2A) sin(theta)``, ``A = E - U(y)`` (weight ``sqrt(2) A**((d-1)/2)
cos(theta)**(d-1)``) and ``y = mid + half sin(phi)`` on the reachable range, which
removes the endpoint square roots.
"""

from __future__ import annotations

from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..spec import Ergodic, Leaky, System
from ..spec.symbols import y as y_symbol
from ..symbolic import codegen
from .observables import bar_energy
from .samples import Samples


def total_volume_expr(system: System) -> sp.Expr:
    """``V(y)``: the whole fast phase volume at ``y`` on the level ``E_p = 1``."""
    sched = system.schedule
    if sched is not None:
        return sum(system.component(c).volume for c in sched.stages[0].components)
    # a Leaky component's V includes the trapped volume V_ell
    return sum((c.volume for c in system.components if isinstance(c, (Ergodic, Leaky))),
               sp.Integer(0))


@dataclass(frozen=True)
class Liouville:
    """Equilibrium moments of the slow state; ``density_y``/``density_Eb`` normalised."""

    E: float
    d: int
    mean_Eb: float
    mean_y: float
    mean_y2: float
    y_range: tuple[float, float]
    _nodes: tuple[np.ndarray, np.ndarray, np.ndarray]  # y, E_b, weight (normalised)

    def Eb_histogram(self, edges: np.ndarray) -> np.ndarray:
        """Equilibrium probability density of ``E_b`` averaged over each bin."""
        _, eb, wt = self._nodes
        p, _ = np.histogram(eb, bins=edges, weights=wt)
        return p / np.diff(edges)


def liouville(system: System, params: Mapping[str, float] | None = None,
              nodes: int = 400) -> Liouville:
    """Equilibrium moments of ``system`` at ``params`` by Gauss-Legendre quadrature."""
    p = system.resolve(params)
    E = system.total_energy(p)
    d = system.d
    U = np.vectorize(codegen.lambdify(system.potential, (y_symbol,), p))
    V = np.vectorize(codegen.lambdify(total_volume_expr(system), (y_symbol,), p))
    lo, hi = system.reachable_range(p)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo)
    x, wx = np.polynomial.legendre.leggauss(nodes)
    phi, wphi = 0.5 * np.pi * x, 0.5 * np.pi * wx
    th, wth = 0.5 * np.pi * x, 0.5 * np.pi * wx
    ys = mid + half * np.sin(phi)
    A = np.maximum(E - U(ys), 0.0)
    wy = wphi * half * np.cos(phi) * V(ys) * np.sqrt(2.0) * A ** (0.5 * (d - 1))
    wt = wy[:, None] * (np.cos(th) ** (d - 1) * wth)[None, :]
    eb = U(ys)[:, None] + A[:, None] * np.sin(th)[None, :] ** 2
    wt = wt / wt.sum()
    yy = np.broadcast_to(ys[:, None], wt.shape)
    return Liouville(E, d, float((wt * eb).sum()), float((wt * yy).sum()),
                     float((wt * yy**2).sum()), (lo, hi), (yy.ravel(), eb.ravel(), wt.ravel()))


@dataclass(frozen=True)
class EquilibriumCheck:
    """Long-run means against :class:`Liouville`; ``z`` in units of the standard error."""

    quantity: tuple[str, ...]
    measured: tuple[float, ...]
    expected: tuple[float, ...]
    se: tuple[float, ...]
    z: tuple[float, ...]
    ok: bool


def compare_equilibrium(samples: Samples, eq: Liouville, t_min: float = 0.0,
                        z_max: float = 4.0) -> EquilibriumCheck:
    """Compare ``<E_b>``, ``<y>``, ``<y**2>`` over ``t >= t_min`` with ``eq``.

    Each member's time average over the window is one independent number, so the
    standard error is the member-wise spread over ``sqrt(members)`` (correlation in
    time is absorbed by averaging per member first).
    """
    sel = np.asarray(samples.t) >= t_min
    if not sel.any():
        raise ValueError(f"no samples at t >= {t_min}")
    n = samples.members
    rows = {"E_b": (bar_energy(samples)[:, sel].mean(axis=1), eq.mean_Eb),
            "y": (samples.y[:, sel].mean(axis=1), eq.mean_y),
            "y2": ((samples.y[:, sel] ** 2).mean(axis=1), eq.mean_y2)}
    meas = tuple(float(per_member.mean()) for per_member, _ in rows.values())
    exp = tuple(expected for _, expected in rows.values())
    ses = tuple(float(per_member.std(ddof=1) / np.sqrt(n)) if n > 1 else float("nan")
                for per_member, _ in rows.values())
    zs = tuple((m - e) / se if se > 0 else float("inf") for m, e, se in zip(meas, exp, ses,
                                                                            strict=True))
    return EquilibriumCheck(tuple(rows), meas, exp, ses, zs, all(abs(z) <= z_max for z in zs))
