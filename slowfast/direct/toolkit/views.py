"""A table's walls as run-time data: what lets one compiled kernel run every table.

A kernel that reads the walls from its table record compiles once for every table (one
with compile-time constants, :func:`~slowfast.direct.toolkit.table_module`, once per
table): :func:`fields` gives the record's fields (each array's address and length,
:data:`FIELDS`), and :func:`segments`, :func:`arcs` and :func:`disks` turn them back into
arrays inside the hooks.

Addresses, not arrays: an array passing through inlined hooks is reference-counted at
every event; the arrays made here have no owner, so every incref folds away. Whoever
calls the kernel keeps the packed table alive for the run.
"""

from __future__ import annotations

import numba
import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic
from numba.np.arrayobj import populate_array

from ...cache import jit
from .records import ARC, DISK, SEGMENT

#: The fields a table record carries to read the table at run time (:func:`fields`):
#: address and length of the :data:`SEGMENT`, :data:`ARC` and :data:`DISK` arrays and
#: the address of the gap's parameters (``PackedTable.gap_args``, float64).
FIELDS = "seg_at nseg arc_at narc disk_at ndisk gap_at"

_hook = jit(inline="always")


def _view(dtype: np.dtype):
    # the type numba gives the constant binding's arrays (loaded from .npz: the dtype
    # no longer says "aligned struct"; frozen constants are read-only), so that the
    # numerics called with either binding's arrays compile once, not once per binding
    stored = np.lib.format.descr_to_dtype(np.lib.format.dtype_to_descr(dtype))
    rec = numba.from_dtype(stored)
    arrty = types.Array(rec, 1, "C", readonly=True, aligned=False)

    @intrinsic
    def view(typingctx, addr, n):
        sig = arrty(types.intp, types.intp)

        def codegen(context, builder, signature, args):
            a, length = args
            ary = context.make_array(arrty)(context, builder)
            data = builder.inttoptr(a, context.get_data_type(rec).as_pointer())
            itemsize = context.get_constant(types.intp, dtype.itemsize)
            populate_array(ary, data=data, shape=cgutils.pack_array(builder, [length]),
                           strides=cgutils.pack_array(builder, [itemsize]), itemsize=itemsize,
                           meminfo=None)
            return ary._getvalue()

        return sig, codegen

    return view


_segments = _view(SEGMENT)
_arcs = _view(ARC)
_disks = _view(DISK)
_floats = _view(np.dtype(np.float64))


@_hook
def segments(tab):
    """The :data:`SEGMENT` array of a record with the :data:`FIELDS`."""
    return _segments(tab.seg_at, tab.nseg)


@_hook
def arcs(tab):
    """The :data:`ARC` array of a record with the :data:`FIELDS`."""
    return _arcs(tab.arc_at, tab.narc)


@_hook
def disks(tab):
    """The :data:`DISK` array of a record with the :data:`FIELDS`."""
    return _disks(tab.disk_at, tab.ndisk)


@_hook
def gap_args(tab, n):
    """The first ``n`` parameters of the gap of a record with the :data:`FIELDS`."""
    return _floats(tab.gap_at, n)


def _address(a: np.ndarray, dtype: np.dtype) -> tuple[int, int]:
    if a.dtype != dtype or a.ndim != 1 or not a.flags.c_contiguous:
        raise ValueError(f"table array must be a C-contiguous 1-d array of {dtype}")
    return int(a.ctypes.data), int(a.shape[0])


def fields(packed) -> tuple[int, ...]:
    """The values of :data:`FIELDS` for the packed table ``packed`` (which must outlive
    the run: the record holds addresses into its arrays)."""
    return (*_address(packed.segs, SEGMENT), *_address(packed.arcs, ARC),
            *_address(packed.disks, DISK), _address(packed.gap_args, np.dtype(np.float64))[0])


__all__ = ["FIELDS", "arcs", "disks", "fields", "gap_args", "segments"]
