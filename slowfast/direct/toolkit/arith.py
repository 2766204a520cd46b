"""What the bar numerics and the obstacles share: ``fma``, the error-free products and
sums, the tolerances, the compile flavours.

A module of its own below :mod:`.numerics` and :mod:`.obstacles`, so that the bar's
sticking episodes can reflect at a segment and a segment can use the error-free
products without the two importing each other.
"""

from __future__ import annotations

import math

from llvmlite import ir
from numba.core import types
from numba.extending import intrinsic

from ...cache import jit

NEAR = 1e-13  # a second wall this close after an event is a corner: relocate repairs it
#: hits within this fraction of a segment's length (an arc's radius) beyond its ends count:
#: a path through the joint of two walls must not miss both by round-off
END = 1e-12
INF = math.inf

fast = jit(fastmath={"contract"}, error_model="numpy")
#: for the few helpers the event loop calls once per event: inlined in numba's IR, because
#: LLVM keeps large callees out of line and the call then passes the records through memory
inline = jit(fastmath={"contract"}, error_model="numpy", inline="always")
#: for error-free transformations: no contraction, so every product and sum rounds as written.
#: ``fastmath=False`` must be explicit: numba compiles a callee that leaves it unset with its
#: *caller's* flags, and the kernels' contraction would break the exact error terms
exact = jit(error_model="numpy", fastmath=False)


@intrinsic
def fma(typingctx, a, b, c):
    """``a b + c`` with one rounding (``llvm.fma``): the exact error of a product."""
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        f64 = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [f64], ir.FunctionType(f64, [f64] * 3))
        return builder.call(fn, args)

    return sig, codegen


@inline
def two_prod(a, b):
    """``(p, e)``: ``p = fl(a b)`` and its exact error ``a b - p`` (one ``fma``)."""
    p = a * b
    return p, fma(a, b, -p)


@inline
def two_sum(a, b):
    """``(s, e)``: ``s = fl(a + b)`` and its exact error ``a + b - s`` (Knuth's TwoSum).

    Only additions, so no flavour's contraction can change it: inlined, it is exact in a
    caller of any flavour but one that reassociates (none here does).
    """
    s = a + b
    t = s - a
    return s, (a - (s - t)) + (b - t)


__all__ = ["END", "INF", "NEAR", "exact", "fast", "fma", "inline", "two_prod", "two_sum"]
