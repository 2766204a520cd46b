"""``log G(y) = integral_0^y g(s) ds`` tabulated once, where sympy cannot integrate.

The integrand ``g = G'/G`` is always available in closed form, so the table is
built from Gauss-Legendre quadrature on short panels whose ends include every
kink of ``g`` (where a ``Piecewise``/``Min``/``Max`` switches branch), and read
back by cubic Hermite interpolation that uses the exact slope ``g`` at the nodes.
:func:`tabulate` reports the error it measured against adaptive quadrature.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np
import sympy as sp

_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)


@dataclass(frozen=True)
class LogGTable:
    """Nodes ``y``, values ``log G(y)`` and slopes ``g(y)`` for Hermite interpolation."""

    nodes: np.ndarray
    values: np.ndarray
    slopes: np.ndarray
    max_rel_error: float  # measured on G at panel midpoints against scipy.integrate.quad

    def __call__(self, y: np.ndarray | float) -> np.ndarray:
        return hermite(self.nodes, self.values, self.slopes, np.asarray(y, dtype=float))


def hermite(nodes, values, slopes, x):
    """Cubic Hermite interpolation (vectorised; the jitted twin lives in numeric.py)."""
    i = np.clip(np.searchsorted(nodes, x) - 1, 0, len(nodes) - 2)
    x0, x1 = nodes[i], nodes[i + 1]
    hgt = x1 - x0
    s = (x - x0) / hgt
    h00 = (1 + 2 * s) * (1 - s) ** 2
    h10 = s * (1 - s) ** 2
    h01 = s**2 * (3 - 2 * s)
    h11 = s**2 * (s - 1)
    return h00 * values[i] + h10 * hgt * slopes[i] + h01 * values[i + 1] + h11 * hgt * slopes[i + 1]


def kink_functions(expr: sp.Expr) -> list[sp.Expr]:
    """Expressions whose zeros are where ``expr`` may switch branch."""
    out: list[sp.Expr] = []
    for node in sp.preorder_traversal(expr):
        if isinstance(node, sp.Piecewise):
            for _, cond in node.args:
                if isinstance(cond, sp.core.relational.Relational):
                    out.append(cond.lhs - cond.rhs)
        elif isinstance(node, (sp.Min, sp.Max)):
            args = node.args
            out += [a - b for i, a in enumerate(args) for b in args[i + 1 :]]
        elif isinstance(node, (sp.Abs, sp.Heaviside, sp.sign)):
            out.append(node.args[0])
    return out


def kinks(expr: sp.Expr, y: sp.Symbol, lo: float, hi: float, samples: int = 20001) -> list[float]:
    """Zeros in ``(lo, hi)`` of every :func:`kink_functions` entry (numeric ``expr``)."""
    from scipy import optimize

    ys = np.linspace(lo, hi, samples)
    found: set[float] = set()
    for k in kink_functions(expr):
        if y not in k.free_symbols:
            continue
        f = sp.lambdify(y, k, "numpy")
        vals = np.broadcast_to(np.asarray(f(ys), dtype=float), ys.shape)
        for j in np.nonzero(np.sign(vals[:-1]) * np.sign(vals[1:]) <= 0)[0]:
            if vals[j] == 0.0:
                found.add(float(ys[j]))
            elif vals[j + 1] != 0.0:
                root = optimize.brentq(lambda s, f=f: float(f(s)), ys[j], ys[j + 1], xtol=1e-15)
                found.add(float(root))
    return sorted(x for x in found if lo < x < hi)


def tabulate(g: Callable[[np.ndarray], np.ndarray], lo: float, hi: float,
             breakpoints: list[float] = (), panels: int = 4000) -> LogGTable:
    """Tabulate ``log G = integral_0^y g`` on ``[lo, hi]`` (``lo < 0 < hi`` not required)."""
    from scipy import integrate

    edges = sorted({lo, hi, 0.0, *breakpoints} if lo < 0.0 < hi else {lo, hi, *breakpoints})
    pieces = [np.linspace(a, b, max(8, int(np.ceil(panels * (b - a) / (hi - lo)))) + 1)[:-1]
              for a, b in zip(edges[:-1], edges[1:], strict=True)]
    nodes = np.concatenate([*pieces, [edges[-1]]])
    a, b = nodes[:-1], nodes[1:]
    half = 0.5 * (b - a)
    pts = (0.5 * (a + b))[:, None] + half[:, None] * _GL_X[None, :]
    panel = (np.asarray(g(pts), dtype=float) * _GL_W[None, :]).sum(axis=1) * half
    cum = np.concatenate([[0.0], np.cumsum(panel)])
    i0 = int(np.argmin(np.abs(nodes)))
    if lo <= 0.0 <= hi:
        cum -= cum[i0]  # anchor log G(0) = 0
    slopes = np.broadcast_to(np.asarray(g(nodes), dtype=float), nodes.shape).copy()
    table = LogGTable(nodes, cum, slopes, 0.0)
    # measure: G at panel midpoints against adaptive quadrature from 0, summed over the
    # stretches between consecutive probes outwards from 0 (one quad per stretch, not one
    # from 0 to every probe: the same error for far less CPU)
    probe = 0.5 * (a + b)[:: max(1, len(a) // 200)]

    def stretch(u: float, v: float) -> float:
        inner = [x for x in breakpoints if min(u, v) < x < max(u, v)] or None
        return integrate.quad(lambda s: float(g(np.asarray(s))), u, v, epsabs=1e-14,
                              epsrel=1e-13, limit=200, points=inner)[0]

    exact = np.empty_like(probe)
    for side in (probe >= 0.0, probe < 0.0):
        idx = np.flatnonzero(side)
        idx = idx[np.argsort(np.abs(probe[idx]))]
        total, at = 0.0, 0.0
        for i in idx:
            total += stretch(at, float(probe[i]))
            at = float(probe[i])
            exact[i] = total
    err = float(np.max(np.abs(np.expm1(table(probe) - exact))))
    return LogGTable(nodes, cum, slopes, err)
