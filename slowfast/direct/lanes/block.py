"""The lane block and the lane forms of the toolkit's numerics (branch-free, vectorisable).

A lanes kernel keeps ``K`` members' state in one ``float64`` array ``B`` laid out as
structure of arrays: field ``f`` of lane ``j`` is ``B[f * K + j]`` (``K`` and the field
numbers are compile-time constants, so every access has a constant offset and LLVM can
prove that the lanes' loads and stores never overlap). Flags and counters are stored
as ``float64`` too (exact up to 2**53), so one array holds everything.

The fields ``0 .. N_DRIVER - 1`` belong to the driver (:mod:`.loop`); a kernel's own
fields follow from ``N_DRIVER`` on.

The functions below compute exactly what their scalar counterparts in
:mod:`slowfast.direct.toolkit.numerics` compute (same operations in the same order),
but every branch is a select, so a loop over lanes that calls them (inlined) is
vectorised; cases the lane form does not cover are reported as ``out`` (the lane then
leaves for the scalar hooks for that event).
"""

from __future__ import annotations

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from ...cache import jit
from ..toolkit.numerics import (
    _C1,
    _C2,
    _C3,
    _C4,
    _S1,
    _S2,
    _S3,
    _S4,
    INF,
    TOL,
)

# ---------------------------------------------------------------------- driver fields
#: 1 where the step did the lane's event (else the scalar hooks do it)
F_OK = 0
#: 1 while the slot holds a member
F_LIVE = 1
#: next grid time ``t_grid[ig]`` (an event at or after it records samples: scalar)
F_TG = 2
#: events so far (the event limit is checked by the step: scalar at the limit)
F_NEV = 3
#: lowest particle height so far
F_MINY = 4
#: counters the step adds to (flushed into the member's tally when it leaves)
F_BAR, F_WALL, F_ARC, F_GAP, F_ITERS = 5, 6, 7, 8, 9
#: events done by the step (lane occupancy statistics)
F_LANE_EV = 10
#: largest round-off violation the step repaired (flushed into the tally's)
F_VIOL = 11
#: fields the driver owns; a kernel's fields start here
N_DRIVER = 12

_lane = jit(fastmath={"contract"}, error_model="numpy", inline="always")


@intrinsic
def fma(typingctx, a, b, c):
    """``a b + c`` with one rounding (``llvm.fma``; vectorised like any other operation).

    Where LLVM is free to contract (``fastmath={"contract"}``) it picks which product of
    ``x y + u v`` to fuse by the shape of the surrounding code, so a lane form and its
    scalar routine can round differently; an explicit ``fma`` fixes the choice.
    """
    sig = types.float64(types.float64, types.float64, types.float64)

    def codegen(context, builder, signature, args):
        f64 = ir.DoubleType()
        fn = builder.module.declare_intrinsic("llvm.fma", [f64], ir.FunctionType(f64, [f64] * 3))
        return builder.call(fn, args)

    return sig, codegen


#: vector width asked of LLVM for the lane steps (bits): see :func:`vector_width`
VECTOR_BITS = 512


@intrinsic
def vector_width(typingctx):
    """Ask LLVM to vectorise the calling function with :data:`VECTOR_BITS`-bit vectors.

    Sets the function attribute ``"prefer-vector-width"`` (what clang's
    ``-mprefer-vector-width`` sets) on the function being compiled, and only on it. On
    CPUs with AVX-512 LLVM's own choice is 256 bits (it avoids 512-bit instructions
    because of the clock reductions they caused on older Xeons); the lane steps are
    throughput-bound and measured faster with 512 (``benchmarks/bench_lanes.py
    --widths``). Where the CPU has no 512-bit vectors the attribute changes nothing.
    llvmlite only accepts the attributes it knows by name, so the string attribute is
    added to the set directly.
    """

    def codegen(context, builder, signature, args):
        attrs = builder.function.attributes
        set.add(attrs, f'"prefer-vector-width"="{VECTOR_BITS}"')
        return context.get_dummy_value()

    return types.none(), codegen


@_lane
def lane_rot(k, dt):
    """:func:`~slowfast.direct.toolkit.rot` for ``k dt^2 < 5e-3``: ``(c, s, out)``.

    One Horner chain of degree 4 whose two top coefficients are 0 where the scalar
    routine takes its degree-2 branch (``fma(x, 0, c) = c`` exactly, so the chain is
    then the degree-2 one, bit for bit); ``(1, dt)`` below ``1e-17``. ``out`` when
    ``k dt^2 >= 5e-3`` (or NaN), where the scalar routine takes a longer polynomial or
    libm.
    """
    x2 = k * dt * dt
    short = x2 < 1e-8
    c3 = 0.0 if short else _C3
    c4 = 0.0 if short else _C4
    s3 = 0.0 if short else _S3
    s4 = 0.0 if short else _S4
    c = 1.0 + x2 * (_C1 + x2 * (_C2 + x2 * (c3 + x2 * c4)))
    s = dt * (1.0 + x2 * (_S1 + x2 * (_S2 + x2 * (s3 + x2 * s4))))
    tiny = x2 < 1e-17
    return (1.0 if tiny else c), (dt if tiny else s), not (x2 < 5e-3)


@_lane
def lane_advance(Y, V, k, dt):
    """:func:`~slowfast.direct.toolkit.advance_bar` in lane form: ``(Y, V, out)``."""
    c, s, out = lane_rot(k, dt)
    # the scalar routine's code contracts this as fma(V, s, Y c); a free choice in the
    # lanes' code fuses the other product (checked bit for bit by the tests, with
    # :func:`slowfast.direct.lanes.loop.check_step`)
    Yn = fma(V, s, Y * c)
    Vn = V * c - k * Y * s
    # where the scalar rotation returns (1, dt) its products by 1 fold away: the same here
    tiny = k * dt * dt < 1e-17
    return (Y + V * dt) if tiny else Yn, (V - k * Y * dt) if tiny else Vn, out


@_lane
def root_start(Y, V, k, t0):
    """The bar at the search's start ``t0`` (as :func:`first_root_b` does): ``(Y, V, out)``."""
    Ya, Va, out = lane_advance(Y, V, k, t0)
    pos = t0 > 0.0
    return (Ya if pos else Y), (Va if pos else V), pos & out


@_lane
def root_iter(first, done, res, s, Ys, Vs, ia, it, out, alpha, beta, gamma, k, Mg, M3g, t1):
    """One iteration of :func:`~slowfast.direct.toolkit.first_root_b` for one lane.

    The search's state ``(done, res, s, Ys, Vs, ia, it, out)``: a lane that is ``done``
    (its root ``res``, inf for none, the bar at it in ``Ys, Vs``) or ``out`` is left as
    it is. ``first`` says that this is the search's first iteration (``ia = 0``: the
    reciprocal is a division); later iterations take the scalar routine's Newton update
    of the reciprocal, and a lane whose reciprocal needs a fresh division goes ``out``,
    as does one moving away from the bar (``f' >= 0``), one whose step needs the
    square-root form, and one whose bar step needs a long rotation. Every other case
    is the scalar routine's, with the same operations: the step is a proven lower bound
    of the distance to the first root.
    """
    act = not (done | out)
    f = alpha + beta * s + gamma * Ys
    fp = beta + gamma * Vs
    if f < 0.0:
        f = 0.0
    appr = fp < 0.0
    hit0 = appr & (f <= TOL)  # accepted at the top: the root is s
    a = -fp
    if first:
        ia_n = 1.0 / a
        newton = True
    else:
        r = a * ia
        ia_n = ia * (2.0 - r)
        newton = abs(1.0 - r) < 1e-4
    lin = f * ia_n
    Mq = M3g * (2.0 / 3.0) * lin + gamma * k * Ys
    if Mq > Mg:
        Mq = Mg
    elif Mq < 0.0:
        Mq = 0.0
    e = 0.5 * Mq * lin * ia_n
    zero = Mg == 0.0
    step = lin if zero else lin * (1.0 - e)
    accept = (f - a * step + 0.5 * Mg * step * step <= TOL) & (a > Mg * step)
    s_n = s + step
    stall = s_n == s
    past = s_n >= t1
    Yn, Vn, far = lane_advance(Ys, Vs, k, step)
    # a lane leaves when the scalar routine would take a branch the lane form lacks
    bad = (not appr) | ((not hit0) & ((not newton) | ((not zero) & (not e < 1e-4))
                                      | ((not stall) & (not past) & far)))
    out_n = out | (act & bad)
    go = act & (not bad)
    fin_hit0 = go & hit0
    fin_stall = go & (not hit0) & stall
    fin_past = go & (not hit0) & (not stall) & past
    moved = go & (not hit0) & (not stall) & (not past)
    fin_acc = moved & accept
    done_n = done | fin_hit0 | fin_stall | fin_past | fin_acc
    res_n = res
    if fin_hit0 | fin_stall:
        res_n = s
    if fin_past:
        res_n = INF
    if fin_acc:
        res_n = s_n
    s_o = s_n if moved else s
    Y_o = Yn if moved else Ys
    V_o = Vn if moved else Vs
    ia_o = ia_n if moved else ia
    it_o = it + 1.0 if act else it
    return done_n, res_n, s_o, Y_o, V_o, ia_o, it_o, out_n


@_lane
def lane_collide(vp, vb, c):
    """:func:`~slowfast.direct.toolkit.collide_c`."""
    u = vp - vb
    vb2 = vb + c * u
    return vb2 - u, vb2


@_lane
def lane_bar_hit(vy, V, Y, side, k, cm, stick_dt, frozen):
    """:func:`~slowfast.direct.toolkit.bar_hit` without the sticking branch.

    ``(vy, V, collided, sticks)``: a lane that ``sticks`` leaves (the scalar hooks start
    the episode).
    """
    collided = side * (vy - V) < 0.0
    vy2, V2 = lane_collide(vy, V, cm)
    vy_o = vy2 if collided else vy
    V_o = V2 if collided else V
    u = vy_o - V_o
    a_push = -side * k * Y
    sticks = (not frozen) & (a_push > 0.0) & (2.0 * side * u <= a_push * stick_dt)
    return vy_o, V_o, collided, sticks


__all__ = ["F_ARC", "F_BAR", "F_GAP", "F_ITERS", "F_LANE_EV", "F_LIVE", "F_MINY", "F_NEV",
           "F_OK", "F_TG", "F_VIOL", "F_WALL", "INF", "N_DRIVER", "VECTOR_BITS", "fma",
           "lane_advance", "lane_bar_hit", "lane_collide", "lane_rot", "root_iter", "root_start",
           "vector_width"]
