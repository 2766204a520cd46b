"""The Markov-switching model's kernel: state layouts, the member streams, ``build_kernel``.

One kernel template (:mod:`.kernel_template`) serves both regimes, with a *slow law* bound
into it as a module: :mod:`.slow_springy` (the bar ``(y, v)`` under the averaged force of
the description's ``U(y)``) or :mod:`.slow_prescribed` (``y = y(t)`` given, a member
carries ``ln E_p``). The template holds what every member does whatever moves ``y``; the
slow law holds the state it adds, what a sample records, how a member moves towards the
next stop and how a capture or release on the way is located.

Each member owns a splitmix64 stream (its 64-bit state is part of the member state), so
results do not depend on how members are spread over threads.
"""

from __future__ import annotations

from collections.abc import Callable
from types import ModuleType
from typing import NamedTuple

import numpy as np
from numba import types
from numba.core import cgutils
from numba.extending import intrinsic

from ..cache import jit

# Columns of the float state: the template's, then the slow law's. ENERGY is the fast
# energy variable (springy: E_p; prescribed: ln E_p); Y, V are the springy bar's.
LOGJ, HAZ, THETA, LABEL, OFFSET, ENERGY = range(6)
EP = ENERGY
Y, V = 6, 7
N_FLOAT = 8  # springy; the prescribed law stops at ENERGY
N_FLOAT_PRESCRIBED = 6
# columns of the int state
COMP, STAGE, CYCLE = range(3)
N_INT = 3
# Per-member counters: the template's, then the slow law's. N_ADVANCE counts the slow
# law's moves (springy: RK4 steps; prescribed: pieces of the path).
N_SPLIT, N_CAPTURE, N_RELEASE, N_EVENT_FAIL, N_ADVANCE = range(5)
N_STEP = N_ADVANCE
N_QUICK_RETURN, N_TURNING_RETURN = 5, 6
N_COUNT = 7  # springy
N_COUNT_PRESCRIBED = 5
# Per-member diagnostics (running maxima / first times; the template's, then the
# springy law's drifts). The first-capture and first-release times start at -1.
D_CAPTURE_MISMATCH, D_RELEASE_MISMATCH, D_FIRST_CAPTURE, D_FIRST_RELEASE = range(4)
D_JDRIFT, D_EDRIFT = 4, 5
N_DIAG = 6  # springy
N_DIAG_PRESCRIBED = 4

#: A slow law's functions that the template calls in its member loop are inlined there
#: at numba-IR level: left to LLVM they stay out of line, and each call then passes the
#: member's arrays (reference counts included) on every step.
contract = jit(inline="always")


def law_constants(meta: dict) -> tuple[float, float, np.ndarray]:
    """``(2/d, d/2, kinds)`` of a laws module's ``META``: what both slow laws read on
    every step, as module constants numba compiles in."""
    d = float(meta["d"])
    return 2.0 / d, 0.5 * d, np.array(meta["kinds"], dtype=np.int64)

@intrinsic
def borrowed(typingctx, tup):
    """``tup`` (a tuple of arrays and scalars) with each array replaced by a view that
    holds no reference (a null meminfo), for a caller that keeps the arrays alive.

    Why: an array reaching a function inlined into a loop is bound to a new name on
    every pass, and each binding costs an atomic reference count pair; a view without a
    meminfo costs none.
    """
    if not isinstance(tup, types.BaseTuple):
        return None

    def codegen(context, builder, sig, args):
        out = args[0]
        for k, ty in enumerate(sig.args[0].types):
            val = builder.extract_value(out, k)
            if isinstance(ty, types.Array):
                ary = context.make_array(ty)(context, builder, value=val)
                ary.meminfo = cgutils.get_null_value(ary.meminfo.type)
                out = builder.insert_value(out, ary._getvalue(), k)
            else:  # the result is a new reference: whatever is kept is counted
                context.nrt.incref(builder, ty, val)
        return out

    return tup(tup), codegen


_GOLDEN = np.uint64(0x9E3779B97F4A7C15)
_M1 = np.uint64(0xBF58476D1CE4E5B9)
_M2 = np.uint64(0x94D049BB133111EB)
_S30 = np.uint64(30)
_S27 = np.uint64(27)
_S31 = np.uint64(31)
_S11 = np.uint64(11)
_INV53 = 1.0 / 9007199254740992.0


@jit
def splitmix_next(s):
    """One splitmix64 step: ``(new_state, uniform in [0, 1))``."""
    s = np.uint64(s) + _GOLDEN
    z = s
    z = (z ^ (z >> _S30)) * _M1
    z = (z ^ (z >> _S27)) * _M2
    z = z ^ (z >> _S31)
    return s, float(z >> _S11) * _INV53


def build_kernel(laws, motion: str | None = None) -> Kernel:
    """:mod:`.kernel_template` bound to the laws module of ``laws`` and a slow law.

    ``motion`` (the name of a prescribed motion's generated module,
    :meth:`slowfast.driven.motion.PrescribedMotion.module`) selects the prescribed path;
    without it the slow law is the springy wall of the description's potential.

    Why templates: numba caches a function by its source file and cannot cache
    one that receives the law functions as arguments or closes over them, so the
    slow law is specialised to the laws (and motion) module, the kernel to the laws
    and that slow law (:func:`slowfast.cache.specialise`), and numba compiles the
    laws in and caches the result.
    """
    from ..cache import specialise

    stem = laws.system.name.replace("-", "_")
    law, kind, binds = (("springy", "model", {}) if motion is None
                        else ("prescribed", "driven", {"motion": motion}))
    slow = specialise(f"slowfast.model.slow_{law}", {"laws": laws.module.__name__, **binds},
                      stem=f"{law}_{stem}")
    mod = specialise("slowfast.model.kernel_template",
                     {"laws": laws.module.__name__, "slow": slow.__name__}, stem=f"{kind}_{stem}")
    return Kernel(mod.advance, mod.split, slow)


class Kernel(NamedTuple):
    """``advance``, the split draw, and the bound slow-law module (tests call its pieces)."""

    advance: Callable
    split: Callable
    law: ModuleType
