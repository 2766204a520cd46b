"""Tables as data: fixed walls, disks, one moving bar, sliding gaps.

The generic kernel (:mod:`slowfast.direct.toolkit`) is compiled once and runs any table,
so a table must reduce to plain arrays and numbers. The classes here are frozen and
validate in their constructors; :meth:`Table.pack` turns them into the structured arrays
the kernels read (:mod:`slowfast.direct.toolkit.records`). The pieces and their
conventions: ``docs/howto/add-a-table.md``. In short:

* :class:`Segment`: the table lies to the LEFT of ``(x0, y0) -> (x1, y1)``; specular.
* :class:`Arc`: centre ``(cx, cy)``, radius ``r``, ``theta0`` ccw to ``theta1``; the
  particle inside.
* :class:`Disk`: a dispersing scatterer, the particle outside; strictly inside the walls
  and out of the bar's reach (checked when ``y_range`` is finite).
* :class:`Bar`: horizontal, ``x_min <= x <= x_max`` at ``rest_height + y_b(t)``, ``y_b``
  moving in the table's ``wall``; one-sided: a floor (particle above); two-sided: a slit.
* :class:`SlidingGap`: a thin two-sided wall at ``height`` on ``half_width(y_b) <= |x -
  center| <= extent``, sliding along itself: a hit flips ``v_y`` and exchanges no energy;
  hit or pass is decided at the crossing instant.

Inside test (sampler, tests): parity of a ``+x`` ray's crossings with the segments and
arcs, which must form a closed curve (horizontal segments never count, so a closing
floor below the bar's reach is harmless); above a one-sided bar; outside every disk.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field, replace

import numpy as np

from ..errors import ParameterError
from .walls import Harmonic, Smooth

__all__ = ["Arc", "Bar", "Disk", "PackedTable", "Segment", "SlidingGap", "Table"]


def _finite(name: str, *vals: float) -> None:
    for v in vals:
        if not math.isfinite(v):
            raise ParameterError(f"{name}: all coordinates must be finite, got {vals}")


def _segment_distance(s: Segment, x: float, y: float) -> float:
    """Distance from ``(x, y)`` to segment ``s``."""
    dx, dy = s.x1 - s.x0, s.y1 - s.y0
    p = min(1.0, max(0.0, ((x - s.x0) * dx + (y - s.y0) * dy) / (dx * dx + dy * dy)))
    return math.hypot(x - s.x0 - p * dx, y - s.y0 - p * dy)


@dataclass(frozen=True)
class Segment:
    """Fixed straight wall; the table is on its left (see module docstring)."""

    x0: float
    y0: float
    x1: float
    y1: float

    def __post_init__(self) -> None:
        _finite("Segment", self.x0, self.y0, self.x1, self.y1)
        if self.x0 == self.x1 and self.y0 == self.y1:
            raise ParameterError(f"Segment has zero length: {self}")

    @property
    def length(self) -> float:
        return math.hypot(self.x1 - self.x0, self.y1 - self.y0)


@dataclass(frozen=True)
class Arc:
    """Fixed circular arc, particle inside, from ``theta0`` ccw to ``theta1``."""

    cx: float
    cy: float
    r: float
    theta0: float
    theta1: float

    def __post_init__(self) -> None:
        _finite("Arc", self.cx, self.cy, self.r, self.theta0, self.theta1)
        if self.r <= 0:
            raise ParameterError(f"Arc radius must be > 0, got {self.r}")
        span = self.theta1 - self.theta0
        if not (0 < span <= 2 * math.pi):
            raise ParameterError(f"Arc needs 0 < theta1 - theta0 <= 2 pi, got {span}")

    @property
    def length(self) -> float:
        return self.r * (self.theta1 - self.theta0)


@dataclass(frozen=True)
class Disk:
    """Fixed disk, particle outside: a dispersing (convex) scatterer."""

    cx: float
    cy: float
    r: float

    def __post_init__(self) -> None:
        _finite("Disk", self.cx, self.cy, self.r)
        if self.r <= 0:
            raise ParameterError(f"Disk radius must be > 0, got {self.r}")

    @property
    def length(self) -> float:
        return 2.0 * math.pi * self.r

    @property
    def area(self) -> float:
        return math.pi * self.r * self.r


@dataclass(frozen=True)
class Bar:
    """The moving wall: horizontal, at height ``rest_height + y_b(t)``."""

    x_min: float
    x_max: float
    rest_height: float
    two_sided: bool = False

    def __post_init__(self) -> None:
        _finite("Bar", self.x_min, self.x_max, self.rest_height)
        if not self.x_min < self.x_max:
            raise ParameterError(f"Bar needs x_min < x_max, got {self.x_min}, {self.x_max}")


@dataclass(frozen=True)
class SlidingGap:
    """Thin horizontal wall with an opening ``|x - center| < half_width(y_b, *args)``.

    ``half_width`` must be a numba-jitted function defined at module level (e.g. from
    :func:`slowfast.symbolic.codegen.njit`): kernels import it by name, so they can be
    cached (:func:`slowfast.direct.toolkit.table_module`). ``args`` (floats, possibly
    none) follow the bar position, so one function, and one generic-kernel build, serves
    every parameter set. :meth:`width` evaluates the opening.
    """

    height: float
    center: float
    extent: float
    half_width: Callable[..., float]
    args: tuple[float, ...] = ()

    def __post_init__(self) -> None:
        _finite("SlidingGap", self.height, self.center, self.extent)
        if self.extent <= 0:
            raise ParameterError(f"SlidingGap extent must be > 0, got {self.extent}")
        if not hasattr(self.half_width, "py_func"):
            raise ParameterError("SlidingGap.half_width must be a numba-jitted function")
        try:
            args = tuple(float(a) for a in self.args)
        except (TypeError, ValueError) as exc:
            raise ParameterError(f"SlidingGap args must be numbers, got {self.args!r}") from exc
        _finite("SlidingGap args", *args)
        object.__setattr__(self, "args", args)

    def width(self, y_b: float) -> float:
        """The opening's half-width at bar position ``y_b``."""
        return self.half_width(y_b, *self.args)


@dataclass(frozen=True)
class PackedTable:
    """What the kernels read: wall arrays (structured, see
    :mod:`slowfast.direct.toolkit.records`) and the table's named parts.

    Each kernel turns it into its own table record (e.g.
    :func:`slowfast.direct.toolkit.generic_table`), or says what does not fit.
    """

    segs: np.ndarray
    arcs: np.ndarray
    disks: np.ndarray
    k: float
    d: int
    bar: Bar
    gap: SlidingGap | None
    name: str = "table"
    #: the gap's parameters (``SlidingGap.args``; empty without a gap), for kernels that
    #: read them at run time
    gap_args: np.ndarray = field(default_factory=lambda: np.zeros(0))
    #: the slow wall (:mod:`slowfast.direct.walls`; ``None``: no spring, frozen runs only);
    #: ``k`` is its spring when harmonic, NaN otherwise
    wall: Harmonic | Smooth | None = None

    @property
    def wall_kind(self) -> str:
        """``"harmonic"``, ``"smooth"`` or ``"none"``: what a kernel must support."""
        return self.wall.kind if self.wall is not None else "none"


@dataclass(frozen=True)
class Table:
    """A springy billiard: fixed walls, one bar in a slow potential, optional gaps.

    The bar's potential ``wall`` (:mod:`slowfast.direct.walls`) is the description's:
    ``build_table`` leaves it out and :func:`slowfast.direct.engine.system_table` adds it
    from ``System.potential`` (refusing a table whose bar rest disagrees). ``k`` is the
    harmonic wall's spring (:class:`ParameterError` for another wall or none).

    ``d = 1``: only vertical motion exchanges energy, ``horizontal_speed`` is constant
    (ROB; ``E_p = m v_y**2/2``); ``d = 2``: ``E_p = m |v|**2/2``. ``area_fn(y_b)`` and
    ``perimeter_fn(y_b)`` give the free area and boundary length (interior walls counted
    twice, the gap's wall at the opening ``half_width(y_b)``, disks by circumference), for
    the sampler checks and the Santalo test. ``y_range`` bounds the bar positions the
    geometry supports; ``kernel`` names a registered kernel
    (:func:`slowfast.direct.engine.register_kernel`), ``None`` for the generic one;
    ``disks`` are fixed scatterers, the particle outside.
    """

    segments: tuple[Segment, ...]
    arcs: tuple[Arc, ...]
    bar: Bar
    gaps: tuple[SlidingGap, ...]
    d: int
    area_fn: Callable[[float], float]
    perimeter_fn: Callable[[float], float]
    horizontal_speed: float | None = None
    y_range: tuple[float, float] = (-math.inf, math.inf)
    name: str = "table"
    kernel: str | None = None
    params: dict = field(default_factory=dict)
    disks: tuple[Disk, ...] = ()
    wall: Harmonic | Smooth | None = None

    def __post_init__(self) -> None:
        if self.d not in (1, 2):
            raise ParameterError(f"d must be 1 or 2, got {self.d}")
        if self.wall is not None and not isinstance(self.wall, (Harmonic, Smooth)):
            raise ParameterError(f"wall must be a slowfast.direct.walls wall, got {self.wall!r}")
        if self.d == 1 and not (self.horizontal_speed and self.horizontal_speed > 0):
            raise ParameterError("d = 1 tables need horizontal_speed > 0 (|u_p|)")
        if len(self.gaps) > 1:
            raise ParameterError("the kernels support at most one SlidingGap")
        if not self.segments and not self.arcs:
            raise ParameterError("a table needs fixed walls")
        for name in ("segments", "arcs", "gaps", "disks"):
            object.__setattr__(self, name, tuple(getattr(self, name)))
        self._check_disks()

    def _check_disks(self) -> None:
        """Disks inside the walls, apart, and out of the bar's reach (sticking assumes it)."""
        if not self.disks:
            return
        lo, hi = self.y_range
        rest, b = self.bar.rest_height, self.bar
        ang = np.linspace(0.0, 2.0 * math.pi, 256, endpoint=False)
        for i, c in enumerate(self.disks):
            # the rim inside the walls and no segment closer than r to the centre
            rim = self._inside_walls(c.cx + c.r * np.cos(ang), c.cy + c.r * np.sin(ang))
            near = [s for s in self.segments if _segment_distance(s, c.cx, c.cy) <= c.r]
            if not rim.all() or near:
                raise ParameterError(f"disk {i} {c} is not strictly inside the table's walls")
            for j, o in enumerate(self.disks[:i]):
                if math.hypot(c.cx - o.cx, c.cy - o.cy) <= c.r + o.r:
                    raise ParameterError(f"disks {j} and {i} overlap or touch")
            if not (math.isfinite(lo) and math.isfinite(hi)):
                continue
            over = b.x_min < c.cx + c.r and c.cx - c.r < b.x_max
            if over and (c.cy - c.r < rest + hi and c.cy + c.r > rest + lo if b.two_sided
                         else c.cy - c.r <= rest + hi):
                raise ParameterError(f"disk {i} {c} is within the bar's reach "
                                     f"(bar heights {rest + lo} .. {rest + hi})")

    @property
    def k(self) -> float:
        """The harmonic wall's spring ``k`` (:class:`ParameterError` for another wall)."""
        if isinstance(self.wall, Harmonic):
            return self.wall.k
        if self.wall is None:
            raise ParameterError(f"table {self.name} has no slow wall: build it from its "
                                 "description (slowfast.direct.system_table)")
        raise ParameterError(f"table {self.name}'s bar moves in U = {self.wall.text}, not on a "
                             "harmonic spring: this needs the harmonic wall")

    def with_wall(self, wall: Harmonic | Smooth) -> Table:
        """The same table with the slow wall ``wall``."""
        return replace(self, wall=wall)

    # ------------------------------------------------------------------ packing
    def pack(self) -> PackedTable:
        """Structured wall arrays and the named parts, for the kernels.

        ``segs``: end points, the unit inward normal ``n`` (left of ``a -> b``),
        ``2/(n.n)`` and ``1/|b - a|^2``; ``arcs``: centre, radius, unit vectors to the
        end points and ``big`` (spans more than pi); ``disks``: centre, radius (see
        :mod:`slowfast.direct.toolkit.records`).
        """
        from .toolkit.records import ARC, DISK, SEGMENT

        segs = np.zeros(len(self.segments), SEGMENT)
        for i, s in enumerate(self.segments):
            dx, dy = s.x1 - s.x0, s.y1 - s.y0
            nrm = math.hypot(-dy, dx)
            nx, ny = -dy / nrm, dx / nrm
            segs[i] = (s.x0, s.y0, s.x1, s.y1, nx, ny, 2.0 / (nx * nx + ny * ny),
                       1.0 / (dx * dx + dy * dy))
        # filled, not built from a list: an arc record's padding bytes are hashed into the
        # table module's name (the compile cache's key), so they must be zeros, not whatever
        # the allocation held
        arcs = np.zeros(len(self.arcs), ARC)
        for j, a in enumerate(self.arcs):
            arcs[j] = (a.cx, a.cy, a.r, math.cos(a.theta0), math.sin(a.theta0),
                       math.cos(a.theta1), math.sin(a.theta1), a.theta1 - a.theta0 > math.pi)
        disks = np.array([(c.cx, c.cy, c.r) for c in self.disks], DISK)
        gap = self.gaps[0] if self.gaps else None
        k = self.wall.k if isinstance(self.wall, Harmonic) else math.nan
        return PackedTable(segs, arcs, disks, k, int(self.d), self.bar, gap,
                           self.name, np.array(gap.args if gap else (), float), self.wall)

    # ------------------------------------------------------------- inside test
    def inside(self, x: np.ndarray, y: np.ndarray, y_b: float | np.ndarray) -> np.ndarray:
        """Boolean mask: points inside the free table for bar position(s) ``y_b``."""
        x = np.asarray(x, float)
        y = np.asarray(y, float)
        inside = self._inside_walls(x, y)
        for c in self.disks:
            inside &= (x - c.cx) ** 2 + (y - c.cy) ** 2 > c.r * c.r
        if not self.bar.two_sided:
            inside &= y > self.bar.rest_height + y_b
        return inside

    def _inside_walls(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Parity of the crossings with the segments and arcs (no disks, no bar)."""
        cross = np.zeros(x.shape, dtype=np.int64)
        for s in self.segments:
            if s.y0 == s.y1:
                continue
            lo, hi = min(s.y0, s.y1), max(s.y0, s.y1)
            on = (y >= lo) & (y < hi)
            xs = s.x0 + (y - s.y0) * (s.x1 - s.x0) / (s.y1 - s.y0)
            cross += on & (xs > x)
        for a in self.arcs:
            dy = y - a.cy
            ok = np.abs(dy) < a.r
            dx = np.sqrt(np.where(ok, a.r**2 - dy**2, 0.0))
            for sgn in (1.0, -1.0):
                xs = a.cx + sgn * dx
                th = np.mod(np.arctan2(dy, sgn * dx) - a.theta0, 2 * math.pi)
                on_arc = th <= (a.theta1 - a.theta0)
                cross += ok & on_arc & (xs > x)
        return (cross % 2) == 1

    def bounding_box(self) -> tuple[float, float, float, float]:
        xs = [c for s in self.segments for c in (s.x0, s.x1)]
        ys = [c for s in self.segments for c in (s.y0, s.y1)]
        for a in self.arcs:
            xs += [a.cx - a.r, a.cx + a.r]
            ys += [a.cy - a.r, a.cy + a.r]
        return min(xs), max(xs), min(ys), max(ys)

    def sample_positions(
        self, rng: np.random.Generator, y_b: np.ndarray
    ) -> tuple[np.ndarray, np.ndarray]:
        """Positions uniform in the free table, one per entry of ``y_b`` (rejection)."""
        y_b = np.asarray(y_b, float)
        n = y_b.size
        x0, x1, ylo, y1 = self.bounding_box()
        px, py = np.empty(n), np.empty(n)
        todo = np.arange(n)
        for _ in range(10_000):
            if todo.size == 0:
                break
            lo = ylo if self.bar.two_sided else np.maximum(ylo, self.bar.rest_height + y_b[todo])
            cx = rng.uniform(x0, x1, todo.size)
            cy = lo + (y1 - lo) * rng.uniform(0.0, 1.0, todo.size)
            ok = self.inside(cx, cy, y_b[todo])
            # the box cut at a one-sided bar, so accepted points are uniform on the free part
            px[todo[ok]], py[todo[ok]] = cx[ok], cy[ok]
            todo = todo[~ok]
        if todo.size:
            raise ParameterError("could not sample positions: is the table closed?")
        return px, py
