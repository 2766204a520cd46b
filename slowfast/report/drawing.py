"""Drawing a system: its table, a member's path, the boundary map, an animation.

Every ``plot_*`` function draws on the ``ax`` it is given (default: a new pyplot figure)
and returns it; nothing here chooses a backend. :func:`animate` writes a file and returns
its path. Each artist carries a ``gid`` (``"wall"``, ``"arc"``, ``"disk"``, ``"bar"``,
``"bar-range"``, ``"gap"``, ``"throat"``, ``"path"``, ``"bar-position"``, ``"map"``), so a
test or a caller can find what was drawn.

Where a path comes from (:func:`member_path`, said in :attr:`MemberPath.source`; see also
docs/reference/report.md, "Drawing a system"):

* ``m=None``: the frozen billiard, the bar held at ``y_b``, traced exactly in numpy
  (:mod:`slowfast.direct.billiard`), at unit speed in a random direction unless ``state``
  gives one.
* ``m=<mass ratio>``: a member drawn as ``direct_runs`` draws them and run by the generic
  kernel's checking build (:mod:`slowfast.direct.stress`), which records every event's
  state ``(t, x, y, v_x, v_y, y_b, v_b)`` and raises on a violated invariant; its first
  use compiles that build (about half a minute, then cached). Between events the bar
  moves alone in ``table.wall`` (:func:`bar_motion`); a sticking episode's flight (the
  particle riding the bar) is drawn as its chord.
"""

from __future__ import annotations

import itertools
import logging
import math
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..analysis.plots import new_axes
from ..arguments import arg, integer, non_negative, open_interval, positive
from ..errors import ParameterError

if TYPE_CHECKING:
    from matplotlib.axes import Axes

    from ..api.systems import BoundSystem
    from ..direct.geometry import Table
    from ..direct.walls import Harmonic, Smooth

log = logging.getLogger("slowfast")

__all__ = ["MemberPath", "animate", "boundary_map", "member_path", "plot_boundary_map",
           "plot_table", "plot_trajectory"]

_WALL = {"color": "k", "lw": 1.6, "solid_capstyle": "round"}
_BAR = {"color": "tab:blue", "lw": 3.0, "solid_capstyle": "butt"}
_GAP = {"color": "tab:red", "lw": 2.2, "solid_capstyle": "butt"}
_LEGEND_BELOW = {"fontsize": 7, "loc": "upper center", "bbox_to_anchor": (0.5, -0.14),
                 "ncol": 2, "frameon": False}


def _resolve(system: Any) -> tuple[BoundSystem | None, Table]:
    """``(bound system or None, table)`` from a bound system, a name or a Table."""
    from ..direct.geometry import Table

    if isinstance(system, Table):
        return None, system
    from ..api.systems import as_bound

    bound = as_bound(system)
    return bound, bound.table()


def _bar_range(bound: BoundSystem | None, table: Table) -> tuple[float, float]:
    """The bar positions the energy allows (``U(y) <= E``), inside the table's range."""
    lo, hi = table.y_range
    if bound is not None:
        a, b = bound.reachable_range()
        lo, hi = max(lo, a), min(hi, b)
    return lo, hi


def _check_y_b(table: Table, y_b: float | None) -> float:
    lo, hi = table.y_range
    y = 0.0 if y_b is None else y_b
    try:
        y = float(y)
    except (TypeError, ValueError):
        raise ParameterError(f"{arg('y_b')} must be a number, got {y_b!r}") from None
    if not (math.isfinite(y) and lo < y < hi):
        raise ParameterError(f"{arg('y_b')} = {y} must lie in ({lo:.6g}, {hi:.6g}), the "
                             f"bar positions table {table.name} supports")
    return y


def _frozen(table: Table, y_b: float):
    from ..direct.billiard import FrozenBilliard

    return FrozenBilliard(table, y_b)


# ------------------------------------------------------------------------ table
def plot_table(system: Any, y_b: float | None = None, ax: Axes | None = None, *,
               reach: bool = True, bar: bool = True, legend: bool = True,
               title: str | None = None) -> Axes:
    """The table of ``system`` (a bound system, an installed name or a
    :class:`~slowfast.direct.geometry.Table`) with the bar at ``y_b`` (default 0, its
    rest position).

    One line per fixed segment and per arc, one patch per disk; the bar where it is free
    (thick, blue); ``reach``: the band of heights the bar reaches at the system's energy
    (``U(y) <= E``, shaded); a sliding gap's wall at ``y_b`` (red) and its opening, the
    throat (dotted). Equal aspect; the limits enclose the walls and the band. ``bar``:
    draw the bar (the path functions draw their own); ``legend``: below the axes.
    """
    from matplotlib.patches import Circle, Rectangle

    bound, table = _resolve(system)
    y_b = _check_y_b(table, y_b)
    ax = new_axes(ax, (5.6, 5.0))  # laid out to fit the legend below and the colour bar
    for s in table.segments:
        ax.plot([s.x0, s.x1], [s.y0, s.y1], gid="wall", **_WALL)
    for a in table.arcs:
        th = np.linspace(a.theta0, a.theta1, 181)
        ax.plot(a.cx + a.r * np.cos(th), a.cy + a.r * np.sin(th), gid="arc", **_WALL)
    for c in table.disks:
        ax.add_patch(Circle((c.cx, c.cy), c.r, facecolor="0.8", edgecolor="k", lw=1.4,
                            gid="disk"))
    b, rest = table.bar, table.bar.rest_height
    lo, hi = _bar_range(bound, table)
    if reach and math.isfinite(lo) and math.isfinite(hi):
        ax.add_patch(Rectangle((b.x_min, rest + lo), b.x_max - b.x_min, hi - lo,
                               facecolor="tab:blue", alpha=0.13, lw=0, gid="bar-range",
                               label=f"bar's range y in [{lo:.3g}, {hi:.3g}]"))
    if bar:
        ax.plot(*_bar_line(table, y_b), gid="bar", label=f"bar at y_b = {y_b:.3g}", **_BAR)
    for g, w, walls in _gap_pieces(table, y_b):
        for xa, xb in walls:
            ax.plot([xa, xb], [g.height] * 2, gid="gap", **_GAP)
        if w > 0:
            ax.plot([g.center - w, g.center + w], [g.height] * 2, color="tab:red", lw=1.0,
                    ls=":", gid="throat", label=f"throat |x| < {w:.3g}")
    x0, x1, y0, y1 = _extent(table, bound)
    pad = 0.04 * max(x1 - x0, y1 - y0)
    ax.set(xlim=(x0 - pad, x1 + pad), ylim=(y0 - pad, y1 + pad), aspect="equal", xlabel="x",
           ylabel="table height")
    ax.set_title(title if title is not None else f"{table.name}, y_b = {y_b:.3g}",
                 fontsize=10)
    if legend:
        ax.legend(**_LEGEND_BELOW)
    return ax


def _bar_line(table: Table, y_b: float) -> tuple[np.ndarray, np.ndarray]:
    """The bar's free stretches at ``y_b`` as one polyline (NaN between stretches)."""
    xs, ys = [], []
    bb = _frozen(table, y_b)
    # the free stretches are the pieces of the bar's upper side, left to right
    free = sorted((min(p.x0, p.x1), max(p.x0, p.x1)) for p in bb.pieces
                  if p.part == "bar" and p.x1 > p.x0)
    for x0, x1 in free or [(table.bar.x_min, table.bar.x_max)]:
        xs += [x0, x1, np.nan]
        ys += [bb.bar_height] * 2 + [np.nan]
    return np.array(xs[:-1]), np.array(ys[:-1])


def _gap_pieces(table: Table, y_b: float):
    """Each sliding gap at ``y_b``: ``(gap, w, walls)``, ``w`` the opening's half-width and
    ``walls`` the wall pieces ``(x_a, x_b)`` either side of it."""
    for g in table.gaps:
        w = min(max(float(g.width(y_b)), 0.0), g.extent)
        yield g, w, [(xa, xb) for xa, xb in ((g.center - g.extent, g.center - w),
                                             (g.center + w, g.center + g.extent)) if xb > xa]


def _gap_lines(table: Table, y_b: float) -> tuple[tuple[np.ndarray, np.ndarray], ...]:
    """A sliding gap's wall pieces (one polyline, NaN between) and its opening at ``y_b``."""
    wx, wy, ox, oy = [], [], [], []
    for g, w, walls in _gap_pieces(table, y_b):
        for xa, xb in walls:
            wx += [xa, xb, np.nan]
            wy += [g.height, g.height, np.nan]
        if w > 0:
            ox += [g.center - w, g.center + w, np.nan]
            oy += [g.height, g.height, np.nan]
    return (np.array(wx), np.array(wy)), (np.array(ox), np.array(oy))


def _extent(table: Table, bound: BoundSystem | None) -> tuple[float, float, float, float]:
    """Box around the walls, the disks and the bar's band."""
    x0, x1, y0, y1 = table.bounding_box()
    for c in table.disks:
        x0, x1 = min(x0, c.cx - c.r), max(x1, c.cx + c.r)
        y0, y1 = min(y0, c.cy - c.r), max(y1, c.cy + c.r)
    b = table.bar
    lo, hi = _bar_range(bound, table)
    if math.isfinite(lo) and math.isfinite(hi):
        x0, x1 = min(x0, b.x_min), max(x1, b.x_max)
        y0, y1 = min(y0, b.rest_height + lo), max(y1, b.rest_height + hi)
    return x0, x1, y0, y1


# ------------------------------------------------------------------------ paths
@dataclass(frozen=True)
class MemberPath:
    """One member's path: its states at the window's start, at every event inside the
    window and at its end (``t``, position ``x, y``, velocity after the event
    ``vx, vy``, the bar's ``y_b, v_b``). ``frozen``: the bar held still; ``source``
    says what computed it; ``wall``: the slow wall the bar moves in between events
    (``table.wall``; ``None``: none); ``sticking``: sticking episodes inside the window."""

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    y_b: np.ndarray
    v_b: np.ndarray
    frozen: bool
    source: str
    wall: Harmonic | Smooth | None
    sticking: int = 0

    @property
    def label(self) -> str:
        """A short title: what moved the member."""
        return (f"frozen billiard, y_b = {self.y_b[0]:.3g}" if self.frozen
                else ",".join(self.source.split(",")[:2]))

    def at(self, times: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """Particle ``(x, y)`` and bar ``y_b`` at ``times`` inside the window: straight
        flight from the last event, the bar alone in its wall (:func:`bar_motion`)."""
        return self._at(times)[:3]

    def _at(self, times):
        times = np.asarray(times, float)
        j = np.clip(np.searchsorted(self.t, times, side="right") - 1, 0, self.t.size - 1)
        dt = times - self.t[j]
        x = self.x[j] + dt * self.vx[j]
        y = self.y[j] + dt * self.vy[j]
        yb, vb = bar_motion(None if self.frozen else self.wall, self.y_b[j], self.v_b[j], dt)
        return x, y, yb, vb, j


def bar_motion(wall: Harmonic | Smooth | None, y: np.ndarray, v: np.ndarray,
               dt: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """The bar's ``(y, v)`` a time ``dt`` after ``(y, v)``, alone in ``wall``: the exact
    rotation for a harmonic spring, RK4 on ``y'' = -U'(y)`` for another potential (the
    same number of steps for every entry, at least 200 per radian of the fastest
    frequency ``sqrt(U'')`` the bars' energy reaches), free flight without a wall."""
    from ..direct.walls import Harmonic

    y, v, dt = (np.asarray(a, float) for a in np.broadcast_arrays(y, v, dt))
    if wall is None or (isinstance(wall, Harmonic) and wall.k <= 0):
        return y + dt * v, v.copy()
    if isinstance(wall, Harmonic):
        w = math.sqrt(wall.k)
        c, s = np.cos(w * dt), np.sin(w * dt)
        return y * c + v / w * s, -y * w * s + v * c
    dU = np.array(wall.dU, float)

    def acc(q):
        return -np.polynomial.polynomial.polyval(q, dU)

    # the well's fastest frequency where these bars can go: sqrt(max U'') up to their energy
    lo, hi = wall.reach(float(np.max(0.5 * v * v + wall.U(y), initial=0.0)))
    curv = np.polynomial.polynomial.polyval(np.linspace(lo, hi, 201),
                                            np.polynomial.polynomial.polyder(dU))
    span = float(np.max(np.abs(dt), initial=0.0)) * math.sqrt(max(float(curv.max()), 0.0))
    n = max(8, math.ceil(200.0 * span))
    h = dt / n
    for _ in range(n):
        a1 = acc(y)
        a2 = acc(y + 0.5 * h * v)
        a3 = acc(y + 0.5 * h * (v + 0.5 * h * a1))
        a4 = acc(y + h * (v + 0.5 * h * a2))
        y, v = (y + h * (v + h / 6.0 * (a1 + a2 + a3)),
                v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4))
    return y, v


def _window(t_max: float, t_start: float) -> tuple[float, float]:
    t1 = positive("t_max", t_max)
    t0 = non_negative("t_start", t_start)
    if not t0 < t1:
        raise ParameterError(f"{arg('t_start')} = {t_start} must be below "
                             f"{arg('t_max')} = {t_max}")
    return t0, t1


def _check_events(table: Table, y_b: float, speed: float, t1: float, max_events: int) -> None:
    """Refuse a window that would take more than ``max_events`` flights, estimated from
    Santalo's mean free path ``pi A / P`` at ``y_b`` (before any is traced)."""
    free = math.pi * table.area_fn(y_b) / table.perimeter_fn(y_b)
    n = t1 * speed / free
    if not n <= max_events:
        raise ParameterError(f"{arg('t_max')} = {t1:g} would take about {n:.3g} flights "
                             f"(speed {speed:.3g}, mean free path {free:.3g}), more than "
                             f"max_events = {max_events}: shorten the window")


def member_path(system: Any, t_max: float = 10.0, *, t_start: float = 0.0,
                y_b: float | None = None, m: float | None = None, ensemble: float = 0.9,
                seed: int = 0, state: tuple[float, ...] | None = None,
                max_events: int = 200_000) -> MemberPath:
    """A member's path over the time window ``[t_start, t_max]``.

    ``m=None``: the frozen billiard with the bar at ``y_b`` (default 0); ``state =
    (x, y, v_x, v_y)`` or a position uniform in the free table and a unit velocity in a
    uniform direction from ``seed``. ``m`` given: the direct simulation (see the module
    docstring) from ``state = (y_b, v_b, x, y, v_x, v_y)`` or member 0 of an ensemble
    ``E_b(0) = ensemble E`` drawn from ``seed`` as ``direct_runs`` draws it. A window
    whose flights, estimated from the mean free path, exceed ``max_events`` is refused
    before anything runs.
    """
    bound, table = _resolve(system)
    t0, t1 = _window(t_max, t_start)
    seed = integer("seed", seed, low=0)
    max_events = integer("max_events", max_events, high=10**7)
    if m is None:
        y_b = _check_y_b(table, y_b)
        if state is None:
            rng = np.random.default_rng(seed)
            px, py = table.sample_positions(rng, np.array([y_b]))
            ang = rng.uniform(0.0, 2 * math.pi)
            state = (px[0], py[0], math.cos(ang), math.sin(ang))
        if len(state) != 4:
            raise ParameterError("a frozen path's state is (x, y, v_x, v_y)")
        state = tuple(float(v) for v in state)
        _check_events(table, y_b, math.hypot(state[2], state[3]), t1, max_events)
        o = _frozen(table, y_b).path(*state, t_max=t1, max_bounces=max_events)
        n = o.t.shape[1]
        rows = {f: getattr(o, f)[0] for f in ("t", "x", "y", "vx", "vy")}
        rows["y_b"], rows["v_b"] = np.full(n, y_b), np.zeros(n)
        source = (f"frozen billiard, bar held at y_b = {y_b:.6g} (exact tracer, "
                  "slowfast.direct.billiard)")
        path = MemberPath(frozen=True, source=source, wall=table.wall, **rows)
    else:
        m = open_interval("m", m, 0.0, 1.0)
        ensemble = open_interval("ensemble", ensemble, 0.0, 1.0)
        path = _direct_path(bound, table, t1, m, ensemble, seed, state, max_events)
    return _cut(path, t0, t1)


def _direct_path(bound, table, t1, m, ensemble, seed, state, max_events) -> MemberPath:
    from ..direct.engine import check_mass, initial_states
    from ..direct.stress.runner import checked_member

    m = check_mass(float(m))
    if table.wall is None:
        raise ParameterError(f"table {table.name} has no slow wall: pass a system, or a "
                             "table built by slowfast.direct.system_table")
    if state is None:
        if bound is None:
            raise ParameterError("a Table has no energy: pass a system, or state=")
        rng = np.random.default_rng(seed)
        state = tuple(float(a[0]) for a in initial_states(table, m, bound.energy, ensemble,
                                                          1, rng))
    if len(state) != 6:
        raise ParameterError("a direct path's state is (y_b, v_b, x, y, v_x, v_y)")
    state = tuple(float(v) for v in state)
    lo, hi = table.y_range
    if not (all(math.isfinite(v) for v in state) and lo < state[0] < hi
            and table.inside(np.array([state[2]]), np.array([state[3]]), state[0])[0]):
        raise ParameterError(f"state {state}: the bar must lie in ({lo:.6g}, {hi:.6g}) and "
                             "the particle inside the free table")
    n = int(max_events)
    # the particle's speed never exceeds the one it has with all the energy
    energy = 0.5 * state[1] ** 2 + float(table.wall.U(state[0])) + 0.5 * m * (
        state[4] ** 2 + state[5] ** 2)
    _check_events(table, 0.0 if table.y_range[0] < 0.0 < table.y_range[1] else state[0],
                  math.sqrt(2.0 * energy / m), t1, n)
    r = checked_member(table.pack(), "generic", m, state, t1, n, trace=n)
    if r.n_violations:
        bad = {k: v for k, v in r.violations.items() if v}
        if set(bad) == {"abort"}:
            raise ParameterError(f"more than max_events = {n} events before t = {t1:g}: "
                                 "shorten the window or raise max_events")
        raise ParameterError(f"the direct simulation's checks failed on this member: {bad}")
    start = dict(t=0.0, x=state[2], y=state[3], vx=state[4], vy=state[5], y_b=state[0],
                 v_b=state[1])
    arr = {f: np.asarray([v, *(e[f] for e in r.trace)], float) for f, v in start.items()}
    source = (f"direct simulation, m = {m:g}, generic kernel's checking build "
              f"(slowfast.direct.stress; {r.events} events, every one checked)")
    # each event records the sticking episodes so far
    return MemberPath(frozen=False, source=source, wall=table.wall,
                      sticking=int(r.trace[-1]["stick"]) if len(r.trace) else 0, **arr)


def _cut(p: MemberPath, t0: float, t1: float) -> MemberPath:
    """Keep the events inside ``[t0, t1]`` and add the states at both ends."""
    from dataclasses import replace

    inside = (p.t > t0) & (p.t < t1)
    ends = np.array([t0, t1])
    x, y, yb, vb, j = p._at(ends)

    at = {"t": ends, "x": x, "y": y, "vx": p.vx[j], "vy": p.vy[j], "y_b": yb, "v_b": vb}
    return replace(p, **{f: np.concatenate([a[:1], getattr(p, f)[inside], a[1:]])
                         for f, a in at.items()})


def plot_trajectory(system: Any, t_max: float = 10.0, *, t_start: float = 0.0,
                    y_b: float | None = None, m: float | None = None, ensemble: float = 0.9,
                    seed: int = 0, state: tuple[float, ...] | None = None,
                    path: MemberPath | None = None, ax: Axes | None = None,
                    cmap: str = "viridis", bars: int = 8) -> Axes:
    """A member's path over the window ``[t_start, t_max]`` on its table, each flight a segment
    coloured by its time (colour bar), and the bar at ``bars`` times of the window in
    the same colours (one line for a frozen bar).

    The path is :func:`member_path` of the same arguments, or ``path``; its
    :attr:`~MemberPath.source` is the axes' title.
    """
    from matplotlib.collections import LineCollection
    from matplotlib.colors import Normalize

    bound, table = _resolve(system)
    if path is None:
        path = member_path(bound or table, t_max, t_start=t_start, y_b=y_b, m=m,
                           ensemble=ensemble, seed=seed, state=state)
    ax = plot_table(bound or table, float(path.y_b[0]), ax, bar=False, legend=False,
                    title=path.label)
    norm = Normalize(path.t[0], path.t[-1])
    pts = np.stack([path.x, path.y], 1)
    segs = np.stack([pts[:-1], pts[1:]], 1)
    lc = LineCollection(segs, cmap=cmap, norm=norm, lw=0.9, gid="path")
    lc.set_array(0.5 * (path.t[:-1] + path.t[1:]))
    ax.add_collection(lc)
    ax.figure.colorbar(lc, ax=ax, label="t (time unit)", shrink=0.8)
    from matplotlib import colormaps

    colors = colormaps[cmap]
    times = path.t[:1] if path.frozen else np.linspace(path.t[0], path.t[-1], max(bars, 1))
    for tb in times:
        bx, by = _bar_line(table, float(path.at(np.array([tb]))[2][0]))
        ax.plot(bx, by, color=colors(norm(tb)), lw=2.4, alpha=0.9, gid="bar-position",
                solid_capstyle="butt")
    ax.plot(path.x[0], path.y[0], "o", color=colors(0.0), ms=4, gid="start",
            label="start")
    ax.plot([], [], color=colors(0.0 if path.frozen else 0.5), lw=2.4,
            label="bar (held still)" if path.frozen else f"bar at {len(times)} times")
    if not path.frozen:  # the throat follows the bar: drawn where it starts
        for line in [a for a in ax.lines if a.get_gid() == "throat"]:
            line.set_label(line.get_label() + " at the start")
    ax.legend(**_LEGEND_BELOW)
    return ax


# ------------------------------------------------------------------ boundary map
#: Most hits one boundary map keeps (8 numbers each: 128 MB)
MAX_HITS = 2_000_000


def boundary_map(system: Any, y_b: float | None = None, orbits: int = 60,
                 bounces: int = 400, seed: int = 0):
    """The frozen billiard at ``y_b`` (:class:`~slowfast.direct.billiard.FrozenBilliard`)
    and ``orbits`` orbits of ``bounces`` hits each, started uniformly in phase space
    (position uniform in the free table, direction uniform): ``(billiard, Orbits)``."""
    _, table = _resolve(system)
    y_b = _check_y_b(table, y_b)
    orbits = integer("orbits", orbits, high=10**5)
    bounces = integer("bounces", bounces, high=10**6)
    seed = integer("seed", seed, low=0)
    if orbits * bounces > MAX_HITS:
        raise ParameterError(f"{arg('orbits')} x {arg('bounces')} = {orbits * bounces} hits: "
                             f"at most {MAX_HITS:g} (each is kept in memory)")
    bb = _frozen(table, y_b)
    rng = np.random.default_rng(seed)
    px, py = table.sample_positions(rng, np.full(orbits, y_b))
    ang = rng.uniform(0.0, 2 * math.pi, orbits)
    return bb, bb.trace(px, py, np.cos(ang), np.sin(ang), bounces=bounces)


def plot_boundary_map(system: Any, y_b: float | None = None, orbits: int = 60,
                      bounces: int = 400, ax: Axes | None = None, *, seed: int = 0,
                      cmap: str = "turbo", size: float = 1.0) -> Axes:
    """The frozen billiard's boundary (Birkhoff) map at bar position ``y_b``: each hit's
    arclength ``s`` along the reachable boundary against its tangential velocity
    component ``p = v.tangent/|v|``, for ``orbits`` orbits of ``bounces`` hits, one
    colour per orbit (:func:`boundary_map`).

    A chaotic orbit scatters over its region; a regular one draws a curve, so islands
    (the mushroom's cap orbits that never find the throat) show as banded regions the
    scattered orbits leave empty. Dotted vertical lines separate the boundary's pieces,
    labelled along the top.
    """
    from matplotlib import colormaps

    bb, o = boundary_map(system, y_b, orbits, bounces, seed)
    ax = new_axes(ax, (7.0, 4.4))
    colors = colormaps[cmap](np.linspace(0, 1, o.s.shape[0]))
    order = np.random.default_rng(seed + 1).permutation(o.s.shape[0])
    cols = np.repeat(colors[order], o.s.shape[1] - 1, axis=0)
    s, p = o.s[:, 1:].ravel(), o.p[:, 1:].ravel()
    ok = np.isfinite(s)
    ax.scatter(s[ok], p[ok], s=size, c=cols[ok], marker=".", lw=0, gid="map",
               rasterized=True)
    for pc in bb.pieces:
        ax.axvline(pc.s0, color="0.6", lw=0.5, ls=":")
    for part, run in itertools.groupby(bb.pieces, key=lambda pc: pc.part):
        pcs = list(run)  # consecutive pieces of one part share a label
        a, b = pcs[0].s0, pcs[-1].s0 + pcs[-1].length
        ax.text(0.5 * (a + b), 1.01, part, ha="center", va="bottom", fontsize=7,
                transform=ax.get_xaxis_transform())
    ax.set(xlim=(0.0, bb.length), ylim=(-1.0, 1.0), xlabel="s (arclength along the boundary)",
           ylabel="p = v . tangent / |v|")
    lost = f", {o.lost} lost at corners" if o.lost else ""
    ax.set_title(f"{bb.table.name}: boundary map at y_b = {bb.y_b:.4g}, {o.s.shape[0]} "
                 f"orbits x {o.s.shape[1] - 1} hits{lost}", fontsize=9, pad=14)
    return ax


# --------------------------------------------------------------------- animation
def animate(system: Any, out: str | Path, t_max: float = 5.0, *, t_start: float = 0.0,
            y_b: float | None = None, m: float | None = None, ensemble: float = 0.9,
            seed: int = 0, state: tuple[float, ...] | None = None,
            path: MemberPath | None = None, frames: int = 100, fps: int = 20,
            tail: float | None = None, dpi: int = 80, ax: Axes | None = None) -> Path:
    """A member moving on its table with the bar, written to ``out``; returns the path
    of the file actually written.

    ``.gif``: Pillow (``matplotlib.animation.PillowWriter``). ``.mp4``: ffmpeg where
    matplotlib finds it; otherwise the same animation is written as a GIF beside it
    (``out`` with the suffix ``.gif``) and a warning says so. ``tail``: how much of the
    past path follows the particle (default a fifth of the window). Drawn on ``ax`` if
    given (its figure is the animation's), else on a figure made without pyplot.
    """
    from matplotlib import animation
    from matplotlib.figure import Figure

    out = Path(out)
    if out.suffix.lower() not in (".gif", ".mp4"):
        raise ParameterError(f"animation file {str(out)!r} must end in .gif or .mp4")
    frames = integer("frames", frames, high=10**4)
    fps = integer("fps", fps, high=1000)
    bound, table = _resolve(system)
    if path is None:
        path = member_path(bound or table, t_max, t_start=t_start, y_b=y_b, m=m,
                           ensemble=ensemble, seed=seed, state=state)
    if ax is None:
        x0, x1, y0, y1 = _extent(table, bound)
        ax = Figure(figsize=(min(max(3.8 * (x1 - x0) / (y1 - y0) + 1.0, 2.8), 6.0), 4.4)).subplots()
    plot_table(bound or table, float(path.y_b[0]), ax, bar=False, legend=False)
    # one bar line, moved and cut to the walls again in every frame; the throat follows
    for line in [a for a in ax.lines if a.get_gid() in ("gap", "throat")]:
        line.remove()
    bar, = ax.plot([], [], gid="bar", **_BAR)
    gap, = ax.plot([], [], gid="gap", **_GAP)
    throat, = ax.plot([], [], color="tab:red", lw=1.0, ls=":", gid="throat")
    times = np.linspace(path.t[0], path.t[-1], frames)
    px, py, yb = path.at(times)
    tail = (path.t[-1] - path.t[0]) / 5 if tail is None else float(tail)
    trail, = ax.plot([], [], color="tab:orange", lw=0.8, gid="path")
    dot, = ax.plot([], [], "o", color="tab:orange", ms=5, gid="particle")
    label = ax.text(0.5, 1.0, "", transform=ax.transAxes, fontsize=7, ha="center",
                    va="bottom")
    ax.set_title(path.label, fontsize=8, pad=12)

    def draw(i: int):
        ti = times[i]
        keep = (path.t > ti - tail) & (path.t < ti)
        x0, y0, _ = path.at(np.array([max(ti - tail, path.t[0])]))
        trail.set_data(np.concatenate([x0, path.x[keep], [px[i]]]),
                       np.concatenate([y0, path.y[keep], [py[i]]]))
        dot.set_data([px[i]], [py[i]])
        bar.set_data(*_bar_line(table, float(yb[i])))
        walls, opening = _gap_lines(table, float(yb[i]))
        gap.set_data(*walls)
        throat.set_data(*opening)
        label.set_text(f"t = {ti:.2f}, y_b = {yb[i]:+.3f}")
        return [trail, dot, label, bar, gap, throat]

    anim = animation.FuncAnimation(ax.figure, draw, frames=frames, blit=False)
    if out.suffix.lower() == ".mp4" and not animation.writers.is_available("ffmpeg"):
        log.warning("ffmpeg not found: writing %s instead of %s", out.with_suffix(".gif"), out)
        out = out.with_suffix(".gif")
    writer = (animation.FFMpegWriter(fps=fps) if out.suffix.lower() == ".mp4"
              else animation.PillowWriter(fps=fps))
    tmp = out.with_name(out.name + ".part" + out.suffix)
    try:
        anim.save(str(tmp), writer=writer, dpi=dpi)
        tmp.replace(out)  # a failed write leaves no half file under the name asked for
    finally:
        tmp.unlink(missing_ok=True)
    return out
