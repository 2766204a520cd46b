"""The frozen billiard: a table with its bar held still, traced exactly in numpy.

With the bar fixed at ``y_b`` a springy billiard is an ordinary billiard.
:class:`FrozenBilliard` turns a :class:`~slowfast.direct.geometry.Table` at one bar
position into the boundary a particle can reach (fixed walls and arcs cut where a
one-sided bar covers them, the free part of the bar, both sides of a two-sided bar and of
a sliding gap's wall at its opening ``half_width(y_b)``, the disks) and traces many orbits
side by side, one vectorised step per flight. Every hit is an exact line-segment or
line-circle intersection, so paths and boundary maps are exact up to rounding. Numpy,
not a compiled kernel: figures need at most a few hundred thousand bounces, seconds here,
less than a compile.

Boundary coordinates: :attr:`FrozenBilliard.pieces` each have the table on their LEFT
(walls and arcs counter-clockwise, disks clockwise). ``s`` is the arclength from the
first piece's start, in ``[0, length)`` (:attr:`FrozenBilliard.length` is
``perimeter_fn(y_b)``); ``p = v . tangent / |v|`` in ``[-1, 1]``. ``(s, p)`` are the
Birkhoff coordinates, in which the billiard map preserves ``ds dp``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace
from itertools import accumulate

import numpy as np

from ..errors import ParameterError
from .geometry import Table

__all__ = ["FrozenBilliard", "Orbits", "Piece"]

#: a flight shorter than this (table units / speed) is the piece just left, not a hit
_T_MIN = 1e-12
#: how far off a piece its inside test looks (table units)
_PROBE = 1e-7



def _circle_terms(P: np.ndarray, V: np.ndarray, A: np.ndarray, centres: np.ndarray,
                  radii: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """For paths ``P + t V`` against circles: the offsets ``D = P - centre``, ``B = D.V``
    and the discriminant ``B**2 - A C`` of ``A t**2 + 2 B t + C = 0`` (``A = V.V``)."""
    D = P[:, None] - centres[None]
    B = (D * V[:, None]).sum(2)
    C = (D * D).sum(2) - radii**2
    return D, B, B * B - A * C

@dataclass(frozen=True)
class Piece:
    """One oriented piece of the reachable boundary (the table on its left).

    ``kind``: ``"segment"`` from ``(x0, y0)`` to ``(x1, y1)``; ``"arc"`` (particle
    inside) of centre ``(x0, y0)``, radius ``r``, counter-clockwise from angle ``t0``
    to ``t1``; ``"disk"`` (particle outside) of centre ``(x0, y0)`` and radius ``r``,
    traversed clockwise from angle ``t0`` (``t1 = t0 - 2 pi``). ``part`` says what it
    belongs to: ``"wall"``, ``"arc"``, ``"bar"``, ``"gap"`` or ``"disk"``; ``s0`` is
    where its arclength starts.
    """

    kind: str
    part: str
    x0: float
    y0: float
    x1: float = 0.0
    y1: float = 0.0
    r: float = 0.0
    t0: float = 0.0
    t1: float = 0.0
    s0: float = 0.0

    @property
    def length(self) -> float:
        if self.kind == "segment":
            return math.hypot(self.x1 - self.x0, self.y1 - self.y0)
        return self.r * abs(self.t1 - self.t0)

    def points(self, n: int = 64) -> tuple[np.ndarray, np.ndarray]:
        """Points along the piece, in its direction (for drawing)."""
        if self.kind == "segment":
            return np.array([self.x0, self.x1]), np.array([self.y0, self.y1])
        th = np.linspace(self.t0, self.t1, n)
        return self.x0 + self.r * np.cos(th), self.y0 + self.r * np.sin(th)

    def start(self) -> tuple[float, float]:
        x, y = self.points(2)
        return float(x[0]), float(y[0])

    def end(self) -> tuple[float, float]:
        x, y = self.points(2)
        return float(x[-1]), float(y[-1])


@dataclass(frozen=True)
class Orbits:
    """Orbits of a frozen billiard, one row per orbit, one column per event.

    Column 0 is the initial state (``piece = -1``, ``s`` and ``p`` NaN); column ``j``
    is the ``j``-th hit, the velocity the one after it. An orbit that found no wall
    ahead (it slipped through a corner by rounding) is NaN from there on, and counted
    in ``lost``.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    piece: np.ndarray
    s: np.ndarray
    p: np.ndarray
    lost: int


class FrozenBilliard:
    """``table`` with its bar held at ``y_b``: the reachable boundary, and orbits on it."""

    def __init__(self, table: Table, y_b: float) -> None:
        y_b = float(y_b)
        lo, hi = table.y_range
        if not (math.isfinite(y_b) and lo < y_b < hi):
            raise ParameterError(f"bar position y_b = {y_b} must lie in ({lo:g}, {hi:g}) "
                                 f"for table {table.name}")
        self.table, self.y_b = table, y_b
        self.bar_height = table.bar.rest_height + y_b
        pieces = self._chain(self._walls()) + self._two_sided() + self._disks()
        s0 = list(accumulate((pc.length for pc in pieces), initial=0.0))
        self.pieces: tuple[Piece, ...] = tuple(
            replace(pc, s0=s) for pc, s in zip(pieces, s0, strict=False))
        self.length = s0[-1]
        self._arrays()

    # ---------------------------------------------------------------- the boundary
    def _inside(self, x: float, y: float) -> bool:
        return bool(self.table.inside(np.array([x]), np.array([y]), self.y_b)[0])

    def _reachable(self, pc: Piece) -> bool:
        """Whether the free table lies just left of the piece's middle."""
        xs, ys = pc.points(3)
        # an arc's chord is parallel to its tangent at the middle
        dx, dy = xs[-1] - xs[0], ys[-1] - ys[0]
        nrm = math.hypot(dx, dy)
        xm, ym = (0.5 * (xs[0] + xs[1]), 0.5 * (ys[0] + ys[1])) if pc.kind == "segment" \
            else (xs[1], ys[1])
        return self._inside(xm - _PROBE * dy / nrm, ym + _PROBE * dx / nrm)

    def _walls(self) -> list[Piece]:
        """Fixed segments and arcs, cut where a one-sided bar's line crosses them, kept
        where the free table is on their left."""
        t, h = self.table, self.bar_height
        cut = not t.bar.two_sided
        out: list[Piece] = []
        for s in t.segments:
            ends = [0.0, 1.0]
            if cut and (s.y0 - h) * (s.y1 - h) < 0:
                ends.insert(1, (h - s.y0) / (s.y1 - s.y0))
            for u0, u1 in zip(ends[:-1], ends[1:], strict=True):
                pc = Piece("segment", "wall", s.x0 + u0 * (s.x1 - s.x0),
                           s.y0 + u0 * (s.y1 - s.y0), s.x0 + u1 * (s.x1 - s.x0),
                           s.y0 + u1 * (s.y1 - s.y0))
                if pc.length > 0 and self._reachable(pc):
                    out.append(pc)
        for a in t.arcs:
            cuts = [a.theta0, a.theta1]
            if cut and abs(h - a.cy) < a.r:
                base = math.asin((h - a.cy) / a.r)
                for th in (base, math.pi - base):
                    th = a.theta0 + (th - a.theta0) % (2 * math.pi)
                    if a.theta0 < th < a.theta1:
                        cuts.append(th)
            cuts.sort()
            for t0, t1 in zip(cuts[:-1], cuts[1:], strict=True):
                pc = Piece("arc", "arc", a.cx, a.cy, r=a.r, t0=t0, t1=t1)
                if t1 > t0 and self._reachable(pc):
                    out.append(pc)
        return out + (self._bar(top=True) if cut else [])

    def _bar(self, top: bool) -> list[Piece]:
        """The free part of the bar's ``top`` (or bottom) side: the bar's line cut where
        walls cross it, kept where the table is free beside it."""
        t, h, b = self.table, self.bar_height, self.table.bar
        xs = [b.x_min, b.x_max]
        for s in t.segments:
            if s.y0 != s.y1 and (s.y0 - h) * (s.y1 - h) <= 0:
                xs.append(s.x0 + (h - s.y0) * (s.x1 - s.x0) / (s.y1 - s.y0))
        for a in t.arcs:
            if abs(h - a.cy) < a.r:
                dx = math.sqrt(a.r**2 - (h - a.cy) ** 2)
                xs += [a.cx - dx, a.cx + dx]
        xs = sorted(x for x in set(xs) if b.x_min <= x <= b.x_max)
        side = _PROBE if top else -_PROBE
        return [Piece("segment", "bar", *((x0, h, x1, h) if top else (x1, h, x0, h)))
                for x0, x1 in zip(xs[:-1], xs[1:], strict=True)
                if x1 > x0 and self._inside(0.5 * (x0 + x1), h + side)]

    def _two_sided(self) -> list[Piece]:
        """Both sides of a two-sided bar and of a sliding gap's wall at its opening."""
        out = self._bar(top=True) + self._bar(top=False) if self.table.bar.two_sided else []
        for g in self.table.gaps:
            w = min(max(float(g.width(self.y_b)), 0.0), g.extent)
            for xa, xb in ((g.center - g.extent, g.center - w), (g.center + w,
                                                                 g.center + g.extent)):
                if xb > xa:
                    out += [Piece("segment", "gap", xa, g.height, xb, g.height),
                            Piece("segment", "gap", xb, g.height, xa, g.height)]
        return out

    def _disks(self) -> list[Piece]:
        return [Piece("disk", "disk", c.cx, c.cy, r=c.r, t0=0.5 * math.pi,
                      t1=0.5 * math.pi - 2 * math.pi) for c in self.table.disks]

    @staticmethod
    def _chain(pieces: list[Piece]) -> list[Piece]:
        """The one-sided pieces in boundary order: each next one starts where the last
        ended, so ``s`` runs continuously around the table."""
        left, out = list(pieces), []
        while left:
            out.append(left.pop(0))
            while nxt := next((q for q in left if math.dist(q.start(), out[-1].end()) < 1e-9),
                              None):
                left.remove(nxt)
                out.append(nxt)
        return out

    def _arrays(self) -> None:
        ps = self.pieces
        self._seg, self._arc, self._dsk = (
            np.array([i for i, q in enumerate(ps) if q.kind == kind], int)
            for kind in ("segment", "arc", "disk"))

        def col(idx, name):
            return np.array([getattr(ps[i], name) for i in idx], float)

        def xy(idx, x="x0", y="y0"):
            return np.stack([col(idx, x), col(idx, y)], 1)

        self._sa = xy(self._seg)
        d = self._sd = xy(self._seg, "x1", "y1") - self._sa
        self._sl2 = (d * d).sum(1)
        self._sn = np.stack([-d[:, 1], d[:, 0]], 1) / np.sqrt(self._sl2)[:, None]
        self._ac, self._dc = xy(self._arc), xy(self._dsk)
        self._ar, self._a0, self._a1 = (col(self._arc, f) for f in ("r", "t0", "t1"))
        self._dr = col(self._dsk, "r")

    # ------------------------------------------------------------------- tracing
    def _hits(self, P: np.ndarray, V: np.ndarray) -> np.ndarray:
        """Flight time to every piece, ``(orbits, pieces)``; inf where it is not hit."""
        n = P.shape[0]
        T = np.full((n, len(self.pieces)), np.inf)
        if self._seg.size:
            vn = V @ self._sn.T
            dist = (self._sa[None] - P[:, None]) * self._sn[None]
            with np.errstate(divide="ignore", invalid="ignore"):
                t = dist.sum(2) / vn
                Q = P[:, None] + t[..., None] * V[:, None] - self._sa[None]
                u = (Q * self._sd[None]).sum(2) / self._sl2
            ok = (vn < 0) & (t > _T_MIN) & (u >= 0) & (u <= 1)
            T[:, self._seg] = np.where(ok, t, np.inf)
        A = (V * V).sum(1)[:, None]
        if self._arc.size:
            D, B, disc = _circle_terms(P, V, A, self._ac, self._ar)
            with np.errstate(invalid="ignore"):
                t = (-B + np.sqrt(disc)) / A  # the exit root: the particle is inside
            Q = D + t[..., None] * V[:, None]
            th = np.arctan2(Q[..., 1], Q[..., 0])
            rel = np.mod(th - self._a0, 2 * math.pi)
            ok = (disc >= 0) & (t > _T_MIN) & (rel <= self._a1 - self._a0)
            T[:, self._arc] = np.where(ok, t, np.inf)
        if self._dsk.size:
            _, B, disc = _circle_terms(P, V, A, self._dc, self._dr)
            with np.errstate(invalid="ignore"):
                t = (-B - np.sqrt(disc)) / A  # the entry root: the particle is outside
            ok = (disc > 0) & (B < 0) & (t > _T_MIN)
            T[:, self._dsk] = np.where(ok, t, np.inf)
        return T

    def _reflect(self, Q: np.ndarray, V: np.ndarray, k: np.ndarray):
        """Velocity after the hit of piece ``k`` at ``Q``, and the hit's ``(s, p)``."""
        N = np.zeros_like(Q)
        Tg = np.zeros_like(Q)
        s = np.zeros(Q.shape[0])
        for i, pc in enumerate(self.pieces):
            m = k == i
            if not m.any():
                continue
            q = Q[m]
            if pc.kind == "segment":
                d = np.array([pc.x1 - pc.x0, pc.y1 - pc.y0]) / pc.length
                Tg[m] = d
                N[m] = (-d[1], d[0])
                s[m] = pc.s0 + np.clip((q - (pc.x0, pc.y0)) @ d, 0.0, pc.length)
            else:
                th = np.arctan2(q[:, 1] - pc.y0, q[:, 0] - pc.x0)
                c, sn = np.cos(th), np.sin(th)
                if pc.kind == "arc":
                    Tg[m] = np.stack([-sn, c], 1)
                    N[m] = np.stack([-c, -sn], 1)
                    s[m] = pc.s0 + pc.r * np.clip(np.mod(th - pc.t0, 2 * math.pi), 0.0,
                                                  pc.t1 - pc.t0)
                else:
                    Tg[m] = np.stack([sn, -c], 1)
                    N[m] = np.stack([c, sn], 1)
                    s[m] = pc.s0 + pc.r * np.mod(pc.t0 - th, 2 * math.pi)
        speed = np.sqrt((V * V).sum(1))
        p = (V * Tg).sum(1) / speed
        vn = (V * N).sum(1)
        return V - 2.0 * vn[:, None] * N, s, p

    def trace(self, x, y, vx, vy, bounces: int, *, check: bool = True) -> Orbits:
        """``bounces`` hits of each orbit from the states ``(x, y, vx, vy)`` (arrays of
        one length; each position inside the free table, each speed > 0). ``check=False``
        skips the inside test, for a state on the boundary just after a hit."""
        cols = np.broadcast_arrays(*(np.atleast_1d(np.asarray(a, float)).ravel()
                                     for a in (x, y, vx, vy)))
        P, V = np.stack(cols[:2], 1).copy(), np.stack(cols[2:], 1).copy()
        bounces = int(bounces)
        if bounces < 0:
            raise ParameterError(f"bounces must be >= 0, got {bounces}")
        if not (np.isfinite(P).all() and np.isfinite(V).all()):
            raise ParameterError("orbit states must be finite")
        if not ((V * V).sum(1) > 0).all():
            raise ParameterError("every orbit needs a speed > 0")
        if check and not self.table.inside(P[:, 0], P[:, 1], self.y_b).all():
            raise ParameterError(f"an orbit starts outside the free table at y_b = {self.y_b}")
        n = P.shape[0]
        shape = (n, bounces + 1)
        out = {f: np.full(shape, np.nan) for f in ("t", "x", "y", "vx", "vy", "s", "p")}
        piece = np.full(shape, -1, int)
        out["t"][:, 0], out["x"][:, 0], out["y"][:, 0] = 0.0, P[:, 0], P[:, 1]
        out["vx"][:, 0], out["vy"][:, 0] = V[:, 0], V[:, 1]
        t = np.zeros(n)
        alive = np.ones(n, bool)
        for j in range(1, bounces + 1):
            idx = np.flatnonzero(alive)
            if idx.size == 0:
                break
            T = self._hits(P[idx], V[idx])
            k = T.argmin(1)
            dt = T[np.arange(idx.size), k]
            gone = ~np.isfinite(dt)
            alive[idx[gone]] = False
            idx, k, dt = idx[~gone], k[~gone], dt[~gone]
            Q = P[idx] + dt[:, None] * V[idx]
            Vn, s, p = self._reflect(Q, V[idx], k)
            P[idx], V[idx] = Q, Vn
            t[idx] += dt
            for f, v in (("t", t[idx]), ("x", Q[:, 0]), ("y", Q[:, 1]), ("vx", Vn[:, 0]),
                         ("vy", Vn[:, 1]), ("s", s), ("p", p)):
                out[f][idx, j] = v
            piece[idx, j] = k
        return Orbits(piece=piece, lost=int((~alive).sum()), **out)

    def path(self, x: float, y: float, vx: float, vy: float, t_max: float,
             max_bounces: int = 1_000_000) -> Orbits:
        """One orbit's hits up to time ``t_max`` (one row; the last column is the state
        at ``t_max``, on the flight after the last hit, with ``piece = -1``)."""
        if not (math.isfinite(t_max) and t_max > 0):
            raise ParameterError(f"t_max must be finite and > 0, got {t_max}")
        rows, t0, state, total, check = [], 0.0, (x, y, vx, vy), 0, True
        while True:
            step = min(4096, max_bounces - total)
            if step <= 0:
                raise ParameterError(f"more than {max_bounces} bounces before t = {t_max:g}: "
                                     "shorten the time window")
            o = self.trace(*state, bounces=step, check=check)
            if o.lost:
                raise ParameterError("the orbit slipped out through a corner (rounding): "
                                     "start it elsewhere")
            o.t[:] += t0
            done = np.flatnonzero(o.t[0] > t_max)
            cols = slice(0 if not rows else 1, done[0] if done.size else o.t.shape[1])
            rows.append({f: getattr(o, f)[0, cols] for f in
                         ("t", "x", "y", "vx", "vy", "piece", "s", "p")})
            total += step
            if done.size:
                j = done[0] - 1
                dt = t_max - o.t[0, j]
                end = {"t": t_max, "x": o.x[0, j] + dt * o.vx[0, j],
                       "y": o.y[0, j] + dt * o.vy[0, j], "vx": o.vx[0, j], "vy": o.vy[0, j],
                       "piece": -1, "s": np.nan, "p": np.nan}
                rows.append({f: np.atleast_1d(v) for f, v in end.items()})
                break
            t0 = o.t[0, -1]
            state = (o.x[0, -1], o.y[0, -1], o.vx[0, -1], o.vy[0, -1])
            check = False  # the next block starts on the boundary, at the last hit
        cat = {f: np.concatenate([r[f] for r in rows])[None] for f in rows[0]}
        return Orbits(lost=0, **cat)
