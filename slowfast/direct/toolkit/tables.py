"""The generic kernel's table record (the kernel itself is
:data:`slowfast.direct.kernels.GENERIC`, run like every registered kernel).

Every kernel turns a :class:`~slowfast.direct.geometry.PackedTable` into its own
table record, a named tuple of numbers whose fields its hooks read by name (the
loop itself reads ``k``, the spring, and ``d``, the number of dimensions that
exchange energy); the walls reach hooks through the bound ``table`` module.
"""

from __future__ import annotations

from collections import namedtuple

from .views import FIELDS, fields

#: hooks module of the generic kernel
GENERIC = "slowfast.direct.toolkit.generic"

#: The generic kernel's table record: spring ``k``, ``d``, the bar's span ``[xmin, xmax]``
#: at rest height ``rest`` (``two``: two-sided), and the gap at height ``gh``, centred at
#: ``gc``, reaching ``gx`` (``has_gap`` False: no gap), its opening known to lie in
#: ``[w_lo, w_hi]`` over the bar's range (a crossing closer to the centre than ``w_lo``
#: passes, one beyond ``w_hi`` hits, without the bar's position; ``0, inf``: not known).
#: The walls come from the bound ``table`` module (:func:`~slowfast.direct.toolkit.table_module`).
GenericTable = namedtuple("GenericTable", "k d xmin xmax rest two has_gap gh gc gx w_lo w_hi "
                          + FIELDS)


def generic_table(packed, w_lo: float = 0.0, w_hi: float = float("inf")) -> GenericTable:
    """The generic kernel's record of ``packed`` (it runs every table, with any wall)."""
    b, g = packed.bar, packed.gap
    return GenericTable(float(packed.k), int(packed.d),
                        float(b.x_min), float(b.x_max), float(b.rest_height), bool(b.two_sided),
                        g is not None, float(g.height) if g else 0.0,
                        float(g.center) if g else 0.0, float(g.extent) if g else 0.0,
                        float(w_lo), float(w_hi), *fields(packed))


__all__ = ["GENERIC", "GenericTable", "generic_table"]
