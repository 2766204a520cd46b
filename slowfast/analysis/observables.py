"""Ensemble observables (Delta KE, energies), written once for the model and the direct simulation.

Both engines conserve ``E = E_b + E_p`` (the model exactly, the direct simulation to
round-off, which it reports), so the bar energy is taken as ``E_b = E - E_p``:
that needs no potential and lines up key for key between the two methods.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from .samples import Samples


@dataclass(frozen=True)
class DeltaKE:
    """``Delta KE(t) = <v**2/2> - <E_p>/d`` with its standard error, on the times ``t``."""

    t: np.ndarray
    value: np.ndarray
    se: np.ndarray
    members: int


def delta_ke(samples: Samples) -> DeltaKE:
    """Ensemble ``<v**2/2> - <E_p>/d`` per time; SE from the member-wise spread."""
    x = 0.5 * samples.v**2 - samples.E_p / samples.d
    return DeltaKE(np.asarray(samples.t, dtype=float), *_mean_se(x), x.shape[0])


def _mean_se(x: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The mean over members (rows) at each time and its standard error (NaN for one)."""
    n = x.shape[0]
    se = x.std(axis=0, ddof=1) / np.sqrt(n) if n > 1 else np.full(x.shape[1], np.nan)
    return x.mean(axis=0), se


def bar_energy(samples: Samples) -> np.ndarray:
    """``E_b = E - E_p`` per member and time."""
    return samples.E - samples.E_p


def eb_histogram(samples: Samples, bins: int | np.ndarray = 40, index: int | slice = -1,
                 density: bool = True) -> tuple[np.ndarray, np.ndarray]:
    """Histogram of ``E_b`` over members at time index ``index`` (a slice pools times).

    Returns ``(values, edges)`` with ``edges`` spanning ``[0, E]`` when ``bins`` is a
    number.
    """
    eb = bar_energy(samples)[:, index].ravel()
    if np.isscalar(bins):
        bins = np.linspace(0.0, samples.E, int(bins) + 1)
    return np.histogram(eb, bins=bins, density=density)


def mean_bar_energy(samples: Samples) -> tuple[np.ndarray, np.ndarray]:
    """``<E_b>(t)`` and its standard error."""
    return _mean_se(bar_energy(samples))
