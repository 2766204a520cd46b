"""Stem-and-cap direct kernel: the generic kernel's contract, specialised to one shape.

Written on :mod:`slowfast.direct.toolkit`: the hooks are in
``slowfast_stadium/kernel_hooks.py``, a template bound with the table's walls and throat
function; this module holds the table record :class:`StemCapTable` and the shape checks
(:func:`stem_cap_table`, :func:`stem_cap_shape` per member) that the plugin's
:class:`~slowfast.direct.kernels.Kernel` names.

The shape: a half-disk *cap* of radius ``r`` above its diameter ``y = c_y``, below it a
*stem* of two straight walls from the diameter's ends, floored by a one-sided bar that
spans the stem. The diameter may carry a sliding gap (the mushroom's throat, open at
``|x - c_x| < w(y_b)``), else it is open (the stadium). Other segments must lie below
every height the bar can reach.

The particle is in one of two convex pieces, so each event tests only that piece's
boundary (the generic loop tests every wall and repairs corners after every event):

* in the cap, the arc (one square root) or the diameter;
* in the stem, the two walls (one division each), the bar
  (:func:`slowfast.direct.toolkit.first_root_b`) or the diameter.

Crossing the open diameter is not an event: the other piece's boundary is searched from
the same start, so one iteration still makes one boundary event. The piece is carried as
state (flipped when a path crosses), not read from the sign of ``y - c_y``, so round-off
cannot misplace a particle. Corners are repaired only where they exist (the diameter's
ends, the bar's ends on the walls), with :func:`slowfast.direct.toolkit.obstacles.relocate`.
The rest is the toolkit's; short runs make the generic kernel's events and agree to
round-off amplified by the dynamics (tests).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from slowfast.direct import toolkit as tk
from slowfast.errors import ParameterError

#: the hooks module (a template: bound with the table's module)
HOOKS = "slowfast_stadium.kernel_hooks"

#: The stem-and-cap table: spring ``k``, ``d = 2``, the bar's rest height
#: and span, the cap's centre ``(cx, cy)`` and radius ``r``, whether the diameter carries a
#: gap (centred at ``gc``), the indices ``w0``, ``w1`` of the stem's two walls, and the
#: :data:`~slowfast.direct.toolkit.FIELDS` (so that the hooks can also be bound to the
#: table at run time, as the checking builds do).
StemCapTable = namedtuple("StemCapTable", "k d rest cx cy r xmin xmax has_gap gc w0 w1 "
                          + tk.FIELDS)


def _near(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-12 * max(1.0, abs(a), abs(b))


def stem_cap_table(packed) -> StemCapTable:
    """The record for a packed stem-and-cap table (module docstring), or :class:`ParameterError`.

    The bar's reach is checked per member by :func:`stem_cap_shape`.
    """
    segs, arcs, bar, gap = packed.segs, packed.arcs, packed.bar, packed.gap
    why = None
    if packed.d != 2:
        why = "d != 2"
    elif bar.two_sided:
        why = "its bar is two-sided"
    elif arcs.shape[0] != 1:
        why = "it does not have exactly one arc"
    elif packed.disks.shape[0]:
        why = "it has disks"
    else:
        arc = arcs[0]
        cx, cy, r = float(arc["cx"]), float(arc["cy"]), float(arc["r"])
        walls = []
        for end in (cx + r, cx - r):
            found = [i for i, s in enumerate(segs) if (
                (_near(s["ax"], end) and _near(s["ay"], cy) and s["by"] < cy)
                or (_near(s["bx"], end) and _near(s["by"], cy) and s["ay"] < cy))]
            walls.append(found[0] if len(found) == 1 else -1)
        if min(walls) >= 0:
            xs = np.concatenate([segs["ax"][walls], segs["bx"][walls]])
        if not (_near(arc["a0x"], 1.0) and _near(arc["a0y"], 0.0) and _near(arc["a1x"], -1.0)
                and _near(arc["a1y"], 0.0) and not arc["big"]):
            why = "its arc is not the upper half of a circle"
        elif min(walls) < 0:
            why = "no wall starts at each end of the arc's diameter going down"
        elif not (bar.x_min <= xs.min() and bar.x_max >= xs.max()):
            why = "the bar does not span the stem"
        elif gap is not None and not (_near(gap.height, cy) and _near(gap.center, cx)
                                      and gap.extent >= r * (1 - 1e-12)):
            why = "its sliding gap is not on the arc's diameter"
        else:
            return StemCapTable(float(packed.k), 2,
                                float(bar.rest_height), cx, cy, r, float(bar.x_min),
                                float(bar.x_max), gap is not None,
                                float(gap.center) if gap is not None else 0.0,
                                int(walls[0]), int(walls[1]), *tk.fields(packed))
    raise ParameterError(f"the 'stem-cap' direct kernel needs a stem-and-cap table: {why}; "
                         "use kernel='generic'")


def stem_cap_shape(packed, tab: StemCapTable, reach: np.ndarray) -> np.ndarray:
    """Per member: the bar, reaching ``|y_b| <= reach``, stays below the cap's diameter and
    above the other walls (else the member runs with the generic kernel)."""
    others = [j for j in range(packed.segs.shape[0]) if j not in (tab.w0, tab.w1)]
    top_other = max((max(packed.segs["ay"][j], packed.segs["by"][j]) for j in others),
                    default=-np.inf)
    return (tab.rest + reach < tab.cy) & (tab.rest - reach > top_other)


__all__ = ["HOOKS", "StemCapTable", "stem_cap_shape", "stem_cap_table"]
