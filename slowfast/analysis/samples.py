"""What every engine hands to the analysis: per-member samples on a time grid.

Both the Markov-switching model and the direct simulation return a
:class:`Samples`, so every observable, rate and check is written once and lines up
key for key between the two methods.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np


@dataclass(frozen=True)
class Samples:
    """Slow state and fast energy of each ensemble member at the times ``t``.

    ``y``, ``v`` and ``E_p`` have shape ``(members, len(t))``. ``d`` is the number of
    fast degrees of freedom that exchange energy and ``E`` the total energy (the
    same for every member). ``counters`` holds engine-specific event counts
    (collisions, captures, ...) and ``diagnostics`` per-member floats such as the
    relative energy drift.
    """

    t: np.ndarray
    y: np.ndarray
    v: np.ndarray
    E_p: np.ndarray
    d: int
    E: float
    counters: dict[str, int] = field(default_factory=dict)
    diagnostics: dict[str, np.ndarray] = field(default_factory=dict)

    def __post_init__(self) -> None:
        n_t = len(self.t)
        for name in ("y", "v", "E_p"):
            arr = getattr(self, name)
            if arr.ndim != 2 or arr.shape[1] != n_t:
                raise ValueError(f"{name} must have shape (members, {n_t}), got {arr.shape}")

    @property
    def members(self) -> int:
        return self.y.shape[0]
