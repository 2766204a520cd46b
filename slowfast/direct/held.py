"""The table held against its description, at several bar positions.

:func:`table_checks` measures the frozen billiard (:mod:`slowfast.direct.billiard`) at a
few points ``y`` of the reachable range against what the description says, one
:class:`Row` per check and point (``docs/howto/validate-a-system.md`` explains each):

* ``area``: the free area by Monte Carlo against the table's ``area_fn(y)``;
* ``volume:C``: ``d = 2``: that area against ``V(y)/2 pi`` of each ergodic or leaky
  component; ``d = 1``: ``V_c(y)`` against the nearest vertical chord of the free table
  (the bar and a sliding gap's wall cut the chords);
* ``fraction:C``: for a leaky component trapped in a circular cap behind a sliding gap
  (the mushroom), the phase-space fraction in the cap with its caustic outside the
  throat (``|L| > w(y)``) against ``V_ell(w(y))/V(y)``, the chaotic rest against
  ``V_c/V``, and up to 500 trapped states traced for 200 hits, none leaving the cap
  (``fraction:C:stays``);
* ``perimeter``: the frozen boundary's length against ``perimeter_fn(y)``;
* ``santalo``: the mean free flight from states uniform in ``ds dp`` against ``pi A / P``;
* ``spring:U``: the description's ``U(y) - U(0)`` against the table's slow wall;
* ``dimension``: the table's ``d`` against the description's.

Monte Carlo rows allow :data:`SIGMAS` statistical errors plus round-off, exact rows
round-off (:data:`ROUND` relative). Only the optional dynamics rows
(:func:`dynamics_checks`) compile a kernel. A row that cannot be measured (no table, or
a table of another dimension) is *refused* with its reason, which is not a failure.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass

import numpy as np
import sympy as sp

from ..errors import ParameterError
from ..spec import System
from ..spec.components import Leaky, Trapped
from ..spec.symbols import y as y_symbol
from .billiard import FrozenBilliard
from .engine import system_table
from .geometry import Table

__all__ = ["Row", "dynamics_checks", "format_rows", "table_checks"]

#: Monte Carlo tolerance in statistical errors
SIGMAS = 4.0
#: relative round-off allowed for exact comparisons
ROUND = 1e-9
#: relative energy drift a direct run may show (round-off over its events)
ENERGY_DRIFT = 1e-10


@dataclass(frozen=True)
class Row:
    """One check at one bar position: ``|value - expected| <= tolerance`` passes.

    ``error`` is the statistical error of ``value`` (0 for an exact one); ``refused``
    says why the row could not be measured (then it neither passes nor fails)."""

    check: str
    y: float
    value: float
    expected: float
    tolerance: float
    error: float
    note: str = ""
    refused: str = ""

    @property
    def passed(self) -> bool:
        return bool(not self.refused and math.isfinite(self.value)
                    and math.isfinite(self.expected)
                    and abs(self.value - self.expected) <= self.tolerance)

    @property
    def failed(self) -> bool:
        return not (self.refused or self.passed)

    def to_dict(self) -> dict:
        """The row as JSON values (``null`` where nothing was measured)."""
        def num(x: float) -> float | None:
            return x if math.isfinite(x) else None

        return {"check": self.check, "y": num(self.y), "value": num(self.value),
                "expected": num(self.expected), "tolerance": num(self.tolerance),
                "error": num(self.error), "passed": None if self.refused else self.passed,
                "note": self.note, "refused": self.refused}


def _refused(check: str, reason: str) -> Row:
    return Row(check, math.nan, math.nan, math.nan, math.nan, math.nan, refused=reason)


def _mc(value: float, error: float, expected: float) -> float:
    return SIGMAS * error + _exact(value, expected)


def _exact(value: float, expected: float) -> float:
    return ROUND * max(abs(value), abs(expected), 1.0)


def _free_area(table: Table, y_b: float, n: int, rng: np.random.Generator
               ) -> tuple[float, float]:
    """Monte Carlo free area and its binomial error (the bounding box may reach below a
    one-sided bar: the inside test cuts it there)."""
    x0, x1, y0, y1 = table.bounding_box()
    box = (x1 - x0) * (y1 - y0)
    px, py = rng.uniform(x0, x1, n), rng.uniform(y0, y1, n)
    f = float(table.inside(px, py, y_b).mean())
    return box * f, box * math.sqrt(max(f * (1 - f), 1.0 / n) / n)


def _chords(table: Table, y_b: float, columns: int = 41, rows: int = 40001
            ) -> tuple[np.ndarray, float]:
    """Lengths of the vertical chords of the free table on ``columns`` verticals (the
    bar and a gap's wall cut them), and the grid step that bounds their error."""
    x0, x1, lo, hi = table.bounding_box()
    ys = np.linspace(lo, hi, rows)
    dy = ys[1] - ys[0]
    bar, h = table.bar, table.bar.rest_height + y_b
    out = []
    for x in np.linspace(x0, x1, columns + 2)[1:-1]:
        inside = table.inside(np.full(rows, x), ys, y_b)
        cut = np.zeros(rows, bool)
        if bar.two_sided and bar.x_min < x < bar.x_max:
            cut |= np.abs(ys - h) < dy / 2
        for g in table.gaps:
            w = min(max(float(g.width(y_b)), 0.0), g.extent)
            if w < abs(x - g.center) < g.extent:
                cut |= np.abs(ys - g.height) < dy / 2
        m = np.concatenate([[0], (inside & ~cut).astype(np.int8), [0]])
        edges = np.flatnonzero(np.diff(m))
        out += list((edges[1::2] - edges[::2]) * dy)
    return np.array(out), dy


def _cap(table: Table):
    """``(cx, cy, r, gap)`` of a circular cap behind a sliding gap, or None."""
    return next(((a.cx, a.cy, a.r, g) for g in table.gaps for a in table.arcs
                 if abs(a.cx - g.center) < 1e-12 and abs(a.cy - g.height) < 1e-12
                 and abs(a.r - g.extent) < 1e-12), None)


def _trapped_fraction(table: Table, y_b: float, n: int, rng: np.random.Generator
                      ) -> tuple[float, float, float, tuple]:
    """Fraction of phase space (uniform positions x directions) trapped in the cap, its
    binomial error, the throat half-width ``w`` and the trapped states ``(x, y, angle)``."""
    cx, cy, r, g = _cap(table)
    px, py = table.sample_positions(rng, np.full(n, y_b))
    ang = rng.uniform(0.0, 2.0 * math.pi, n)
    w = min(max(float(g.width(y_b)), 0.0), g.extent)
    # a chord of the circle keeps its distance |L| from the centre, and the flat wall's
    # reflection keeps it too: an orbit whose caustic lies outside the throat never leaves
    ang_mom = np.abs((px - cx) * np.sin(ang) - (py - cy) * np.cos(ang))
    trapped = (py > cy) & (ang_mom > w)
    f = float(trapped.mean())
    return f, math.sqrt(max(f * (1 - f), 1.0 / n) / n), w, (px[trapped], py[trapped], ang[trapped])


def _left_the_cap(table: Table, y_b: float, states, orbits: int = 500,
                  bounces: int = 200) -> tuple[int, int]:
    """How many of up to ``orbits`` states the caustic test calls trapped leave the cap
    within ``bounces`` hits of the frozen billiard, and how many were traced: the test
    confirmed on the table's own walls and throat."""
    cy = _cap(table)[1]
    px, py, ang = (a[:orbits] for a in states)
    if px.size == 0:
        return 0, 0
    o = FrozenBilliard(table, y_b).trace(px, py, np.cos(ang), np.sin(ang), bounces)
    # a hit on the throat's wall from below, or anywhere below it, is outside the cap
    below = np.nanmin(np.where(np.isfinite(o.y), o.y, np.inf), axis=1) < cy - 1e-12
    return int(below.sum() + o.lost), int(px.size)


def _santalo(fb: FrozenBilliard, n: int, rng: np.random.Generator) -> tuple[float, float]:
    """Mean free flight from ``n`` states uniform in the boundary's ``ds dp``."""
    lengths = np.array([pc.length for pc in fb.pieces])
    which = rng.choice(len(fb.pieces), n, p=lengths / lengths.sum())
    u = rng.uniform(0.0, 1.0, n)
    p = rng.uniform(-1.0, 1.0, n)
    X, Y, TX, TY = (np.empty(n) for _ in range(4))
    for i, pc in enumerate(fb.pieces):
        m = which == i
        if not m.any():
            continue
        if pc.kind == "segment":
            X[m] = pc.x0 + u[m] * (pc.x1 - pc.x0)
            Y[m] = pc.y0 + u[m] * (pc.y1 - pc.y0)
            TX[m], TY[m] = (pc.x1 - pc.x0) / pc.length, (pc.y1 - pc.y0) / pc.length
        else:
            th = pc.t0 + u[m] * (pc.t1 - pc.t0)
            X[m], Y[m] = pc.x0 + pc.r * np.cos(th), pc.y0 + pc.r * np.sin(th)
            sgn = 1.0 if pc.kind == "arc" else -1.0  # disks run clockwise
            TX[m], TY[m] = -sgn * np.sin(th), sgn * np.cos(th)
    q = np.sqrt(1.0 - p * p)
    # the table lies left of every piece: the inward normal is the tangent turned by +90
    vx, vy = p * TX - q * TY, p * TY + q * TX
    o = fb.trace(X, Y, vx, vy, 1, check=False)
    t = o.t[:, 1]
    t = t[np.isfinite(t)]
    return float(t.mean()), float(t.std() / math.sqrt(t.size))


def _value(expr: sp.Expr, system: System, p: Mapping[str, float], yy: float) -> float:
    sub = {q.symbol: p[q.name] for q in system.parameters}
    return float(sp.sympify(expr).subs(sub).subs(y_symbol, yy).evalf())


def table_checks(system: System, p: Mapping[str, float], *, points: int = 5,
                 at: Sequence[float] = (), samples: int = 200_000, flights: int = 20_000,
                 seed: int = 0, dynamics: bool = False) -> list[Row]:
    """Every check of the module docstring at ``points`` positions of the reachable range
    and at the bar positions ``at`` (each inside it), and the dynamics rows
    (:func:`dynamics_checks`) when ``dynamics``.

    ``system`` is the description, ``p`` every parameter value (``System.resolve``);
    ``samples`` Monte Carlo points per area and fraction, ``flights`` boundary states
    for Santalo's mean free path."""
    volumes = [f"volume:{c.name}" for c in system.components if not isinstance(c, Trapped)]
    if system.table is None:
        why = ("no table: the direct simulation takes planar tables (d = 1, 2) only, and "
               f"this description is d = {system.d}" if system.d not in (1, 2) else
               "no table (System.table)")
        return [_refused(v, why) for v in volumes + (["energy", "containment"] if dynamics else [])]
    table = system_table(system, p)
    (lo, hi), (tlo, thi) = system.reachable_range(p), table.y_range
    lo, hi = max(lo, tlo), min(hi, thi)
    for yy in at:
        if not (lo < yy < hi):
            raise ParameterError(f"bar position y = {yy} must lie in the reachable range "
                                 f"({lo:.6g}, {hi:.6g})")
    rng = np.random.default_rng(seed)
    rows: list[Row] = []
    other_d = ""
    if table.d != system.d:
        rows.append(Row("dimension", math.nan, table.d, system.d, 0.0, 0.0,
                        "the table's d vs the description's"))
        other_d = (f"the table is d = {table.d} and the description d = {system.d}: its "
                   "volumes are not measured on this table")
        rows += [_refused(v, other_d) for v in volumes]
    spread = [lo + (hi - lo) * (i + 0.5) / points for i in range(points)]
    for yy in sorted({*spread, *map(float, at)}):
        area, da = _free_area(table, yy, samples, rng)
        want = float(table.area_fn(yy))
        rows.append(Row("area", yy, area, want, _mc(area, da, want), da,
                        "Monte Carlo area vs the table's area_fn"))
        if table.d == 1:
            chords, dy = _chords(table, yy)
        for c in system.components:
            if isinstance(c, Trapped) or other_d:
                continue
            V = _value(c.volume, system, p, yy)
            if table.d == 2:
                rows.append(Row(f"volume:{c.name}", yy, area, V / (2 * math.pi),
                                _mc(area, da, V / (2 * math.pi)), da, "free area vs V/2pi"))
            elif chords.size:
                near = float(chords[np.argmin(np.abs(chords - V))])
                rows.append(Row(f"volume:{c.name}", yy, near, V, 2 * dy + _exact(near, V), 0.0,
                                "nearest vertical chord vs V_c (d = 1; grid step)"))
            if isinstance(c, Leaky) and _cap(table) is not None:
                f, df, w, states = _trapped_fraction(table, yy, samples, rng)
                lost = _value(c.lost_volume_of_y, system, p, yy)
                rows.append(Row(f"fraction:{c.name}:trapped", yy, f, lost / V,
                                _mc(f, df, lost / V), df,
                                f"trapped fraction vs V_ell(w)/V (w = {w:.4g})"))
                rows.append(Row(f"fraction:{c.name}:chaotic", yy, 1 - f, 1 - lost / V,
                                _mc(f, df, lost / V), df, "chaotic fraction vs V_c/V"))
                left, traced = _left_the_cap(table, yy, states)
                if traced:
                    rows.append(Row(f"fraction:{c.name}:stays", yy, left, 0.0, 0.0, 0.0,
                                    f"trapped orbits that left the cap in 200 hits "
                                    f"(of {traced} traced)"))
        fb = FrozenBilliard(table, yy)
        P = float(table.perimeter_fn(yy))
        rows.append(Row("perimeter", yy, fb.length, P, _exact(fb.length, P), 0.0,
                        "frozen boundary's length vs perimeter_fn"))
        mfp, dm = _santalo(fb, flights, rng)
        sant = math.pi * want / P
        rows.append(Row("santalo", yy, mfp, sant, _mc(mfp, dm, sant), dm,
                        "mean free flight vs pi A/P"))
        U = sp.sympify(system.potential).subs({q.symbol: p[q.name] for q in system.parameters})
        u = float((U.subs(y_symbol, yy) - U.subs(y_symbol, 0)).evalf())
        half = float(table.wall.U(yy))
        rows.append(Row("spring:U", yy, u, half, _exact(u, half), 0.0,
                        f"U(y) - U(0) vs the table's {table.wall.kind} wall"))
    if dynamics:
        rows += dynamics_checks(system, p, table, seed=seed)
    return rows


def dynamics_checks(system: System, p: Mapping[str, float], table: Table | None = None, *,
                    members: int = 4, m: float = 1e-3, t_max: float = 20.0,
                    seed: int = 0) -> list[Row]:
    """A short seeded direct run of the system (its own kernel, the springy wall of its
    potential; ``members`` members at mass ratio ``m`` to ``t_max``, ``E_b(0)`` drawn at
    half the energy): rows ``energy`` (relative drift within :data:`ENERGY_DRIFT`),
    ``containment:walls``, ``containment:bar`` (one-sided bar) and ``aborted``.

    Compiles the table's kernel on its first use (then cached)."""
    from .engine import run_ensemble

    table = table or system_table(system, p)
    E = float(system.total_energy(p))
    s = run_ensemble(table, m, E, 0.5, members, t_max, 2, np.random.default_rng(seed))
    dg, c = s.diagnostics, s.counters
    events = int(dg["events_per_member"].sum())
    run = f"{members} members, m = {m:g}, t = {t_max:g}, {events} events"
    drift = float(np.max(np.abs(dg["max_energy_drift"])))
    x0, x1, y0, y1 = table.bounding_box()
    size = max(x1 - x0, y1 - y0)
    viol = float(np.max(dg["max_violation"]))
    rows = [Row("energy", math.nan, drift, 0.0, ENERGY_DRIFT, 0.0,
                f"largest relative energy drift ({run})"),
            Row("containment:walls", math.nan, viol, 0.0, ROUND * size, 0.0,
                "largest distance found outside the walls (put back)"),
            Row("aborted", math.nan, float(c["aborted_members"]), 0.0, 0.0, 0.0,
                "members stopped by the event limit")]
    if not table.bar.two_sided:
        # the particle lives above a one-sided bar, which never goes below its reach
        low = min(table.bar.rest_height + table.wall.reach(E)[0], y0)
        ymin = float(np.min(dg["min_particle_height"]))
        rows.append(Row("containment:bar", math.nan, max(0.0, low - ymin), 0.0,
                        ROUND * size, 0.0, f"depth below the bar's lowest reach "
                        f"(lowest particle height {ymin:.6g}, bound {low:.6g})"))
    return rows


def format_rows(rows: list[Row]) -> str:
    """A fixed-width table, one line per row, failing rows marked ``FAIL``."""
    head = (f"{'check':<26} {'y':>9} {'value':>12} {'expected':>12} {'tolerance':>10} "
            f"{'stat.err':>9}  result")
    lines = [head]
    for r in rows:
        if r.refused:
            lines.append(f"{r.check:<26} {'':>9} {'':>12} {'':>12} {'':>10} {'':>9}  "
                         f"refused  {r.refused}")
            continue
        y = f"{r.y:>9.4f}" if math.isfinite(r.y) else f"{'-':>9}"
        lines.append(f"{r.check:<26} {y} {r.value:>12.6g} {r.expected:>12.6g} "
                     f"{r.tolerance:>10.2g} {r.error:>9.2g}  {'ok' if r.passed else 'FAIL'}"
                     f"  {r.note}")
    return "\n".join(lines)
