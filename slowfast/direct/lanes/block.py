"""The lane block and lane forms of the toolkit numerics that do not vectorise as written.

A lanes kernel keeps ``K`` members' state in one ``float64`` array ``B`` as a structure
of arrays: field ``f`` of lane ``j`` is ``B[f * K + j]``. ``K`` and the field numbers are
compile-time constants, so LLVM can prove the lanes' accesses never overlap; flags and
counters are ``float64`` too (exact up to 2**53). Fields ``0 .. N_DRIVER - 1`` are the
driver's (:mod:`.loop`), a kernel's own follow.

Lane steps call the toolkit's own functions where LLVM can turn their branches into
selects (wall times, reflections, the collision law), so they compute what the scalar
hooks compute. Two have lane forms here, repeating the toolkit's operations in order:

* the bar rotation, whose degree depends on the step and ends in libm
  (:func:`lane_rot_m1`, :func:`lane_advance`; ``out`` beyond the short branches);
* the conservative root search, a loop (:func:`root_start`, :func:`root_iter`: one
  iteration of every lane; :func:`root_search` runs :data:`ITERS`).

A lane whose event the lane form does not cover is reported ``out``; the driver does
that event with the scalar hooks. Which products LLVM fuses into FMAs depends on the
surrounding code, so lane forms and scalar hooks agree to an ulp or two, not always bit
for bit (:func:`slowfast.direct.lanes.checks.walk`). A change of
:func:`slowfast.direct.toolkit.rot_m1`, :func:`~slowfast.direct.toolkit.advance_bar` or
:func:`~slowfast.direct.toolkit.first_root_b` must be repeated here.
"""

from __future__ import annotations

import math

from llvmlite import ir
from numba import types
from numba.extending import intrinsic

from ...cache import jit
from ..toolkit import Member, Motion
from ..toolkit.numerics import (
    _C1,
    _C2,
    _C3,
    _C4,
    _C5,
    _C6,
    _C7,
    _S1,
    _S2,
    _S3,
    _S4,
    _S5,
    _S6,
    _S7,
    ANCHOR,
    INF,
    TOL,
    local_curvature,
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

#: root-search iterations a lane step runs (a fast particle's collision takes 2; a lane
#: whose search needs more leaves for the scalar hooks)
ITERS = 2


def _prefer_vectors(bits: int):
    """An intrinsic ``f()`` that asks LLVM to vectorise its caller with ``bits``-bit vectors.

    It sets ``"prefer-vector-width"`` (clang's ``-mprefer-vector-width``) on the calling
    function only. On AVX-512 CPUs LLVM's own choice is 256 bits; the throughput-bound lane
    steps run faster with 512 (``benchmarks/bench_lanes.py --widths``); without 512-bit
    vectors it changes nothing. llvmlite accepts only attributes it knows by name, hence
    the direct ``set.add``. The generated ``width`` module imports :data:`PREFER_256` or
    :data:`PREFER_512` as ``prefer_vectors``.
    """

    def prefer(typingctx):
        def codegen(context, builder, signature, args):
            set.add(builder.function.attributes, f'"prefer-vector-width"="{bits}"')
            return context.get_dummy_value()

        return types.none(), codegen

    prefer.__name__ = f"prefer_{bits}"
    return intrinsic(prefer)


@intrinsic
def no_inline(typingctx):
    """Mark the calling function ``noinline`` for LLVM.

    With ``fastmath={"contract"}`` LLVM picks the FMAs per compiled context, so hooks
    inlined into two callers can round differently. The driver's scalar service and the
    lane steps are ``noinline`` so each has one compiled body, whoever calls it (the
    driver, or the checks comparing the two bit for bit); both are large, so the call
    costs nothing measurable.
    """

    def codegen(context, builder, signature, args):
        builder.function.attributes.add("noinline")
        return context.get_dummy_value()

    return types.none(), codegen


@intrinsic
def cycles(typingctx):
    """The CPU's cycle counter (``llvm.readcyclecounter``: ``rdtsc`` on x86; 0 where a CPU
    has none). The driver times its two ways of running members with it."""

    def codegen(context, builder, signature, args):
        i64 = ir.IntType(64)
        fn = builder.module.declare_intrinsic("llvm.readcyclecounter", (), ir.FunctionType(
            i64, ()))
        return builder.call(fn, ())

    return types.int64(), codegen


#: the lane steps compiled with 256-bit vectors (LLVM's choice on AVX-512 CPUs)
PREFER_256 = _prefer_vectors(256)
#: the lane steps compiled with 512-bit vectors
PREFER_512 = _prefer_vectors(512)


@_lane
def lane_rot_m1(k, dt, long):
    """:func:`~slowfast.direct.toolkit.rot_m1` in lane form: ``(c - 1, s, out)``.

    One Horner chain whose top coefficients are 0 where the scalar routine takes a
    shorter branch (exactly that branch's result): degree 2 below ``k dt^2 = 1e-8``, 4
    below ``5e-3`` and, if ``long`` (a constant), 7 below ``0.09``; ``out`` beyond (or
    NaN), where the scalar routine takes libm. Without degree 7 the chain is 3 FMAs
    shorter, enough for a search's short steps.
    """
    x2 = k * dt * dt
    short = x2 < 1e-8
    mid = x2 < 5e-3
    c3 = 0.0 if short else _C3
    c4 = 0.0 if short else _C4
    s3 = 0.0 if short else _S3
    s4 = 0.0 if short else _S4
    if long:
        c5 = 0.0 if mid else _C5
        c6 = 0.0 if mid else _C6
        c7 = 0.0 if mid else _C7
        s5 = 0.0 if mid else _S5
        s6 = 0.0 if mid else _S6
        s7 = 0.0 if mid else _S7
        cm = x2 * (_C1 + x2 * (_C2 + x2 * (c3 + x2 * (c4 + x2 * (c5 + x2 * (c6 + x2 * c7))))))
        s = dt * (1.0 + x2 * (_S1 + x2 * (_S2 + x2 * (s3 + x2 * (s4 + x2 * (
            s5 + x2 * (s6 + x2 * s7)))))))
        return cm, s, not (x2 < 0.09)
    cm = x2 * (_C1 + x2 * (_C2 + x2 * (c3 + x2 * c4)))
    s = dt * (1.0 + x2 * (_S1 + x2 * (_S2 + x2 * (s3 + x2 * s4))))
    return cm, s, not mid


@_lane
def lane_advance(Y, V, k, dt, long):
    """:func:`~slowfast.direct.toolkit.advance_bar` in lane form: ``(Y, V, out)``; ``long``
    as for :func:`lane_rot_m1`."""
    cm, s, out = lane_rot_m1(k, dt, long)
    return Y + (Y * cm + V * s), V + (V * cm - k * Y * s), out


@_lane
def root_start(Y, V, k, t0):
    """The bar at the search's start ``t0`` (as :func:`first_root_b` does): ``(Y, V, out)``."""
    Ya, Va, out = lane_advance(Y, V, k, t0, False)
    pos = t0 > 0.0
    return (Ya if pos else Y), (Va if pos else V), pos & out


@_lane
def root_iter(first, done, res, s, Ys, Vs, Ya, Va, dYa, dVa, ds, ia, it, out, alpha, beta, gamma,
              k, Mg, M3g, t1):
    """One iteration of :func:`~slowfast.direct.toolkit.first_root_b` for one lane.

    The state ``(done, res, s, Ys, Vs, Ya, Va, dYa, dVa, ds, ia, it, out)`` is the scalar
    routine's (``Ya, Va`` the bar's anchor, ``dYa, dVa`` the increments and ``ds`` the time
    since it); a lane ``done`` (root ``res``, inf for none, the bar there ``Ys, Vs``) or
    ``out`` is left as it is. On the ``first`` iteration the reciprocal is a division,
    later ones take its Newton update. A lane goes ``out`` where the reciprocal needs a
    fresh division, it moves away from the bar (``f' >= 0``), a later step needs the
    square-root form (slow approach), or the bar step needs a long rotation. Otherwise
    the operations are the scalar routine's: each step a proven lower bound of the
    distance to the first root.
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
    Mq = local_curvature(lin, M3g, gamma * k * Ys, -0.0, Mg)
    e = 0.5 * Mq * lin * ia_n
    zero = Mg == 0.0
    if first:
        # the square-root form (a slow approach): first iterations only
        step_q = 2.0 * f / (a + math.sqrt(a * a + 2.0 * Mq * f))
        step = lin if zero else (lin * (1.0 - e) if e < 1e-4 else step_q)
        sqrt_ok = True
    else:
        step = lin if zero else lin * (1.0 - e)
        sqrt_ok = False
    accept = (f - a * step + 0.5 * Mg * step * step <= TOL) & (a > Mg * step)
    s_n = s + step
    stall = s_n == s
    past = s_n >= t1
    ds_n = ds + step
    # as the scalar routine: a short step after a longer one adds its increments, from
    # the bar where it is, to those since the anchor; any other from the anchor
    x2s = k * step * step
    cheap = (x2s < 1e-10) & (ds > 0.0)
    vd = Vs * step
    kyd = k * Ys * step
    dYc = dYa + (vd + x2s * (_C1 * Ys + _S1 * vd))
    dVc = dVa + (x2s * (_C1 * Vs - _S1 * kyd) - kyd)
    cm, sn, far = lane_rot_m1(k, ds_n, False)
    dYn = dYc if cheap else Ya * cm + Va * sn
    dVn = dVc if cheap else Va * cm - k * Ya * sn
    far = far & (not cheap)
    Yn = Ya + dYn
    Vn = Va + dVn
    # a lane leaves when the scalar routine would take a branch the lane form lacks
    bad = (not appr) | ((not hit0) & ((not newton) | ((not zero) & (not sqrt_ok) & (not e < 1e-4))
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
    anchor = moved & (k * ds_n * ds_n > ANCHOR)
    Ya_o = Yn if anchor else Ya
    Va_o = Vn if anchor else Va
    dYa_o = 0.0 if anchor else (dYn if moved else dYa)
    dVa_o = 0.0 if anchor else (dVn if moved else dVa)
    ds_o = 0.0 if anchor else (ds_n if moved else ds)
    return done_n, res_n, s_o, Y_o, V_o, Ya_o, Va_o, dYa_o, dVa_o, ds_o, ia_o, it_o, out_n


@_lane
def root_search(Y, V, k, t0, out0, alpha, beta, gamma, Mg, M3g, t1):
    """A lane's bar search from ``t0``: :func:`root_start`, then :data:`ITERS` iterations
    of :func:`root_iter`. ``out0`` sends the lane out before it starts.

    Returns ``(done, res, Ys, Vs, it, out)``: found (``res``, inf for none before ``t1``,
    the bar at it ``Ys, Vs``) if ``done``; ``it`` iterations; ``out`` where the scalar
    hooks must do the event.
    """
    Ys, Vs, out = root_start(Y, V, k, t0)
    out = out | out0
    done = False
    res = INF
    s = t0
    ia = 0.0
    it = 0.0
    Ya, Va, dYa, dVa, ds = Ys, Vs, 0.0, 0.0, 0.0
    done, res, s, Ys, Vs, Ya, Va, dYa, dVa, ds, ia, it, out = root_iter(
        True, done, res, s, Ys, Vs, Ya, Va, dYa, dVa, ds, ia, it, out, alpha, beta, gamma, k,
        Mg, M3g, t1)
    for _ in range(ITERS - 1):
        done, res, s, Ys, Vs, Ya, Va, dYa, dVa, ds, ia, it, out = root_iter(
            False, done, res, s, Ys, Vs, Ya, Va, dYa, dVa, ds, ia, it, out, alpha, beta, gamma,
            k, Mg, M3g, t1)
    return done, res, Ys, Vs, it, out


# ---------------------------------------------------------------------- lane state
# A lane hooks module keeps a member's Motion (but t_ref) in 9 consecutive fields from
# one field number, and its Member in 5 from another.
@_lane
def store_motion(P, B, f, K, j):
    """``P``'s ``t, Y, V, x, y, vx, vy, stuck, skip_bar`` into lane ``j``'s fields
    ``f .. f + 8`` (``t_ref`` is the kernel's to keep, or not)."""
    B[f * K + j] = P.t
    B[(f + 1) * K + j] = P.Y
    B[(f + 2) * K + j] = P.V
    B[(f + 3) * K + j] = P.x
    B[(f + 4) * K + j] = P.y
    B[(f + 5) * K + j] = P.vx
    B[(f + 6) * K + j] = P.vy
    B[(f + 7) * K + j] = 1.0 if P.stuck else 0.0
    B[(f + 8) * K + j] = 1.0 if P.skip_bar else 0.0


@_lane
def load_motion(B, f, K, j, t_ref):
    """The :class:`~slowfast.direct.toolkit.Motion` that :func:`store_motion` stored, with
    ``t_ref``."""
    return Motion(B[f * K + j], t_ref, B[(f + 1) * K + j], B[(f + 2) * K + j],
                  B[(f + 3) * K + j], B[(f + 4) * K + j], B[(f + 5) * K + j],
                  B[(f + 6) * K + j], B[(f + 7) * K + j] != 0.0, B[(f + 8) * K + j] != 0.0)


@_lane
def store_member(mem, B, f, K, j):
    """``mem`` (:class:`~slowfast.direct.toolkit.Member`) into lane ``j``'s fields
    ``f .. f + 4``."""
    B[f * K + j] = mem.E0
    B[(f + 1) * K + j] = mem.E2max
    B[(f + 2) * K + j] = mem.M2
    B[(f + 3) * K + j] = mem.M3
    B[(f + 4) * K + j] = mem.A


@_lane
def load_member(B, f, K, j):
    """The :class:`~slowfast.direct.toolkit.Member` that :func:`store_member` stored."""
    return Member(B[f * K + j], B[(f + 1) * K + j], B[(f + 2) * K + j], B[(f + 3) * K + j],
                  B[(f + 4) * K + j])


__all__ = ["F_ARC", "F_BAR", "F_GAP", "F_ITERS", "F_LANE_EV", "F_LIVE", "F_MINY", "F_NEV",
           "F_OK", "F_TG", "F_VIOL", "F_WALL", "INF", "N_DRIVER", "PREFER_256", "PREFER_512",
           "ITERS", "cycles", "lane_advance", "lane_rot_m1", "load_member", "load_motion",
           "no_inline", "root_iter", "root_search", "root_start", "store_member",
           "store_motion"]
