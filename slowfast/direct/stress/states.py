"""What the fuzzer draws: tables from each plugin's parameter ranges, masses, hard states.

Tables: every parameter uniform within ``(1 +- spread) * default`` (clipped to its range),
redrawn until the description validates and the table builds (the rule of
:func:`slowfast.testing.parameters`, from a seeded numpy generator, so a campaign is
reproducible from its seed). Masses: log-uniform in ``[1e-9, 1e-2]``.

States ``(y_b, v_b, x, y, v_x, v_y)``, by *kind* (:data:`KINDS`), each aimed where
event-driven billiard codes break:

* ``ensemble``: the ensembles' draw, ``E_b = f E`` (``f`` uniform in (0.05, 0.95)) at a
  uniform phase, the particle uniform in the free table, uniform direction;
* ``slow``: particle speed ``0.003 .. 3`` times the bar's top speed ``sqrt(2E)``
  (log-uniform): catch-ups, slow hits;
* ``rest``: a particle at rest (``d = 1``: no vertical motion);
* ``riding``: on the bar (``1e-15 .. 1e-9`` from it, or an ulp), approaching by a hair
  while the bar accelerates into it: sticking;
* ``grazing-bar``: just above the bar with nearly its vertical velocity;
* ``grazing-wall``: ``1e-14 .. 1e-3`` from a wall, arc or disk, moving along it to within
  ``1e-12 .. 1e-3`` rad: tangential hits, whispering-gallery orbits;
* ``corner``: aimed at an end point of a wall or arc, to within ``0`` or ``1e-15 .. 1e-8``;
* ``bar-end``: aimed at an end of the bar where it is on arrival (``d = 1``: the ROB bar's
  free tip; ``d = 2``: where the bar meets a wall);
* ``throat``: aimed at an edge of the sliding gap where it is on arrival;
* ``turning``: the bar within ``1e-12 .. 1e-3`` rad of a turning point, with a slow or
  skimming particle.

A state outside the table or the bar's range is drawn again; after 50 failures the member
gets an ``ensemble`` state, counted under that kind.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from ...errors import ParameterError
from ...spec.orbit import BarPotential
from ..engine import system_table
from ..walls import Smooth

KINDS = ("ensemble", "slow", "rest", "riding", "grazing-bar", "grazing-wall", "corner",
         "bar-end", "throat", "turning")
#: relative weights of the kinds (``throat`` only where the table has a gap)
WEIGHTS = {"ensemble": 3.0, "slow": 1.0, "rest": 0.7, "riding": 1.0, "grazing-bar": 1.0,
           "grazing-wall": 1.3, "corner": 1.5, "bar-end": 1.0, "throat": 1.0, "turning": 1.0}
M_RANGE = (1e-9, 1e-2)


def draw_params(system, rng: np.random.Generator, spread: float = 0.3,
                tries: int = 500) -> dict[str, float]:
    """Valid parameters of ``system`` within ``(1 +- spread) * default`` whose table builds."""
    last = None
    for _ in range(tries):
        values = {}
        for p in system.parameters:
            lo, hi = (-spread, spread) if p.default == 0.0 else sorted(
                (p.default * (1 - spread), p.default * (1 + spread)))
            lo, hi = max(lo, p.low), min(hi, p.high)
            v = float(rng.uniform(lo, hi))
            if (p.low_open and v <= p.low) or (p.high_open and v >= p.high):
                continue
            values[p.name] = v
        if len(values) != len(system.parameters):
            continue
        try:
            params = system.resolve(values)
            system_table(system, params)
        except ParameterError as exc:
            last = exc
            continue
        return params
    raise ParameterError(f"{system.name}: no valid parameters drawn in {tries} tries ({last})")


def draw_mass(rng: np.random.Generator, lo: float = M_RANGE[0], hi: float = M_RANGE[1]) -> float:
    """Log-uniform in ``[lo, hi]``."""
    return float(math.exp(rng.uniform(math.log(lo), math.log(hi))))


_loguniform = draw_mass


def fold_y(y, vy, t, ybot, ytop):
    """Height after ``t`` of free vertical motion between ``ybot`` and ``ytop`` (reflecting)."""
    hh = ytop - ybot
    z = (y - ybot) + vy * t
    z = math.fmod(z, 2 * hh)
    if z < 0:
        z += 2 * hh
    return ybot + (z if z <= hh else 2 * hh - z)


@dataclass
class Setting:
    """One table to fuzz: the system, its parameters, table, energy and mass."""

    system: object
    params: dict
    table: object
    E: float
    m: float

    @property
    def period(self) -> float:
        """The bar's shortest period up to the energy ``E`` (harmonic: ``2 pi/sqrt(k)``)."""
        if isinstance(self.table.wall, Smooth):
            return self.system.bar_period(self.params)
        return 2 * math.pi / math.sqrt(self.table.k)


class _Draw:
    def __init__(self, s: Setting, rng: np.random.Generator):
        self.t, self.rng, self.wall, self.E, self.m = s.table, rng, s.table.wall, s.E, s.m
        # the harmonic spring's closed forms; else the wall's U
        self.k = s.table.k if not isinstance(self.wall, Smooth) else None
        self.d, self.bar, self.h0 = s.table.d, s.table.bar, s.table.bar.rest_height
        self.box = s.table.bounding_box()
        ys = [c for sg in s.table.segments for c in (sg.y0, sg.y1)]
        self.ybot, self.ytop = min(ys), max(ys)

    # ------------------------------------------------------------------ pieces
    def sign(self):
        return 1 if self.rng.random() < 0.5 else -1

    def bar_state(self, f=None, phase=None):
        f = self.rng.uniform(0.05, 0.95) if f is None else f
        Eb = f * self.E
        phi = self.rng.uniform(0, 2 * math.pi) if phase is None else phase
        if self.k is None:
            bar = BarPotential(self.wall.U, 0.0, self.wall.reach(self.E), float(self.E))
            y, v = bar.states(Eb, np.array([phi]))
            return float(y[0]), float(v[0])
        return math.sqrt(2 * Eb / self.k) * math.cos(phi), -math.sqrt(2 * Eb) * math.sin(phi)

    def yb_at(self, Y, V, t):
        if self.k is None:
            from .numerics import series_advance

            return series_advance(Y, V, 1.0, np.array(self.wall.dU), t)[0]
        w = math.sqrt(self.k)
        return Y * math.cos(w * t) + V * math.sin(w * t) / w

    def U(self, Y):
        return 0.5 * self.k * Y * Y if self.k is not None else float(self.wall.U(Y))

    def speed(self, Y, V):
        """The particle's speed with the energy the bar at ``(Y, V)`` leaves it."""
        return math.sqrt(2 * max(self.E - 0.5 * V * V - self.U(Y), 0.0) / self.m)

    def position(self, Y):
        px, py = self.t.sample_positions(self.rng, np.array([Y]))
        return float(px[0]), float(py[0])

    def direction(self, sp):
        """A velocity of speed ``sp`` (``d = 1``: ``+-u_p`` and ``+-sp``)."""
        if self.d == 1:
            return self.t.horizontal_speed * self.sign(), sp * self.sign()
        ang = self.rng.uniform(0, 2 * math.pi)
        return sp * math.cos(ang), sp * math.sin(ang)

    def side(self):
        return -1.0 if self.bar.two_sided and self.rng.random() < 0.5 else 1.0

    def offset(self, lo=1e-15, hi=1e-8, zero=0.2):
        return 0.0 if self.rng.random() < zero else _loguniform(self.rng, lo, hi) * self.sign()

    def aim(self, Y, V, x, y, target):
        """The state from ``(x, y)`` with the particle's speed aimed at ``target(t)`` (a
        moving point), ``target`` reached at the arrival time (three fixed-point passes)."""
        speed = self.speed(Y, V)
        t = 0.0
        for _ in range(4):
            cx, cy = target(t)
            dist = math.hypot(cx - x, cy - y)
            if dist == 0.0 or speed == 0.0:
                return None
            t = dist / speed
        cx, cy = target(t)
        dx, dy = cx - x, cy - y
        n = math.hypot(dx, dy)
        return Y, V, x, y, speed * dx / n, speed * dy / n

    def aim_d1(self, target_x, target_y, Y, V):
        """``d = 1``: the state from a start that reaches ``(target_x, target_y(t))``."""
        u = self.t.horizontal_speed
        x0, x1 = self.box[0], self.box[1]
        x = self.rng.uniform(x0, x1)
        if x == target_x:
            return None
        vx = u if x < target_x else -u
        t = abs(target_x - x) / u
        vy = self.speed(Y, V) * self.sign()
        y = fold_y(target_y(t), -vy, t, self.ybot, self.ytop)
        # the path reaches the target moving with +-vy: the fold decides which
        return Y, V, x, y, vx, vy

    # ------------------------------------------------------------------ kinds
    def ensemble(self):
        Y, V = self.bar_state()
        x, y = self.position(Y)
        return (Y, V, x, y, *self.direction(self.speed(Y, V)))

    def slow(self, Y=None, V=None):
        if Y is None:
            Y, V = self.bar_state()
        x, y = self.position(Y)
        sp = _loguniform(self.rng, 0.003, 3.0) * math.sqrt(2 * self.E)
        return (Y, V, x, y, *self.direction(sp))

    def rest(self):
        Y, V = self.bar_state()
        x, y = self.position(Y)
        vx = self.t.horizontal_speed * self.sign() if self.d == 1 else 0.0
        return Y, V, x, y, vx, 0.0

    def _on_bar(self, Y, V, s, rel_v):
        b = self.bar
        x = self.rng.uniform(b.x_min, b.x_max)
        gap = 0.0 if self.rng.random() < 0.15 else _loguniform(self.rng, 1e-15, 1e-9)
        y = math.nextafter(self.h0 + Y, s * math.inf) if gap == 0.0 else self.h0 + Y + s * gap
        vy = V + s * rel_v
        vx = (self.t.horizontal_speed if self.d == 1
              else _loguniform(self.rng, 1e-3, 3.0) * math.sqrt(2 * self.E)) * self.sign()
        return Y, V, x, y, vx, vy

    def riding(self):
        s = self.side()
        f = self.rng.uniform(0.05, 0.95)
        # the bar accelerates into the particle: -s k Y > 0
        A = (abs(self.wall.reach(f * self.E)[0 if s > 0 else 1]) if self.k is None
             else math.sqrt(2 * f * self.E / self.k))
        Y = -s * A * self.rng.uniform(0.05, 1.0)
        V = math.sqrt(max(2 * (f * self.E - self.U(Y)), 0.0))
        V = V if self.rng.random() < 0.5 else -V
        rel = -_loguniform(self.rng, 1e-15, 1e-6) if self.rng.random() < 0.8 else 0.0
        return self._on_bar(Y, V, s, rel)

    def grazing_bar(self, Y=None, V=None):
        if Y is None:
            Y, V = self.bar_state()
        s = self.side()
        rel = _loguniform(self.rng, 1e-12, 1e-2) * self.sign()
        Y, V, x, _, vx, vy = self._on_bar(Y, V, s, rel)
        return Y, V, x, self.h0 + Y + s * _loguniform(self.rng, 1e-14, 1e-4), vx, vy

    def grazing_wall(self):
        Y, V = self.bar_state()
        sp = self.speed(Y, V)
        tab = self.t
        choices = [(what, i) for what, parts in (("seg", tab.segments), ("arc", tab.arcs),
                                                 ("disk", tab.disks)) for i in range(len(parts))]
        what, i = choices[int(self.rng.integers(len(choices)))]
        delta = _loguniform(self.rng, 1e-14, 1e-3)
        alpha = _loguniform(self.rng, 1e-12, 1e-3) * self.sign()
        fwd = self.sign()
        if what == "seg":
            sg = tab.segments[i]
            p = self.rng.uniform(0.01, 0.99)
            dx, dy = sg.x1 - sg.x0, sg.y1 - sg.y0
            L = math.hypot(dx, dy)
            tx, ty = dx / L, dy / L
            nx, ny = -ty, tx  # inward (the table is on the left)
            x = sg.x0 + p * dx + delta * nx
            y = sg.y0 + p * dy + delta * ny
        else:
            if what == "arc":  # just inside it
                c = tab.arcs[i]
                th, r = self.rng.uniform(c.theta0, c.theta1), c.r * (1 - delta)
            else:  # just outside the disk
                c = tab.disks[i]
                th, r = self.rng.uniform(0, 2 * math.pi), c.r * (1 + delta)
            x, y = c.cx + r * math.cos(th), c.cy + r * math.sin(th)
            tx, ty = -math.sin(th), math.cos(th)
        ca, sa = math.cos(alpha), math.sin(alpha)
        ux, uy = fwd * tx, fwd * ty
        ux, uy = ux * ca - uy * sa, ux * sa + uy * ca
        if self.d == 1:  # along a horizontal wall: a slow vertical motion
            return Y, V, x, y, tab.horizontal_speed * (1 if ux >= 0 else -1), sp * uy
        return Y, V, x, y, sp * ux, sp * uy

    def _corners(self):
        tab = self.t
        pts = [(s.x0, s.y0) for s in tab.segments] + [(s.x1, s.y1) for s in tab.segments]
        return sorted({*pts, *((a.cx + a.r * math.cos(th), a.cy + a.r * math.sin(th))
                              for a in tab.arcs for th in (a.theta0, a.theta1))})

    def corner(self):
        Y, V = self.bar_state()
        corners = self._corners()
        cx, cy = corners[int(self.rng.integers(len(corners)))]
        zy, zx = self.offset(), self.offset()
        if self.d == 1:
            return self.aim_d1(cx + zx, lambda t: cy + zy, Y, V)
        x, y = self.position(Y)
        return self.aim(Y, V, x, y, lambda t: (cx + zx, cy + zy))

    def _wall_at(self, yy):
        """The x of each segment crossing height ``yy`` (the bar's ends on the walls)."""
        return [s.x0 + (yy - s.y0) * (s.x1 - s.x0) / (s.y1 - s.y0) for s in self.t.segments
                if s.y0 != s.y1 and min(s.y0, s.y1) <= yy <= max(s.y0, s.y1)]

    def bar_end(self):
        Y, V = self.bar_state()
        b = self.bar
        zx, zy = self.offset(), self.offset()
        if self.d == 1:
            # the free tip of a bar that hangs from a wall, else either end
            ends = [e for e in (b.x_min, b.x_max) if not any(
                abs(s.x0 - e) < 1e-12 and s.x0 == s.x1 for s in self.t.segments)] or [b.x_min]
            ex = ends[int(self.rng.integers(len(ends)))]
            return self.aim_d1(ex + zx, lambda t: self.h0 + self.yb_at(Y, V, t) + zy, Y, V)
        x, y = self.position(Y)
        which = int(self.rng.integers(2))

        def target(t):
            yy = self.h0 + self.yb_at(Y, V, t)
            xs = sorted(self._wall_at(yy))
            ex = (xs[0] if which == 0 else xs[-1]) if xs else (b.x_min if which == 0 else b.x_max)
            ex = min(max(ex, b.x_min), b.x_max)
            return ex + zx, yy + zy
        return self.aim(Y, V, x, y, target)

    def throat(self):
        if not self.t.gaps:
            return self.corner()
        g = self.t.gaps[0]
        Y, V = self.bar_state()
        x, y = self.position(Y)
        sgn = self.sign()
        zx = self.offset(1e-15, 1e-8, zero=0.3)

        def target(t):
            w = min(float(g.width(self.yb_at(Y, V, t))), g.extent)
            return g.center + sgn * w + zx, g.height
        return self.aim(Y, V, x, y, target)

    def turning(self):
        f = self.rng.uniform(0.05, 0.95)
        phase = (0.0 if self.rng.random() < 0.5 else math.pi) + \
            _loguniform(self.rng, 1e-12, 1e-3) * self.sign()
        Y, V = self.bar_state(f, phase)
        return self.grazing_bar(Y, V) if self.rng.random() < 0.5 else self.slow(Y, V)


def draw_state(setting: Setting, kind: str, rng: np.random.Generator):
    """``(kind, state)`` for one member; ``kind`` falls back to ``ensemble`` after 50 misses."""
    dr = _Draw(setting, rng)
    fn = getattr(dr, kind.replace("-", "_"))
    lo, hi = setting.table.y_range
    for _ in range(50):
        try:
            st = fn()
        except (ValueError, ZeroDivisionError, OverflowError, ParameterError):
            st = None
        if st is None or not all(math.isfinite(v) for v in st):
            continue
        if lo < st[0] < hi and setting.table.inside(np.array([st[2]]), np.array([st[3]]),
                                                    st[0])[0]:
            return kind, tuple(float(v) for v in st)
    return "ensemble", tuple(float(v) for v in dr.ensemble())


def draw_kinds(setting: Setting, n: int, rng: np.random.Generator) -> list[str]:
    """``n`` kinds drawn with :data:`WEIGHTS` (``throat`` only where the table has a gap)."""
    kinds = [k for k in KINDS if k != "throat" or setting.table.gaps]
    w = np.array([WEIGHTS[k] for k in kinds])
    return [kinds[i] for i in rng.choice(len(kinds), size=n, p=w / w.sum())]


__all__ = ["KINDS", "M_RANGE", "Setting", "WEIGHTS", "draw_kinds", "draw_mass", "draw_params",
           "draw_state", "fold_y"]
