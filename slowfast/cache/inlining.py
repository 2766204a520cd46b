"""Numba's ``inline="always"`` without its two redundant copies of the callee's IR.

Numba inlines a call (``InlineWorker.inline_function``) by building the callee's IR
afresh for that call site and handing it to ``inline_ir``, which deep-copies it to
mutate the copy, then deep-copies the copy to return an unmutated IR this caller drops.
Each block copy drags the function's whole scope along, so one copy costs about
blocks x variables (numba issues 8989 and 9204).

A freshly built IR has no other owner, so :func:`patched` lets ``inline_function`` hand
it over uncopied; the resulting IR is the same (``tests/cache/test_inlining.py`` checks
the LLVM IR). Applied only to the numba versions it was checked on (:data:`CHECKED`),
and off with ``SLOWFAST_NUMBA_INLINE_COPIES=1``.
"""

from __future__ import annotations

import copy
import os

import numba
from numba.core import inline_closurecall as icc

#: numba versions whose ``InlineWorker`` has the structure this relies on
CHECKED = ("0.59", "0.60", "0.61", "0.62", "0.63", "0.64", "0.65", "0.66", "0.67", "0.68")


class _NoCopy:
    """Stands in for the module ``copy`` inside ``inline_ir``, whose only use of it is
    the two block copies."""

    @staticmethod
    def deepcopy(x, memo=None):
        return x

    copy = staticmethod(copy.copy)


_ORIGINAL = icc.InlineWorker.inline_function


def _inline_function(self, caller_ir, block, i, function, arg_typs=None):
    callee_ir = self.run_untyped_passes(function)  # built for this call site alone
    freevars = function.__code__.co_freevars
    saved, icc.copy = icc.copy, _NoCopy  # under numba's global compiler lock
    try:
        return self.inline_ir(caller_ir, block, i, callee_ir, freevars, arg_typs=arg_typs)
    finally:
        icc.copy = saved


def applicable() -> bool:
    """Whether this numba is one the patch was checked on (and it is not switched off)."""
    if os.environ.get("SLOWFAST_NUMBA_INLINE_COPIES", "0") == "1":
        return False
    return (".".join(numba.__version__.split(".")[:2]) in CHECKED and icc.copy is copy
            and _ORIGINAL.__code__.co_names
            == ("run_untyped_passes", "__code__", "co_freevars", "inline_ir"))


def patched() -> bool:
    """Install the uncopied inlining once, where :func:`applicable`; True if installed."""
    if icc.InlineWorker.inline_function is _inline_function:
        return True
    if not applicable():
        return False
    icc.InlineWorker.inline_function = _inline_function
    return True
