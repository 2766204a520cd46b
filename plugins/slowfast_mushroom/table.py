"""The slanted mushroom as a direct-simulation table.

The stadium of :mod:`slowfast_stadium.table` plus a thin wall along the cap's
diameter (table height 0) that leaves the throat ``|x| < w(y_b)`` open. The wall
slides along itself: a hit reflects ``v_y`` and exchanges no energy. ``w`` is
compiled from the sympy expression :data:`slowfast_mushroom.throat.half_width`.
Like the stadium, the table asks for the ``"stem-cap"`` direct kernel.
"""

from __future__ import annotations

from collections.abc import Mapping
from functools import lru_cache

from slowfast_stadium.table import DEFAULTS as STADIUM_DEFAULTS
from slowfast_stadium.table import _params, stadium_parts

from slowfast.direct.geometry import SlidingGap, Table
from slowfast.spec.symbols import y
from slowfast.symbolic.codegen import njit

from .throat import a_left, a_right, h, half_width, w_min, y_f

DEFAULTS = {**STADIUM_DEFAULTS, "y_f": -0.2436, "w_min": 0.7, "a_left": 0.6, "a_right": 6.0}


#: the throat's parameters, passed to its function after ``y``
THROAT_ARGS = ("h", "y_f", "w_min", "a_left", "a_right")


@lru_cache(maxsize=1)
def _throat():
    # one function for every parameter set: kernels that read the table at run time
    # (the generic one) then compile once for all mushrooms
    return njit(half_width, (y, h, y_f, w_min, a_left, a_right))


def build_table(params: Mapping[str, float]) -> Table:
    """Slanted mushroom table; missing keys take the paper's values."""
    p = _params(params, DEFAULTS)
    segs, arcs, bar, area, perim, yr = stadium_parts(p)
    gap = SlidingGap(0.0, 0.0, p["h"], _throat(), tuple(p[n] for n in THROAT_ARGS))

    def perimeter(y_b: float) -> float:
        # the throat wall: two pieces of length h - w, both sides count
        return perim(y_b) + 4.0 * (gap.extent - min(gap.extent, gap.width(y_b)))

    return Table(segments=segs, arcs=arcs, bar=bar, gaps=(gap,),
                 d=2, area_fn=area, perimeter_fn=perimeter, y_range=yr,
                 name="mushroom", kernel="stem-cap", params=p)
