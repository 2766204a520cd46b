"""Initial ensembles shared by the model and the direct simulation.

The bar starts on its level ``v**2/2 + U(y) = fraction * E`` at a uniformly random phase
of its own motion on ``U``, by quadrature (:class:`slowfast.spec.BarPotential`; a
quadratic ``U`` in closed form), and ``E_p = E - E_b``: docs/explanation/random-model.md
("How an initial ensemble is drawn"). The fast state is each engine's business.
"""

from __future__ import annotations

import numpy as np

from ..errors import ParameterError
from ..spec.orbit import BarPotential


def check_fraction(fraction: float) -> float:
    """The ensemble label ``E_b(0)/E`` must lie strictly between 0 and 1."""
    if not (0.0 < fraction < 1.0):
        raise ParameterError(f"ensemble E_b(0)/E = {fraction} must lie in (0, 1)")
    return float(fraction)


def bar_states(
    rng: np.random.Generator, E: float, bar: BarPotential | float, fraction: float, n: int,
    phase: str | float = "uniform",
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` bar states ``(y, v)`` with ``E_b = fraction * E`` on the potential ``bar``
    (:meth:`slowfast.spec.System.bar_potential`; a number ``k`` is the spring
    ``k y**2 / 2``).

    ``phase="uniform"`` (the default) draws ``phi`` uniformly; a number fixes ``phi`` for
    every member (``0``: at rest at the top, ``pi/2``: a quarter period later, moving
    down), a convention kept only to measure how much the published rates depend on it.
    The same random numbers are consumed either way.
    """
    E_b = check_fraction(fraction) * E
    phi = rng.uniform(0.0, 2.0 * np.pi, n)
    if phase != "uniform":
        try:
            phi = np.full(n, float(phase))
        except ValueError:
            raise ParameterError(f"bar phase {phase!r} must be 'uniform' or a number") from None
    if not isinstance(bar, BarPotential):
        bar = BarPotential.harmonic_spring(float(bar), float(E))
    return bar.states(E_b, phi)


def run_generators(seed: int, runs: int) -> list[np.random.Generator]:
    """One independent generator per run, from ``SeedSequence(seed).spawn(runs)``.

    The same seed gives the same runs whatever the number of threads or workers.
    """
    return [np.random.default_rng(s) for s in np.random.SeedSequence(seed).spawn(runs)]
