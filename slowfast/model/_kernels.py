"""Jitted kernels of the Markov-switching model, built once per :class:`NumericLaws`.

:func:`build_kernel` closes over the jitted law functions of one system (numba
freezes them, and the small rule arrays, as constants) and returns ``advance``, a
``prange`` loop over members that integrates each member independently from its
state at ``t_start`` through the output times ``t_out`` and writes into ``out``
arrays. Nothing here knows which billiard it simulates.

Integration (why this scheme): between events a member in a non-trapped component
``c`` follows the averaged equation ``y'' = -U'(y) + (2/d) E_p g_c(y)`` with
``E_p = E - v**2/2 - U(y)`` (total energy exact by construction; only ``g = G'/G``
is needed, never the tabulated ``G``); a trapped member moves freely with ``E_p``
frozen. Each step is classical RK4 followed by one Newton projection of ``(y, v)``
along the gradient onto the segment's orbit: ``J(y, v) = J`` fixed at the
segment's start (trapped: ``E_b`` fixed). That orbit is also the level
``v**2/2 + U_eff(y; J) = E``, so ``J`` and the effective energy stay at their
segment values to round-off, and what remains of the RK4 error is a phase error
of order ``dt**4`` per unit time (measured by a convergence test). Projection
reads ``(Q, Q')`` with ``Q = G**(-2/d)`` (``E_p = J**(2/d) Q``: no ``exp`` on the
step's dependency chain). Each stage gets ``g`` from one ``force_terms`` call, a
read of the component's shared cubic table where :func:`compile_laws` built one
(the whole step is a latency-bound chain, so one index computation per stage
matters).

The capture hazard is not integrated in time: ``max(0, rho(y) v) dt = max(0, rho
dy)``, so over a stretch where ``y`` is monotone it is a difference of the
tabulated integrals ``R+ = int max(0, rho) dy`` and ``R- = int max(0, -rho) dy``
(``capture_integrals``), and a step that contains a turning point is split there
(the turning point from the step's cubic Hermite path). Why: the hazard lives in
the narrow band of ``y`` where the throat opens, which the bar crosses in about
one step; integrating it as an RK4 component made the mushroom's rates depend on
the step (measured: 0.9 E rate 1.31e-4 at 40 steps per bar period, 1.40e-4 at
80, and the 24-step runs never reached the fit window).

Events are located to round-off by re-stepping from the step start with a
shorter step (Illinois regula falsi on the step length): a capture when the
integrated hazard reaches the member's Exp(1) threshold, a release when the
control ``w(y)`` climbs back to the member's label. A release is looked for at
the step's end and, when the step contains the bar's turning point, there too:
a trapped orbit's largest ``w`` is often at its turning point, so labels just
below it would otherwise be found only when a step happens to end near it
(counted as ``turning_returns``). Schedule boundaries and output
times are hit exactly by shortening the step that would pass them.

Randomness: each member owns a splitmix64 stream (its 64-bit state is part of
the member state), so results do not depend on how members are spread over
threads.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from ..cache import jit

# columns of the float state
Y, V, EP, LOGJ, HAZ, THETA, LABEL, OFFSET = range(8)
N_FLOAT = 8
# columns of the int state
COMP, STAGE, CYCLE = range(3)
N_INT = 3
# per-member counters
N_SPLIT, N_CAPTURE, N_RELEASE, N_STEP, N_EVENT_FAIL, N_QUICK_RETURN, N_TURNING_RETURN = range(7)
N_COUNT = 7
# per-member diagnostics (running maxima / last values)
D_JDRIFT, D_EDRIFT, D_RELEASE_MISMATCH, D_FIRST_CAPTURE, D_CAPTURE_MISMATCH = range(5)
N_DIAG = 5

_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0


@jit
def splitmix_next(s):
    """One splitmix64 step: ``(new_state, uniform in [0, 1))``."""
    s = np.uint64(s) + _GOLDEN
    z = s
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    z = z ^ (z >> _S31)
    return s, float(z >> _S11) * _INV53


def build_kernel(laws):
    """``Kernel`` for the system of ``laws``: :mod:`.kernel_template` bound to its laws module.

    Why a template: numba caches a function by its source file and cannot cache
    one that receives the law functions as arguments or closes over them, so the
    kernel source is specialised per laws module (:func:`slowfast.cache.specialise`)
    and numba compiles the laws in and caches the result.
    """
    from ..cache import specialise

    mod = specialise("slowfast.model.kernel_template", {"laws": laws.module.__name__},
                     stem=f"model_{laws.system.name.replace('-', '_')}")
    return Kernel(mod.advance, mod.accel, mod.hazard, mod.step, mod.split, mod.fast_energy,
                  mod.log_invariant, mod.turning_point, mod.hazard_path)


class Kernel(NamedTuple):
    """``advance`` and the jitted pieces it is made of (tests call them directly)."""

    advance: Callable
    accel: Callable
    hazard: Callable
    step: Callable
    split: Callable
    fast_energy: Callable
    log_invariant: Callable
    turning_point: Callable
    hazard_path: Callable
