"""The ``"box-disk"`` direct kernel: a box with a springy floor and one disk inside.

Written on slowfast's public kernel toolkit (:mod:`slowfast.direct.toolkit`) only. The
hooks (``setup``, ``next_event``, ``apply``, ``finish``) are in ``kernel_hooks.py``, a
template the toolkit binds with the table's walls; this module holds the table record
and the shape checks (:func:`box_disk_table`, :func:`box_disk_shape` per member) that
the plugin's :class:`~slowfast.direct.kernels.Kernel` names.

Why it beats the generic kernel:

* axis-parallel side walls and ceiling: one division per hitting time, and a reflection
  flips one velocity component exactly;
* one disk (:func:`slowfast.direct.toolkit.obstacles.disk.time`, one square root);
* the bar spans the box, so it is searched over the whole flight
  (:func:`slowfast.direct.toolkit.first_root_b`), only when the path comes within reach;
* corners only where the side walls meet the ceiling and the bar, so the corner repair
  (:func:`slowfast.direct.toolkit.obstacles.relocate`) runs only there.

The rest (collision law, sticking, samples, counters, energy) is the toolkit's, so the
kernel makes the generic one's events from the same states (this plugin's tests).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from slowfast.direct import toolkit as tk
from slowfast.errors import ParameterError

#: the hooks module (a template, bound with the table's module)
HOOKS = "slowfast_sinai.kernel_hooks"

#: The table record: spring ``k``, ``d = 2``, the bar's rest height, the side walls
#: ``xl < xr``, the ceiling ``top``, the disk (centre ``(cx, cy)``, radius ``r``) and the
#: toolkit's :data:`~slowfast.direct.toolkit.FIELDS` (the hooks read the walls through
#: ``table.segments(tab)`` etc., so they can be bound to the table at run time too).
BoxDiskTable = namedtuple("BoxDiskTable", "k d rest xl xr top cx cy r " + tk.FIELDS)


def box_disk_table(packed) -> BoxDiskTable:
    """The kernel's record of a packed box-with-disk table, or :class:`ParameterError`
    naming what does not fit.

    The shape: ``d = 2``; a one-sided bar (the floor) spanning exactly between a left
    and a right vertical wall; a horizontal ceiling between them; one disk; no arcs or
    gaps. Other walls (a closing floor) must lie below the bar's reach, which
    :func:`box_disk_shape` checks per member.
    """
    segs, bar = packed.segs, packed.bar
    why = None
    if packed.d != 2:
        why = "d != 2"
    elif bar.two_sided:
        why = "its bar is two-sided"
    elif packed.arcs.shape[0] or packed.gap is not None:
        why = "it has arcs or a sliding gap"
    elif packed.disks.shape[0] != 1:
        why = "it does not have exactly one disk"
    else:
        xl, xr = bar.x_min, bar.x_max

        def find(test) -> int:
            hits = [i for i, s in enumerate(segs) if test(s)]
            return hits[0] if len(hits) == 1 else -1

        left = find(lambda s: s["ax"] == s["bx"] == xl and s["ay"] > s["by"])
        right = find(lambda s: s["ax"] == s["bx"] == xr and s["ay"] < s["by"])
        ceiling = find(lambda s: s["ay"] == s["by"] and s["ax"] == xr and s["bx"] == xl)
        if min(left, right) < 0:
            why = "the bar does not span exactly between a left and a right vertical wall"
        elif ceiling < 0:
            why = "no horizontal ceiling joins the side walls"
        else:
            top = float(segs["ay"][ceiling])
            if not (segs["by"][right] == top and segs["ay"][left] == top):
                why = "the side walls do not end at the ceiling"
            elif not (min(segs["ay"][right], segs["by"][left]) < bar.rest_height):
                why = "the side walls do not reach below the bar"
            else:
                d = packed.disks[0]
                return BoxDiskTable(float(packed.k), 2,
                                    float(bar.rest_height), float(xl), float(xr), top,
                                    float(d["cx"]), float(d["cy"]), float(d["r"]),
                                    *tk.fields(packed))
    raise ParameterError(f"the 'box-disk' direct kernel needs a box with a springy floor and "
                         f"one disk: {why}; use kernel='generic'")


def box_disk_shape(packed, tab: BoxDiskTable, reach: np.ndarray) -> np.ndarray:
    """Per member: the bar, reaching ``|y_b| <= reach``, stays below the disk and above the
    closing floor (else the member runs with the generic kernel)."""
    walls = {i for i, s in enumerate(packed.segs)
             if s["ax"] == s["bx"] or (s["ay"] == s["by"] == tab.top)}
    floor = max((max(s["ay"], s["by"]) for i, s in enumerate(packed.segs) if i not in walls),
                default=-np.inf)
    return (tab.rest + reach < tab.cy - tab.r) & (tab.rest - reach > floor)


__all__ = ["HOOKS", "BoxDiskTable", "box_disk_shape", "box_disk_table"]
