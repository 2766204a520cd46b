"""Level lines of the piecewise adiabatic invariants, and bar trajectories to put on them.

For each component that exerts a force the invariant ``J = E_p**(d/2) G(y)`` is
evaluated on a ``(y, v)`` grid inside the energy surface; components without a
force (free or trapped motion) contribute the free-bar level lines ``E_b``.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np
import sympy as sp

from ..spec import System
from ..spec.symbols import y as y_symbol
from ..symbolic.derive import Derivation


def invariant_grid(system: System, params: Mapping[str, float], n: int = 240) -> dict:
    p = system.resolve(params)
    D = Derivation(system)
    lo, hi = system.reachable_range(p)
    E = system.total_energy(p)
    U = sp.lambdify(y_symbol, system.potential.subs({q.symbol: p[q.name]
                                                     for q in system.parameters}), "numpy")
    vmax = np.sqrt(2 * E)
    Y, V = np.meshgrid(np.linspace(lo, hi, n), np.linspace(-vmax, vmax, n))
    Eb = 0.5 * V**2 + U(Y)
    Ep = np.where(Eb < E, E - Eb, np.nan)
    logG = {name: D.log_G(name, p)(Y.ravel()).reshape(Y.shape) for name in D.forcing_components}
    inv = {name: np.exp((0.5 * system.d) * np.log(Ep) + g) for name, g in logG.items()}
    free = (np.where(Eb < E, Eb, np.nan) if len(D.forcing_components) < len(D.components)
            else None)
    return {"Y": Y, "V": V, "invariants": inv, "free": free}


def bar_trajectories(system: System, params: Mapping[str, float], m: float,
                     fractions=(0.9, 0.1), t_max: float = 5.0, n_t: int = 4000,
                     seed: int = 1) -> list[tuple[np.ndarray, ...]]:
    """One direct-simulation member per ensemble fraction: ``(t, y, v, E_b)``."""
    from ..analysis.ensembles import run_generators
    from ..direct.engine import run_ensemble, system_table

    p = system.resolve(params)
    table = system_table(system, p)
    E = system.total_energy(p)
    runs = (run_ensemble(table, m, E, f, 1, t_max, n_t, rng)
            for f, rng in zip(fractions, run_generators(seed, len(fractions)), strict=True))
    return [(s.t, s.y[0], s.v[0], E - s.E_p[0]) for s in runs]


def free_episodes(t: np.ndarray, E_b: np.ndarray, rtol: float = 1e-7, min_len: int = 5
                  ) -> list[tuple[int, int]]:
    """Sample-index intervals where ``E_b`` stays constant: the bar moves freely.

    In a leaky system that is a capture episode (the fast motion is trapped and
    exerts no force); its first and last samples mark capture and release.
    """
    flat = np.abs(np.diff(E_b)) <= rtol * np.maximum(np.abs(E_b[1:]), 1e-300)
    edges = np.diff(np.concatenate([[0], flat.astype(np.int8), [0]]))
    starts, ends = np.nonzero(edges == 1)[0], np.nonzero(edges == -1)[0]
    return [(int(a), int(b)) for a, b in zip(starts, ends, strict=True) if b - a >= min_len]
