"""The slanted half-stadium as a direct-simulation table.

Half-disk cap of radius ``h`` above the diameter (table height 0); the stem's
side walls start at ``(+-h, 0)`` and lean inward (``tan_theta``) down to a closing
floor below the deepest bar position ``-l0 - sqrt(2E/k)``; the bar is the moving
stem floor at table height ``y_b - l0``, spanning ``[-h, h]`` (the side walls
confine the particle). Free area ``pi h^2/2 + 2 h l - l^2 tan_theta`` with
``l = l0 - y_b``, i.e. ``V(y)/(2 pi)``. The table asks for the ``"stem-cap"``
direct kernel (:mod:`slowfast_stadium.kernel`); ``kernel="generic"`` runs the
generic one.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from slowfast.direct.geometry import Arc, Bar, Segment, Table
from slowfast.errors import ParameterError

DEFAULTS = {"h": 1.0, "tan_theta": 0.17, "l0": 2.0, "k": 1.0, "E": 1.0}


def stadium_parts(p: Mapping[str, float]):
    """Segments, arc, bar and the area/perimeter functions shared with the mushroom."""
    h, tt, l0, k, E = (p[n] for n in ("h", "tan_theta", "l0", "k", "E"))
    for name in ("h", "l0", "k", "E"):
        if not p[name] > 0:
            raise ParameterError(f"stadium parameter {name} = {p[name]} must be > 0")
    if not 0 <= tt < 1:
        raise ParameterError(f"tan_theta = {tt} must lie in [0, 1)")
    ymax = math.sqrt(2.0 * E / k)
    if ymax >= l0:
        raise ParameterError(f"bar amplitude sqrt(2E/k) = {ymax} reaches the cap (l0 = {l0})")
    D = l0 + 1.02 * ymax + 0.01 * l0
    wb = h - D * tt
    if wb <= 0:
        raise ParameterError(f"stem closes (half-width {wb}) above the deepest floor {-D}")
    segs = (
        Segment(wb, -D, h, 0.0),  # right wall, upwards
        Segment(-h, 0.0, -wb, -D),  # left wall, downwards
        Segment(-wb, -D, wb, -D),  # closing floor, never reached (below the bar)
    )
    arc = Arc(0.0, 0.0, h, 0.0, math.pi)
    bar = Bar(-h, h, -l0, two_sided=False)
    sec = math.sqrt(1.0 + tt * tt)

    def area(y_b: float) -> float:
        ll = l0 - y_b
        return math.pi * h * h / 2 + 2 * h * ll - ll * ll * tt

    def perimeter(y_b: float) -> float:
        ll = l0 - y_b
        return math.pi * h + 2 * ll * sec + 2 * (h - ll * tt)

    return segs, (arc,), bar, area, perimeter, (-ymax * 1.02, ymax * 1.02)


def _params(params: Mapping[str, float], defaults: Mapping[str, float]) -> dict[str, float]:
    if unknown := set(params) - set(defaults):
        raise ParameterError(f"unknown parameters {sorted(unknown)}; known {sorted(defaults)}")
    return {**defaults, **{k: float(v) for k, v in params.items()}}


def build_table(params: Mapping[str, float]) -> Table:
    """Slanted stadium table; missing keys take the paper's values."""
    p = _params(params, DEFAULTS)
    segs, arcs, bar, area, perim, yr = stadium_parts(p)
    return Table(segments=segs, arcs=arcs, bar=bar, gaps=(), d=2, area_fn=area,
                 perimeter_fn=perim, y_range=yr, name="stadium", kernel="stem-cap", params=p)
