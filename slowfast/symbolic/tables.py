"""Several functions of ``y`` tabulated on one set of panels, read with one index.

Why: a model kernel evaluates ``g = G'/G``, the capture density and ``log G`` of a
component at the same ``y`` several times per RK4 step; where these are big closed forms
(``Piecewise``/``Min``/``acos``/``sqrt``), one cubic per panel and function, found by one
index computation, is cheaper.

Layout: ``[lo, hi]`` is cut into ``cells`` equal cells (the cell of ``y`` is arithmetic);
each cell is split at the breakpoints inside it (kinks of a ``Piecewise``/``Min``: slopes
may jump there, values must not) and bisected while a panel's probe error exceeds ``tol``
times the function's scale, unless it is within 8x of the closed form's own rounding
(measured by moving ``y`` a few ulps) or the panel is at ``min_width``; so panels are
graded towards ``sqrt``-like kinks, where the error ends at about ``sqrt(min_width)``
times the scale. A refined cell is read by bisection over its panels.

A function's cubic passes through its values at four equally spaced points per panel
(values only: the derivative of such closed forms is often ``0 * inf`` where a ``Min`` is
saturated, and the four-point cubic is as accurate as a Hermite one). Integrals (``log G =
integral_0^y g``) are Hermite cubics on the same panels: node values by 12-point
Gauss-Legendre, slopes from the integrand a few ulps inside each panel.

:attr:`CubicTable.max_error` is the largest absolute difference from the closed form
(integrals: from Gauss-Legendre) over five probes in every final panel; ``scale`` is the
largest ``|f|`` seen.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass

import numpy as np

from ..cache import jit

_GL_X, _GL_W = np.polynomial.legendre.leggauss(12)
_PROBES = np.array([0.1, 0.3, 0.5, 0.7, 0.9])


@dataclass(frozen=True)
class CubicTable:
    """Functions ``names`` as one cubic per panel: ``f = c0 + t (c1 + t (c2 + t c3))``.

    ``t = y - nodes[i]`` on panel ``i``; ``coef`` is ``(panels, functions, 4)`` so a
    panel's numbers for every function are adjacent in memory.
    """

    names: tuple[str, ...]
    lo: float
    hi: float
    cells: int
    first: np.ndarray  # (cells,) first panel of each cell
    count: np.ndarray  # (cells,) panels in each cell
    nodes: np.ndarray  # (panels + 1,)
    coef: np.ndarray  # (panels, functions, 4)
    max_error: tuple[float, ...]  # per function, absolute, over the probes
    scale: tuple[float, ...]  # per function, max |f| over the probes

    @property
    def panels(self) -> int:
        return len(self.nodes) - 1

    @property
    def max_rel_error(self) -> dict[str, float]:
        """``max_error / scale`` per function name."""
        return {n: e / s if s > 0 else e
                for n, e, s in zip(self.names, self.max_error, self.scale, strict=True)}

    def __call__(self, k: int, y: np.ndarray | float) -> np.ndarray:
        """Function ``k`` at ``y`` (vectorised twin of the jitted reader)."""
        y = np.asarray(y, dtype=float)
        i = np.clip(np.searchsorted(self.nodes, y, side="right") - 1, 0, self.panels - 1)
        return _eval(self.coef[i, k], y - self.nodes[i])


def _hermite_coef(a, b, fa, fb, da, db):
    """Monomial coefficients in ``t = y - a`` of the Hermite cubic on ``[a, b]``."""
    h = (b - a)[..., None] if np.ndim(fa) > np.ndim(a) else b - a
    delta = (fb - fa) / h
    c2 = (3.0 * delta - 2.0 * da - db) / h
    c3 = (da + db - 2.0 * delta) / (h * h)
    return np.stack([fa, da, c2, c3], axis=-1)


def _lagrange_coef(a, b, f0, f1, f2, f3):
    """Monomial coefficients in ``t = y - a`` of the cubic through four equally spaced values."""
    h = (b - a)[..., None] if np.ndim(f0) > np.ndim(a) else b - a
    # in s = t / h on nodes 0, 1/3, 2/3, 1 (Newton divided differences, then expanded)
    d1 = 3.0 * (f1 - f0)
    d2 = 4.5 * (f2 - 2.0 * f1 + f0)
    d3 = 4.5 * (f3 - 3.0 * f2 + 3.0 * f1 - f0)
    # p(s) = f0 + d1 s + d2 s (s - 1/3) + d3 s (s - 1/3)(s - 2/3)
    s1 = d1 - d2 / 3.0 + d3 * (2.0 / 9.0)
    s2 = d2 - d3
    s3 = d3
    return np.stack([f0, s1 / h, s2 / (h * h), s3 / (h * h * h)], axis=-1)


def _eval(coef, t):
    return coef[..., 0] + t * (coef[..., 1] + t * (coef[..., 2] + t * coef[..., 3]))


def _inside(a, b, ulps=4):
    """Points a few ulps inside ``[a, b]`` from each end (one-sided slopes at kinks)."""
    ai, bi = a.copy(), b.copy()
    for _ in range(ulps):
        ai = np.nextafter(ai, b)
        bi = np.nextafter(bi, a)
    return ai, bi


def build_table(names: Sequence[str], funcs: Sequence[Callable[[np.ndarray], np.ndarray]],
                lo: float, hi: float, breakpoints: Sequence[float] = (),
                integrals: Sequence[tuple[str, int, float, float | None]] = (),
                cells: int = 2048, tol: float = 1e-13, min_width: float | None = None,
                max_rounds: int = 64, max_panels: int = 1 << 18) -> CubicTable:
    """Tabulate ``funcs`` (numpy-vectorised) on shared panels of ``[lo, hi]``.

    ``integrals`` adds ``(name, k, anchor, power)`` columns: ``I``, the integral of
    function ``k`` from ``anchor`` (which becomes a breakpoint), or ``exp(power * I)``
    when ``power`` is not None (``G**(-2/d)`` without an ``exp`` in the kernel).
    A panel is bisected while any function's probe error exceeds ``tol * scale``
    (see the module docstring for when it stops) and it is wider than
    ``min_width`` (default ``1e-15 * max(|lo|, |hi|, hi - lo)``: below that ``y``
    itself carries too few digits).
    """
    if not hi > lo:
        raise ValueError(f"empty range [{lo}, {hi}]")
    n_f = len(funcs)
    if len(names) != n_f:
        raise ValueError("names and funcs must have the same length")
    if min_width is None:
        min_width = 1e-15 * max(abs(lo), abs(hi), hi - lo)
    width = (hi - lo) / cells
    edges = lo + width * np.arange(cells + 1)
    edges[-1] = hi
    cuts = sorted({float(x) for x in breakpoints} | {float(x[2]) for x in integrals})
    cuts = [x for x in cuts if lo < x < hi]

    def F(k, x):
        with np.errstate(all="ignore"):
            return np.broadcast_to(np.asarray(funcs[k](x), dtype=float), np.shape(x))

    # initial panels: the cells, split at the breakpoints inside them
    c_arr = np.array(cuts, dtype=float)
    j = np.clip(np.searchsorted(edges, c_arr, side="right") - 1, 0, cells - 1)
    ca, cb = edges[j], edges[j + 1]
    inner = c_arr[(ca < c_arr) & (c_arr < cb) & (c_arr - ca > min_width)
                  & (cb - c_arr > min_width)]
    pts = np.sort(np.concatenate([edges, inner]))
    a, b = pts[:-1], pts[1:]
    cell = np.clip(np.searchsorted(edges, a, side="right") - 1, 0, cells - 1).astype(np.int64)
    # what costs function evaluations is computed once per panel and kept while the
    # panel is; each round measures only the panels the last one made
    data = _panel_data(F, n_f, integrals, a, b)

    for _round in range(max_rounds + 1):
        floor = max(tol, 100 * np.finfo(float).eps)
        coefs = [data[f"c{k}"] for k in range(n_f)]
        errs = [data[f"e{k}"] for k in range(n_f)]
        scale = [max(float(data[f"m{k}"].max()), 0.0) for k in range(n_f)]
        split = np.zeros(len(a), dtype=bool)
        for k in range(n_f):
            split |= (errs[k] > floor * max(scale[k], 1e-300)) & (errs[k] > 8.0 * data[f"n{k}"])
        # integral columns (cumulative: they need the whole panel set) join the test
        icols = [_integral_column(F, k, a, b, anchor, power, data[f"panel{i}"], data[f"q{i}"],
                                  data[f"da{i}"], data[f"db{i}"])
                 for i, (_name, k, anchor, power) in enumerate(integrals)]
        for _c, e, sc in icols:
            split |= e > floor * max(sc, 1e-300)
        split &= b - a > 2.0 * min_width
        if not split.any() or _round == max_rounds or len(a) + split.sum() > max_panels:
            break
        mid = 0.5 * (a + b)
        fresh = _panel_data(F, n_f, integrals, np.concatenate([a[split], mid[split]]),
                            np.concatenate([mid[split], b[split]]))
        a = np.concatenate([a[~split], a[split], mid[split]])
        b = np.concatenate([b[~split], mid[split], b[split]])
        cell = np.concatenate([cell[~split], cell[split], cell[split]])
        order = np.argsort(a, kind="stable")
        a, b, cell = a[order], b[order], cell[order]
        data = {key: np.concatenate([v[~split], fresh[key]])[order] for key, v in data.items()}

    coef = np.ascontiguousarray(np.stack(coefs + [c for c, _, _ in icols], axis=1))
    first = np.searchsorted(cell, np.arange(cells), side="left").astype(np.int64)
    count = np.bincount(cell, minlength=cells).astype(np.int64)
    return CubicTable((*names, *(i[0] for i in integrals)), float(lo), float(hi), int(cells),
                      first, count, np.concatenate([a, b[-1:]]), coef,
                      tuple(float(np.max(e)) for e in errs + [e for _, e, _ in icols]),
                      (*scale, *(sc for _, _, sc in icols)))


def _panel_data(F, n_f, integrals, a, b):
    """Per panel ``[a, b]``, what needs the functions' values: each function's cubic
    (``c``), probe error (``e``), rounding noise (``n``) and largest finite ``|f|``
    (``m``, -inf if none); each integral's Gauss-Legendre panel integral (``panel``),
    integrals from ``a`` to the probes (``q``) and integrand a few ulps inside the ends
    (``da``, ``db``). Keys end in the function's or the integral's index."""
    h = b - a
    px = a[:, None] + h[:, None] * _PROBES[None, :]
    out = {}
    for k in range(n_f):
        c = _lagrange_coef(a, b, F(k, a), F(k, a + h / 3.0), F(k, b - h / 3.0), F(k, b))
        fx = F(k, px)
        e = np.abs(_eval(c[:, None, :], px - a[:, None]) - fx)
        e = np.where(np.isfinite(e), e, np.inf).max(axis=1)
        # the closed form's own rounding: how much it moves over a few ulps of y
        # (large where e.g. 1 - w**2 ~ eps sits under a sqrt); cutting below it is futile
        noise = np.zeros(len(a))
        step = px
        for _ in range(3):
            step = np.nextafter(step, np.inf)
            noise = np.maximum(noise, np.abs(F(k, step) - fx).max(axis=1))
        fin = np.where(np.isfinite(fx), np.abs(fx), -np.inf)
        out.update({f"c{k}": c, f"e{k}": e, f"n{k}": noise,
                    f"m{k}": fin.max(axis=1) if len(a) else np.zeros(0)})
    half = 0.5 * h
    mid = 0.5 * (a + b)
    pts = mid[:, None] + half[:, None] * _GL_X[None, :]
    hp = 0.5 * (px - a[:, None])
    mp = 0.5 * (px + a[:, None])
    ai, bi = _inside(a, b)
    for i, (_name, k, _anchor, _power) in enumerate(integrals):
        out[f"panel{i}"] = (F(k, pts) * _GL_W[None, :]).sum(axis=1) * half
        out[f"q{i}"] = (F(k, mp[..., None] + hp[..., None] * _GL_X) * _GL_W).sum(axis=-1) * hp
        out[f"da{i}"], out[f"db{i}"] = F(k, ai), F(k, bi)
    return out


def _integral_column(F, k, a, b, anchor, power, panel, q, da, db):
    """Hermite cubics of ``I = integral_anchor^y f_k`` (or ``exp(power I)``) on the panels,
    from the panels' own integrals (:func:`_panel_data`).

    Returns the coefficients, the measured absolute error per panel and the scale.
    """
    vals = np.concatenate([[0.0], np.cumsum(panel)])
    nodes = np.concatenate([a, b[-1:]])
    at = np.searchsorted(nodes, anchor)
    if at < len(nodes) and nodes[at] == anchor:
        vals = vals - vals[at]
    else:  # anchor outside the range: integrate from it to lo first
        vals = vals + _gl(F, k, anchor, nodes[0])
    fa, fb = vals[:-1], vals[1:]
    if power is not None:
        fa, fb = np.exp(power * fa), np.exp(power * fb)
        da, db = power * da * fa, power * db * fb
    c = _hermite_coef(a, b, fa, fb, da, db)
    px = a[:, None] + (b - a)[:, None] * _PROBES[None, :]
    # exact: node value plus Gauss-Legendre over [a, probe]
    exact = vals[:-1, None] + q
    if power is not None:
        exact = np.exp(power * exact)
    err = np.abs(_eval(c[:, None, :], px - a[:, None]) - exact).max(axis=1)
    return c, err, float(np.max(np.abs(exact)))


def _gl(F, k, x0, x1, n=64):
    e = np.linspace(x0, x1, n + 1)
    half = 0.5 * np.diff(e)
    mid = 0.5 * (e[:-1] + e[1:])
    return float(((F(k, mid[:, None] + half[:, None] * _GL_X) * _GL_W).sum(axis=1) * half).sum())


def reader_source(name: str, table: CubicTable, columns: Sequence[int], prefix: str
                  ) -> tuple[str, dict[str, np.ndarray]]:
    """Source of a jitted ``name(y)`` returning the tuple of ``columns`` at ``y``, and its arrays.

    The source refers to module globals ``{prefix}_ccoef`` etc. holding the returned
    arrays (a generated module loads them; numba compiles them in as constants).
    One index computation serves every column (the point of sharing panels). A
    cell holding a single panel is read from a copy of its cubics rewritten in the
    cell coordinate ``s = (y - lo) cells / (hi - lo) - j``, so the common path is
    one multiply, one truncation and one load, with no dependent load of a node
    (this is a latency-bound chain inside RK4). Refined cells bisect over their
    panels. Outside ``[lo, hi]`` the end cubics extrapolate. The module needs
    ``_poly`` from this module in its globals.
    """
    lo = float(table.lo)
    inv = table.cells / (table.hi - table.lo)
    last_cell = float(table.cells - 1)
    cols = list(columns)
    n_col = len(cols)
    pcoef = np.ascontiguousarray(table.coef[:, cols, :])
    first = np.ascontiguousarray(table.first)
    count = np.ascontiguousarray(table.count)
    single = count == 1
    slow = np.where(single, -1, np.arange(table.cells)).astype(np.int64)
    ccoef = np.zeros((table.cells, n_col, 4))
    w = 1.0 / inv
    scale = np.array([1.0, w, w * w, w * w * w])
    # t = y - node = s w up to an offset of an ulp or so (the cell edge as rounded)
    ccoef[single] = pcoef[first[single]] * scale
    P = prefix
    # the refined panels as one (panels, 4) array per column: numba embeds arrays up to
    # 1 MB in the object code (cacheable) and refers to larger ones by address (not
    # cacheable); the cell copies stay interleaved (one cache line per read)
    fast = ", ".join(f"_poly({P}_ccoef, j, {m}, s)" for m in range(n_col))
    slow_vals = ", ".join(f"_poly2({P}_p{m}, i, t)" for m in range(n_col))
    comma = "," if n_col == 1 else ""
    src = f"""
@jit
def {name}(y):
    x = (y - {lo!r}) * {inv!r}
    xf = min(max(x, 0.0), {last_cell!r})
    j = int(xf)
    if {P}_slow[j] < 0:
        s = x - float(j)
        return ({fast}{comma})
    i = {P}_first[j]
    hi_i = i + {P}_count[j] - 1
    # refined cell (kinks, graded panels): bisect over its panels' left ends
    while i < hi_i:
        m = (i + hi_i + 1) >> 1
        if y >= {P}_nodes[m]:
            i = m
        else:
            hi_i = m - 1
    t = y - {P}_nodes[i]
    return ({slow_vals}{comma})
"""
    arrays = {f"{P}_first": first, f"{P}_count": count,
              f"{P}_nodes": np.ascontiguousarray(table.nodes), f"{P}_slow": slow,
              f"{P}_ccoef": np.ascontiguousarray(ccoef),
              **{f"{P}_p{m}": np.ascontiguousarray(pcoef[:, m, :]) for m in range(n_col)}}
    return src, arrays


#: header of a module holding table readers (arrays bound as globals of the same names)
READER_HEADER = ("from slowfast.cache import jit, module_arrays\n"
                 "from slowfast.symbolic.tables import _poly, _poly2\n"
                 "globals().update(module_arrays(__file__))\n")


def reader_njit(table: CubicTable, columns: Sequence[int]) -> Callable:
    """A cached jitted ``f(y)`` returning the tuple of ``columns`` of ``table`` at ``y``.

    See :func:`reader_source`; compiled from a generated module of its own.
    """
    from ..cache import generated_module

    src, arrays = reader_source("read", table, columns, "T")
    return generated_module("table", READER_HEADER + src, arrays).read


@jit(inline="always")
def _poly(coef, i, j, t):
    """Estrin's form: two independent halves, then one multiply-add (shorter latency)."""
    t2 = t * t
    return (coef[i, j, 0] + t * coef[i, j, 1]) + t2 * (coef[i, j, 2] + t * coef[i, j, 3])


@jit(inline="always")
def _poly2(coef, i, t):
    """:func:`_poly` of a ``(panels, 4)`` array."""
    t2 = t * t
    return (coef[i, 0] + t * coef[i, 1]) + t2 * (coef[i, 2] + t * coef[i, 3])


__all__ = ["READER_HEADER", "CubicTable", "build_table", "reader_njit", "reader_source"]
