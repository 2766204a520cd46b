"""The Sinai-type springy billiard as a direct-simulation table.

Walls (counter-clockwise, the table on their left): the right wall up from below the
bar's deepest position to the ceiling, the ceiling, the left wall down, and a closing
floor that the bar always covers (below ``-l0 - sqrt(2E/k)``). The bar is the floor at
``y_b - l0``, spanning the box; the disk is a :class:`~slowfast.direct.Disk`. The table
asks for this plugin's ``"box-disk"`` kernel; ``kernel="generic"`` runs slowfast's
generic one, which handles disks too.
"""

from __future__ import annotations

import math
from collections.abc import Mapping

from slowfast.direct import Bar, Disk, Segment, Table
from slowfast.errors import ParameterError

DEFAULTS = {"a": 1.0, "top": 1.0, "l0": 1.0, "r": 0.5, "cy": 0.4, "k": 4.0, "E": 1.0}


def build_table(params: Mapping[str, float]) -> Table:
    """The table for resolved parameters; missing keys take the defaults."""
    if unknown := set(params) - set(DEFAULTS):
        raise ParameterError(f"unknown parameters {sorted(unknown)}; known {sorted(DEFAULTS)}")
    p = {**DEFAULTS, **{key: float(v) for key, v in params.items()}}
    a, top, l0, r, cy, k, E = (p[n] for n in ("a", "top", "l0", "r", "cy", "k", "E"))
    ymax = math.sqrt(2.0 * E / k)
    if cy - r <= ymax - l0:
        raise ParameterError(f"the bar reaches the disk: its highest position {ymax - l0:.4g} "
                             f"is not below the disk's bottom {cy - r:.4g}")
    depth = l0 + 1.02 * ymax + 0.01 * l0  # the closing floor, below the bar's reach
    segs = (
        Segment(a, -depth, a, top),  # right wall, upwards
        Segment(a, top, -a, top),  # ceiling
        Segment(-a, top, -a, -depth),  # left wall, downwards
        Segment(-a, -depth, a, -depth),  # closing floor, never reached (below the bar)
    )

    def area(y_b: float) -> float:
        return 2.0 * a * (top + l0 - y_b) - math.pi * r * r

    def perimeter(y_b: float) -> float:
        # side walls above the bar, ceiling, bar, disk
        return 2.0 * (top + l0 - y_b) + 2.0 * a + 2.0 * a + 2.0 * math.pi * r

    return Table(segments=segs, arcs=(), disks=(Disk(0.0, cy, r),),
                 bar=Bar(-a, a, -l0, two_sided=False), gaps=(), d=2, area_fn=area,
                 perimeter_fn=perimeter, y_range=(-1.02 * ymax, 1.02 * ymax), name="sinai",
                 kernel="box-disk", params=p)
