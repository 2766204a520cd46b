"""The generic kernel's table record and its Python entry point.

Every kernel turns a :class:`~slowfast.direct.geometry.PackedTable` into its own
table record, a named tuple of numbers whose fields its hooks read by name (the
loop itself reads ``k``, the spring, and ``d``, the number of dimensions that
exchange energy); the walls reach hooks through the bound ``table`` module.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from .driver import run_kernel, table_module, wall_module
from .views import FIELDS, fields

#: hooks module of the generic kernel
GENERIC = "slowfast.direct.toolkit.generic"

#: The generic kernel's table record: spring ``k``, ``d``, the bar's span ``[xmin, xmax]``
#: at rest height ``rest`` (``two``: two-sided), and the gap at height ``gh``, centred at
#: ``gc``, reaching ``gx`` (``has_gap`` False: no gap). The walls come from the bound
#: ``table`` module (:func:`~slowfast.direct.toolkit.table_module`).
GenericTable = namedtuple("GenericTable", "k d xmin xmax rest two has_gap gh gc gx " + FIELDS)


def generic_table(packed) -> GenericTable:
    """The generic kernel's record of ``packed`` (it runs every table)."""
    b, g = packed.bar, packed.gap
    return GenericTable(float(packed.k), int(packed.d),
                        float(b.x_min), float(b.x_max), float(b.rest_height), bool(b.two_sided),
                        g is not None, float(g.height) if g else 0.0,
                        float(g.center) if g else 0.0, float(g.extent) if g else 0.0,
                        *fields(packed))


def generic_kernel(packed, opt: tuple, state0: np.ndarray, t_grid: np.ndarray,
                   out: np.ndarray, tally: np.ndarray) -> None:
    """The generic kernel: every wall, arc and disk of any table after every event, with
    the table's own slow wall (harmonic, or any smooth potential)."""
    run_kernel(GENERIC, generic_table(packed), opt, state0, t_grid, out, tally,
               table_module(packed), name="generic", wall=wall_module(packed))


__all__ = ["GENERIC", "GenericTable", "generic_kernel", "generic_table"]
