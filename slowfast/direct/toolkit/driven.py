"""Driven-wall kernels (docs/explanation/driven.md): the toolkit's "driven walls" seam, Python side.

The bar is infinitely heavy and moves as prescribed, ``y = y(t)``; the particle
bounces off it with ``v_n -> 2 v_wall - v_n`` and off the fixed walls specularly. A
driven kernel is a toolkit hooks module (``setup``, ``next_event``, ``apply``, ``finish``
and ``energy_at``) bound into the one event loop (:mod:`.loop`,
:func:`~.driver.compile_kernel`) with the prescribed wall as its ``wall``. Its bindings:

``wall``
    :mod:`.driven_wall` bound to the motion's generated functions
    (:func:`wall_module`): the wall's position and derivatives at a phase time, the
    conservative root finder against the moving wall, the collision law with its work,
    sticking rides. Made per motion *structure* (constants are an argument), so an
    amplitude scan compiles once.
``table``
    the table's walls and gap function (:func:`slowfast.direct.toolkit.table_module`),
    for hooks that read them.

A driven kernel runs as :func:`slowfast.direct.kernels.run_prescribed` ``(kernel, packed,
run, wall, state0, t_grid, out, tally)``: ``run`` a :class:`DrivenRun`
(:func:`driven_run`), ``wall`` the name :func:`wall_module` gives, ``state0[i] = (x, y,
v_x, v_y)`` at ``t = 0``, ``out[0|1, i, j] = E_p, W`` at ``t_grid[j]`` (W: the work of
the wall's collisions so far). The generic driven hooks (:data:`DRIVEN_GENERIC`) run
every table; a specialised kernel names its own in its
:class:`~slowfast.direct.kernels.Kernel` (``driven_hooks``).
"""

from __future__ import annotations

import functools
import math

import numpy as np

from ...cache import generated_module, specialise
from ...errors import ParameterError
from .numerics import STICK_DT
from .records import DRIVEN_COUNTERS, DRIVEN_DIAGNOSTICS, DrivenRun
from .tables import GENERIC, GenericTable, generic_table

#: the wall numerics template (bound per motion)
WALL = "slowfast.direct.toolkit.driven_wall"
#: hooks module of the generic kernel, which runs a driven wall too
DRIVEN_GENERIC = GENERIC
#: margin on the motion's derivative bounds (they are grid maxima refined by a search)
BOUND_MARGIN = 1e-6

#: The generic kernel's record for a driven wall: :class:`~slowfast.direct.toolkit.GenericTable`
#: with the gap's smallest and largest opening over the motion's range (``w_lo``, ``w_hi``).
DrivenTable = GenericTable



# ---------------------------------------------------------------------- the motion
#: degree of the wall cache's Taylor polynomial (:mod:`.driven_wall`)
N_TAYLOR = 12
#: a motion whose N-th derivative has more operations than this gets no cache (degree 3)
MAX_TAYLOR_OPS = 400
#: a harmonic wall's cache moves to a collision's own state (exact advance, ~1 ulp per hop)
#: at most this many times before it is re-anchored on the motion itself
MAX_HOPS = 16


def _estrin(cs: list[str]) -> str:
    """``sum cs[k] h^k`` in Estrin's form (powers ``h``, ``h2``, ``h4``, ``h8``): a shorter
    dependency chain than Horner's."""
    if len(cs) == 1:
        return cs[0]
    if len(cs) == 2:
        return f"({cs[0]} + {cs[1]} * h)"
    half = 1 << ((len(cs) - 1).bit_length() - 1)
    return f"({_estrin(cs[:half])} + h{half} * {_estrin(cs[half:])})"


@functools.lru_cache(maxsize=64)
def _motion_source(struct, syms: tuple, harmonic: bool) -> tuple[str, int]:
    import sympy as sp

    from ...spec.symbols import t as t_sym
    from ...symbolic import codegen

    args = (t_sym, *syms)
    d = [struct]
    for _ in range(3 if harmonic else N_TAYLOR):
        d.append(sp.diff(d[-1], t_sym))
    n = 3 if harmonic or sp.count_ops(d[-1]) > MAX_TAYLOR_OPS else N_TAYLOR
    coefs = [d[k] / sp.factorial(k) for k in range(n + 1)]
    unpack = "".join(f", mp[{i}]" for i in range(len(syms)))
    cs = [f"wc[{k + 1}]" for k in range(n + 1)]
    if harmonic:
        # y'' = -k (y - a): advanced exactly from the base like the springy bar, rot's
        # short branches inlined, longer steps calling rot out of line
        lines = ["@jit(inline='always')", "def rot_short(k, h):", "    x2 = k * h * h",
                 "    if x2 < 1e-8:", "        if x2 < 1e-17:", "            return 1.0, h",
                 "        return 1.0 + x2 * (_C1 + x2 * _C2), h * (1.0 + x2 * (_S1 + x2 * _S2))",
                 "    if x2 < 5e-3:",
                 "        c = 1.0 + x2 * (_C1 + x2 * (_C2 + x2 * (_C3 + x2 * _C4)))",
                 "        s = h * (1.0 + x2 * (_S1 + x2 * (_S2 + x2 * (_S3 + x2 * _S4))))",
                 "        return c, s", "    return rot(k, h)", "", "",
                 "@jit(inline='always')", "def poly(wc, h, k, a):", "    c, s = rot_short(k, h)",
                 "    u = wc[1] - a",
                 "    Y = a + (u * c + wc[2] * s)", "    V = wc[2] * c - k * u * s",
                 "    return Y, V, -k * (Y - a)", "", "", "@jit(inline='always')",
                 "def poly_y(wc, h, k, a):",
                 "    c, s = rot_short(k, h)", "    return a + ((wc[1] - a) * c + wc[2] * s)", ""]
        lines += ["", "@jit", "def hop(wc, t, Y, V, mp):",
                  f"    if wc[{n + 2}] < {MAX_HOPS}.0:",
                  f"        return (t, Y, V, wc[3], wc[4], wc[{n + 2}] + 1.0)",
                  "    return rebase(t, mp)", ""]
        what = "the harmonic advance from a base state (y'' = -k (y - a), k and a given)"
    else:
        lines = ["@jit", "def poly(wc, h, k, a):", "    h2 = h * h", "    h4 = h2 * h2",
                 "    h8 = h4 * h4"]
        for name, order in (("Y", 0), ("V", 1), ("A", 2)):
            terms = [f"{math.perm(j, order)}.0 * {cs[j]}" if order else cs[j]
                     for j in range(order, n + 1)]
            lines.append(f"    {name} = {_estrin(terms)}")
        lines += ["    return Y, V, A", "", "", "@jit", "def poly_y(wc, h, k, a):",
                  "    h2 = h * h", "    h4 = h2 * h2", "    h8 = h4 * h4",
                  f"    return {_estrin(cs)}", "", "", "@jit", "def hop(wc, t, Y, V, mp):",
                  "    return wc", ""]
        what = f"its Taylor polynomial of degree {n} about a base time"
    src = [f"N_TAYLOR = {n}\nHARMONIC = {harmonic}\n",
           codegen.function_source("_taylor", coefs, args),
           f"@jit\ndef rebase(t, mp):\n    c = _taylor(t{unpack})\n    return (t, "
           + "".join(f"c[{j}], " for j in range(n + 1)) + ("0.0, " if harmonic else "")
           + ")\n",
           "\n".join(lines),
           "@jit\ndef pack(a):\n    return (" + "".join(f"a[{i}], " for i in range(len(syms)))
           + ")\n"]
    header = (f'"""Driven wall y(t) = {sp.sstr(struct)}: its Taylor coefficients up to degree '
              f'{n} at a base time, and {what} (constants p_i passed as mp).\n\nGenerated by '
              'slowfast.direct.toolkit.driven; do not edit.\n"""\n')
    imports = ("from slowfast.direct.toolkit.numerics import rot  # noqa: F401\n"
               "from slowfast.direct.toolkit.numerics import _C1, _C2, _C3, _C4  # noqa: F401\n"
               "from slowfast.direct.toolkit.numerics import _S1, _S2, _S3, _S4  # noqa: F401\n")
    return header + codegen.MODULE_HEADER + imports + "\n\n" + "\n".join(src), n


def harmonic(motion, t_max: float | None = None) -> tuple[float, float] | None:
    """``(k, a)`` if ``y'' = -k (y - a)`` for the motion (``k > 0``): a single harmonic,
    checked on the grid of its span to ``2^-47`` of ``max|y''|`` (a few ulps: rounding
    only); else ``None``."""
    ts = motion.grid(t_max)
    with np.errstate(all="ignore"):
        yv, y2 = np.asarray(motion.y(ts), float), np.asarray(motion.d2y(ts), float)
    if not (np.all(np.isfinite(yv)) and np.all(np.isfinite(y2))):
        return None
    scale = float(np.max(np.abs(y2)))
    if scale == 0.0 or np.ptp(yv) == 0.0:
        return None
    slope, icpt = np.polyfit(yv, y2, 1)
    k = -float(slope)
    if not k > 0.0:
        return None
    a = float(icpt) / k
    if float(np.max(np.abs(y2 + k * (yv - a)))) > 2.0 ** -47 * scale:
        return None
    return k, a


def _source_of(motion) -> tuple[str, int]:
    struct, syms, _ = motion.structure
    return _motion_source(struct, tuple(syms), harmonic(motion) is not None)


def motion_functions(motion) -> str:

    """Name of the generated module of ``motion``'s wall functions.

    ``rebase(t, mp)``: the phase time and the Taylor coefficients ``y^(k)(t)/k!``,
    ``k <= N_TAYLOR`` (common subexpressions shared; constants as ``mp``);
    ``poly(wc, h)``: that polynomial and its first two derivatives at ``t + h``;
    ``poly_y``; ``pack`` (the constants array as a tuple).
    """
    return generated_module("wallfn", _source_of(motion)[0]).__name__


def taylor_degree(motion) -> int:
    """The degree of ``motion``'s wall cache (3: a harmonic motion, advanced exactly, or no
    cache, the derivatives being too large)."""
    return _source_of(motion)[1]


def wall_module(motion) -> str:
    """Name of :mod:`.driven_wall` bound to ``motion``'s functions: what driven hooks bind
    as ``wall``."""
    return specialise(WALL, {"wallfn": motion_functions(motion)}, stem="driven_wall").__name__


def cache_radius(motion, t_max: float | None, A: float, vmax: float, M2: float
                 ) -> tuple[float, float]:
    """``(wr, weA)``: the radius within which the wall cache's polynomial gives ``y`` and
    its first derivative exact to round-off (remainder ``M_{N+1} r^{N+1-k}/(N+1-k)!``
    below ``2^-53`` of ``max|y|`` and of the top speed), at most a quarter period, and
    the bound of its second derivative's error there (``-1, 0``: no cache)."""
    u = 2.0 ** -53
    hk = harmonic(motion, t_max)
    if hk is not None:
        # the harmonic advance (rot) is exact at any distance; within 0.3 rad of the base it
        # is a short polynomial (beyond, libm's cos and sin: the motion itself is as cheap)
        return min(0.3 / math.sqrt(hk[0]), 0.25 * (motion.period or (t_max or 1.0))), \
            16.0 * u * M2
    n = taylor_degree(motion)
    if n < N_TAYLOR:
        return -1.0, 0.0
    Mn = motion.derivative_bound(n + 1, t_max) * (1.0 + BOUND_MARGIN)
    cap = 0.25 * (motion.period or (t_max or 1.0))
    r = cap if Mn == 0.0 else min((math.factorial(n + 1) * u * A / Mn) ** (1.0 / (n + 1)),
                                  (math.factorial(n) * u * vmax / Mn) ** (1.0 / n), cap)
    eA = Mn * r ** (n - 1) / math.factorial(n - 1) + 16.0 * u * M2
    return float(r), float(eA)


def driven_run(motion, t_max: float | None = None, stop_ratio: float | None = None,
               max_events: float = 1e15) -> DrivenRun:
    """The :class:`DrivenRun` record of ``motion`` (bounds over one period, or over
    ``[0, t_max]`` for an aperiodic motion)."""
    (_, ylo), (_, yhi) = motion.extremes(t_max)
    reach = max(abs(ylo), abs(yhi))
    A = reach * (1.0 + 1e-12) + 1e-15
    bounds = [motion.derivative_bound(k, t_max) * (1.0 + BOUND_MARGIN) for k in (1, 2, 3, 4)]
    vmax, M2, M3, M4 = bounds
    wr, weA = cache_radius(motion, t_max, A, vmax, M2)
    wk, wa = harmonic(motion, t_max) or (0.0, 0.0)
    period = float(motion.period) if motion.period else 0.0
    mp = tuple(float(c) for c in motion.constants)
    return DrivenRun(period, mp, float(max_events), float(stop_ratio or 0.0),
                     STICK_DT * (period if period > 0.0 else 1.0), float(motion.y(0.0)),
                     float(motion.dy(0.0)), M2, M3, M4, A, vmax, float(ylo), float(yhi), wr,
                     weA, wk, wa)


# ---------------------------------------------------------------------- the generic kernel
def gap_bounds(gap, ylo: float, yhi: float) -> tuple[float, float]:
    """``(w_lo, w_hi)``: bounds of the gap's opening ``half_width(y)`` for ``y`` in
    ``[ylo, yhi]`` (a fine grid, widened by twice the largest step between neighbours)."""
    if gap is None:
        return 0.0, 0.0
    ys = np.linspace(ylo, yhi, 20001)
    ws = np.array([gap.width(float(v)) for v in ys])
    if not np.all(np.isfinite(ws)):
        raise ParameterError("the sliding gap's half-width is not finite over the motion's "
                             f"range [{ylo:g}, {yhi:g}]")
    step = float(np.max(np.abs(np.diff(ws)))) if len(ws) > 1 else 0.0
    return float(ws.min() - 2.0 * step - 1e-12), float(ws.max() + 2.0 * step + 1e-12)


def driven_table(packed, run: DrivenRun) -> DrivenTable:
    """The generic driven kernel's record of ``packed`` for the motion of ``run``."""
    return generic_table(packed, *gap_bounds(packed.gap, run.ylo, run.yhi))


def tally_summary(tally: np.ndarray) -> tuple[dict[str, int], dict[str, np.ndarray]]:
    """Counters (sums over members) and per-member diagnostics of driven tallies."""
    counters = {nm: int(tally[f].sum()) for nm, f in DRIVEN_COUNTERS.items()}
    diagnostics = {nm: tally[f].copy() for nm, f in DRIVEN_DIAGNOSTICS.items()}
    return counters, diagnostics


def check_state(state0: np.ndarray) -> np.ndarray:
    state0 = np.ascontiguousarray(np.asarray(state0, dtype=np.float64))
    if state0.ndim != 2 or state0.shape[1] != 4:
        raise ParameterError(f"driven states must be (members, 4) = (x, y, v_x, v_y), got "
                             f"{state0.shape}")
    if not np.all(np.isfinite(state0)):
        raise ParameterError("driven states must be finite")
    return state0


__all__ = ["BOUND_MARGIN", "DRIVEN_COUNTERS", "DRIVEN_DIAGNOSTICS", "DRIVEN_GENERIC",
           "DrivenRun", "DrivenTable", "WALL", "check_state",
           "driven_run", "driven_table", "gap_bounds", "motion_functions", "tally_summary",
           "taylor_degree", "wall_module", "N_TAYLOR", "cache_radius", "harmonic"]

