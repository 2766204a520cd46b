"""Compiled numerics every direct kernel shares: bar motion, root search, collisions, sticking.

The fixed walls (segments, arcs, disks) are :mod:`.obstacles`. All functions are jitted
and take plain scalars, :mod:`.records` named tuples and structured arrays, so a kernel
calls them as globals and numba inlines them. The contracts a kernel keeps:
``docs/toolkit.md``.

Contracts
---------
* Every collision-time routine returns the first strictly positive time or ``inf``;
  only :func:`.obstacles.relocate` repairs floating-point drift, at corners (a second
  wall within ``1e-13``). The exception: the bar routine returns ``0`` when the particle
  already touches the bar and moves into it (the kernel then collides at once).
* The bar ``y_b'' = -k y_b`` is advanced exactly (:func:`rot`), as increments
  ``Y + (Y (c - 1) + V s)`` so that short steps take no biased rounding of ``c`` near 1
  (:func:`advance_bar`). Its motion enters only through :func:`advance_bar`,
  :func:`bar_bounds` and :func:`first_root_b`.
* :func:`first_root_b` finds the FIRST root of ``f(t) = alpha + beta t + gamma y_b(t)``
  (``f >= 0`` now) by conservative advancement: with ``M >= |f''|``, ``f(s + t) >= f(s) +
  f'(s) t - M t^2/2``, and stepping to that quadratic's first positive root can never
  jump over a root: no collision is missed, slow particles, grazing hits and corners
  alike, with no fixed time step. Kernels take the bounds once per member from the total
  energy (``v_b^2 + k y_b^2 <= 2 E``, :func:`member_start`); :func:`first_root` from the
  bar's own energy.
* The collision law is an impulse on ``u = v_p - v_b`` (:func:`collide`): ``u -> -u`` to
  one unbiased rounding, so the energy takes only unbiased round-off per collision.
  Fixed-wall reflections round ``2 (v.n)/(n.n)`` once from its exact value
  (:func:`.obstacles.segment.reflect`), so ``|v|`` is not biased either.

Sticking (chattering)
---------------------
A particle on a bar that accelerates into it, whose next bounce would come within
``STICK_DT`` bar periods, would make unboundedly many collisions in finite time.
:func:`bar_hit` then starts a *sticking episode*: particle and bar move as one body of
mass ``1 + m`` (``omega^2 = k/(1+m)``), the vertical energy ``v_b^2/2 + m v_p^2/2`` kept
exactly. It ends when the contact force vanishes (``y_b`` crosses 0,
:func:`separation_time`; no bar search is needed until another event), when the particle
leaves the bar horizontally, or at a fixed wall that changes ``v_y``
(:func:`sticking_event`, :func:`sticking_end`). Segments are found by the same root
finder; arcs, disks and gaps must be out of the bar's reach
(:class:`~slowfast.direct.geometry.Table` checks disks).
"""

from __future__ import annotations

import math

import numpy as np
from numba.core import types
from numba.extending import intrinsic

from .arith import END, INF, NEAR, exact, fast, inline, two_prod, two_sum
from .obstacles import segment
from .records import EV_EXIT, EV_SEG, EV_SEP, Member, Motion, Run

TOL = 1e-12  # accept a bar root when the gap is below this (table lengths are O(1))
STICK_DT = 1e-9  # sticking when the next bounce would come within this many bar periods
MAX_ITER = 10_000
_jit = fast
_inline = inline
_exact = exact


@intrinsic
def _noinline(typingctx):
    """Mark the calling function ``noinline`` for LLVM (a cold path out of the hot code)."""

    def codegen(context, builder, signature, args):
        builder.function.attributes.add("noinline")
        return context.get_dummy_value()

    return types.none(), codegen


# ---------------------------------------------------------------------- set-up
@_jit
def run_constants(opt, k):
    """:class:`~.records.Run` from :class:`~.records.Options` ``opt`` and the spring ``k``.

    ``cm = 2 m/(1 + m)`` is 0 with the bar frozen (no spring then); ``ks = k/(1 + m)``
    is the stiffness of particle and bar as one body; ``stick_dt`` the sticking time scale.
    """
    m = opt.m
    frozen = opt.frozen
    m_law = 0.0 if frozen else m
    cm = 2.0 * m_law / (1.0 + m_law)
    if frozen:
        k = 0.0
    ks = k / (1.0 + m)
    stick_dt = STICK_DT * 2.0 * math.pi / math.sqrt(k) if k > 0.0 else 0.0
    return Run(m, frozen, opt.max_events, cm, k, ks, stick_dt)


@_jit
def member_start(i, state0, run, d):
    """Member ``i``'s :class:`~.records.Motion` at ``t = 0`` and its :class:`~.records.Member`.

    ``state0[i] = (y_b, v_b, x, y, v_x, v_y)``; the bar is at rest if frozen. The bounds
    of ``|y_b''|``, ``|y_b'''|`` and the reach ``A >= |y_b|`` come from ``2 E`` (+1e-9).
    """
    k = run.k
    Y = state0[i, 0]
    V = 0.0 if run.frozen else state0[i, 1]
    vx = state0[i, 4]
    vy = state0[i, 5]
    E0, _ = energy(Y, V, vx, vy, k, run.m, d)
    E2max = 2.0 * E0 * (1.0 + 1e-9)
    M2, M3 = bar_bounds(k, E2max)
    A = math.sqrt(E2max / k) * (1.0 + 1e-12) if k > 0.0 else abs(Y)
    P = Motion(0.0, 0.0, Y, V, state0[i, 2], state0[i, 3], vx, vy, False, False)
    return P, Member(E0, E2max, M2, M3, A)


# Taylor coefficients of cos(w t) and sin(w t)/(w t) in x2 = k t^2 (Horner form, no divisions)
_C1, _C2, _C3, _C4 = -1.0 / 2.0, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40320.0
_C5, _C6, _C7 = -1.0 / 3628800.0, 1.0 / 479001600.0, -1.0 / 87178291200.0
_S1, _S2, _S3, _S4 = -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362880.0
_S5, _S6, _S7 = -1.0 / 39916800.0, 1.0 / 6227020800.0, -1.0 / 1307674368000.0


# ---------------------------------------------------------------------- the bar
@_jit
def rot(k, dt):
    """``(cos(omega dt), sin(omega dt)/omega)`` for ``omega = sqrt(k)``, exact to round-off.

    Taylor polynomials in ``x2 = k dt^2`` whose degree follows ``x2`` (the first omitted
    term below ``1e-19`` relative), libm beyond ``x2 = 0.09``: most calls are short steps.
    """
    x2 = k * dt * dt
    if x2 < 1e-8:
        if x2 < 1e-17:
            return 1.0, dt  # the omitted x2/2 is below half an ulp of 1
        return 1.0 + x2 * (_C1 + x2 * _C2), dt * (1.0 + x2 * (_S1 + x2 * _S2))
    if x2 < 5e-3:
        c = 1.0 + x2 * (_C1 + x2 * (_C2 + x2 * (_C3 + x2 * _C4)))
        s = dt * (1.0 + x2 * (_S1 + x2 * (_S2 + x2 * (_S3 + x2 * _S4))))
        return c, s
    if x2 < 0.09:
        c = 1.0 + x2 * (_C1 + x2 * (_C2 + x2 * (_C3 + x2 * (_C4 + x2 * (
            _C5 + x2 * (_C6 + x2 * _C7))))))
        s = dt * (1.0 + x2 * (_S1 + x2 * (_S2 + x2 * (_S3 + x2 * (_S4 + x2 * (
            _S5 + x2 * (_S6 + x2 * _S7)))))))
        return c, s
    w = math.sqrt(k)
    return math.cos(w * dt), math.sin(w * dt) / w


@_jit
def rot_m1(k, dt):
    """``(cos(omega dt) - 1, sin(omega dt)/omega)``: :func:`rot` with the cosine's 1 taken out.

    ``c - 1`` keeps its relative accuracy however short the step (``cos`` itself is
    quantised to the doubles near 1, an error as large as ``1 - c`` for tiny steps).
    """
    x2 = k * dt * dt
    if x2 < 1e-8:
        return x2 * (_C1 + x2 * _C2), dt * (1.0 + x2 * (_S1 + x2 * _S2))
    if x2 < 5e-3:
        cm = x2 * (_C1 + x2 * (_C2 + x2 * (_C3 + x2 * _C4)))
        s = dt * (1.0 + x2 * (_S1 + x2 * (_S2 + x2 * (_S3 + x2 * _S4))))
        return cm, s
    if x2 < 0.09:
        cm = x2 * (_C1 + x2 * (_C2 + x2 * (_C3 + x2 * (_C4 + x2 * (
            _C5 + x2 * (_C6 + x2 * _C7))))))
        s = dt * (1.0 + x2 * (_S1 + x2 * (_S2 + x2 * (_S3 + x2 * (_S4 + x2 * (
            _S5 + x2 * (_S6 + x2 * _S7)))))))
        return cm, s
    w = math.sqrt(k)
    return math.cos(w * dt) - 1.0, math.sin(w * dt) / w


@_exact
def rot_defect(cm, s, k):
    """``(1 + cm)^2 + k s^2 - 1`` to ~1e-32: how far the rounded rotation is from
    conserving the bar's energy (error-free products and sums; no contraction)."""
    a = 2.0 * cm
    b, eb = two_prod(cm, cm)
    ks, eks = two_prod(k, s)
    c, ec = two_prod(ks, s)
    s1, e1 = two_sum(a, b)
    s2, e2 = two_sum(s1, c)
    return s2 + (((e1 + e2) + (eb + ec)) + eks * s)


@_inline
def advance_bar(Y, V, k, dt):
    """Exact harmonic motion ``Y'' = -k Y`` over ``dt``, as increments of ``(Y, V)``.

    ``Y + (Y (c - 1) + V s)``, not ``Y c + V s``: ``c`` rounded near 1 carries an error
    that is a fixed function of ``dt`` and scales the bar's energy the same way at every
    step of that length; with ``c - 1`` (:func:`rot_m1`) the only roundings are the two
    final, unbiased sums. Long steps (``k dt^2 >= 5e-3``), whose rounded ``(c, s)`` also
    bias the energy for a repeated ``dt``, go out of line to :func:`advance_far`, which
    takes that defect out. Inlined into every caller (short steps are most calls).
    """
    x2 = k * dt * dt
    if x2 < 5e-3:
        dY, dV = advance_inc(Y, V, k, dt, x2)
        return Y + dY, V + dV
    return advance_far(Y, V, k, dt)


@_inline
def series_at(a, n, tau):
    """``(y, y')`` of the Taylor series ``a[0..n]`` at ``tau`` (Horner)."""
    y = a[n]
    v = n * a[n]
    for j in range(n - 1, 0, -1):
        y = y * tau + a[j]
        v = v * tau + j * a[j]
    return y * tau + a[0], v


@_inline
def to_event(P, dt, at_bar, Yb, Vb, rest, ks):
    """The :class:`~.records.Motion` ``P`` moved on by ``dt`` to its event on the harmonic
    bar: the particle flies straight, or rides the bar (spring ``ks``) while stuck; at a
    bar collision (``at_bar``) the bar is the root search's ``(Yb, Vb)``, else it stays
    at ``t_ref``."""
    t, t_ref, Y, V, x, yp, vx, vy, stuck, skip_bar = P
    t += dt
    x += vx * dt
    if stuck:
        Y, V = advance_bar(Y, V, ks, t - t_ref)
        return Motion(t, t, Y, V, x, rest + Y, vx, V, stuck, skip_bar)
    if at_bar:
        return Motion(t, t, Yb, Vb, x, yp + vy * dt, vx, vy, stuck, skip_bar)
    return Motion(t, t_ref, Y, V, x, yp + vy * dt, vx, vy, stuck, skip_bar)


@_inline
def advance_inc(Y, V, k, dt, x2):
    """:func:`advance_bar`'s increments ``(dY, dV)`` for a short step (``x2 = k dt^2 <
    5e-3``), not yet added: the root search accumulates them from its anchor."""
    if x2 < 1e-10:
        # the same increments to ~1e-20, with the polynomial off the critical path
        vd = V * dt
        kyd = k * Y * dt
        return vd + x2 * (_C1 * Y + _S1 * vd), x2 * (_C1 * V - _S1 * kyd) - kyd
    if x2 < 1e-8:
        cm = x2 * (_C1 + x2 * _C2)
        s = dt * (1.0 + x2 * (_S1 + x2 * _S2))
    else:
        cm = x2 * (_C1 + x2 * (_C2 + x2 * (_C3 + x2 * _C4)))
        s = dt * (1.0 + x2 * (_S1 + x2 * (_S2 + x2 * (_S3 + x2 * _S4))))
    return Y * cm + V * s, V * cm - k * Y * s


@_jit
def advance_far(Y, V, k, dt):
    """:func:`advance_bar`'s long steps (``k dt^2 >= 5e-3``), never inlined."""
    _noinline()
    cm, s = rot_m1(k, dt)
    return advance_long(Y, V, k, cm, s)


@_exact
def advance_long(Y, V, k, cm, s):
    """``(Y + Y cm + V s, V + V cm - k Y s)`` to twice the precision, scaled by ``1 -
    defect/2`` (:func:`rot_defect`) and rounded once: the rotation's rounding does not
    scale the bar's energy."""
    h = -0.5 * rot_defect(cm, s, k)
    a, ea = two_prod(Y, cm)
    b, eb = two_prod(V, s)
    u, eu = two_sum(a, b)
    y, ey = two_sum(Y, u)
    Yn = y + (((ea + eb) + (eu + ey)) + h * y)
    kY, ekY = two_prod(k, Y)
    c, ec = two_prod(V, cm)
    d, ed = two_prod(kY, s)
    ed += ekY * s
    w, ew = two_sum(c, -d)
    v, ev = two_sum(V, w)
    Vn = v + (((ec - ed) + (ew + ev)) + h * v)
    return Yn, Vn


@_jit
def collide(vp, vb, m):
    """The particle-bar collision law; returns ``(v_p', v_b')``.

    An impulse on ``u = v_p - v_b``: ``v_b' = v_b + 2 m u/(1+m)``, ``v_p' = v_b' - u``, so
    ``u' = -u`` to one unbiased rounding (the textbook form scales ``|u|`` by ``(1+m)
    fl(1/(1+m))`` at every collision: an energy trend).
    """
    return collide_c(vp, vb, 2.0 * m / (1.0 + m))


@_jit
def collide_c(vp, vb, c):
    """:func:`collide` with the constant ``c = 2 m/(1+m)`` computed once per member."""
    u = vp - vb
    vb2 = vb + c * u
    return vb2 - u, vb2


#: the root search's bar anchor moves on once ``k ds^2`` exceeds this (:func:`first_root_inline`)
ANCHOR = 1e-3

#: an impulse below this fraction of ``|v_b|`` is rounded without bias (:func:`impulse`)
DITHER = 1e-9


@_exact
def impulse(V, d, salt):
    """``V + d`` rounded to a neighbouring double *without bias*, for ``|d| << |V|``.

    A chattering particle kicks the bar by nearly the same few ulps at every bounce, which
    round-to-nearest rounds the same way every time (an energy trend). Here the exact
    error ``e`` of ``fl(V + d)`` picks a neighbour with probability ``|e|/ulp``, drawn from
    the low bits of ``salt`` (the bar's position): deterministic, errors average to zero.
    """
    s, e = two_sum(V, d)
    if e != 0.0:
        _, ex = math.frexp(s)
        ulp = math.ldexp(1.0, ex - 53)
        r = (abs(salt) * 1099511627776.0) % 1.0  # bits 2^-40 .. of salt
        if r * ulp < abs(e):
            s += math.copysign(ulp, e)
    return s


@_jit
def bar_hit(vy, V, Y, side, k, m, cm, stick_dt, frozen):
    """The particle meets the bar: collide if approaching, then test for sticking.

    Returns ``(vy, V, collided, stuck)``; sticking: module docstring. An impulse below
    ``DITHER`` of ``|V|`` is rounded without bias (:func:`impulse`).
    """
    return bar_hit_force(vy, V, Y, side, k * Y, m, cm, stick_dt, frozen)


@_inline
def bar_hit_force(vy, V, Y, side, force, m, cm, stick_dt, frozen):
    """:func:`bar_hit` on any slow wall: ``force = kk U'(Y)``, the bar's restoring force
    per unit mass (``-y_b''``), for the sticking test (:func:`stick_test`)."""
    collided = False
    if side * (vy - V) < 0.0:
        collided = True
        u = vy - V
        d = cm * u
        V = impulse(V, d, Y) if abs(d) < DITHER * abs(V) else V + d
        vy = V - u
    return stick_test(vy, V, side, force, m, stick_dt, frozen, collided)


@_jit
def bar_hit_rounded(vy, V, Y, side, k, m, cm, stick_dt, frozen):
    """:func:`bar_hit` with every impulse rounded to nearest, for vectorised lane steps
    (which leave impulses below ``DITHER`` of ``|V|`` to the scalar hooks)."""
    collided = False
    if side * (vy - V) < 0.0:
        collided = True
        vy, V = collide_c(vy, V, cm)
    return stick_test(vy, V, side, k * Y, m, stick_dt, frozen, collided)


@_jit
def stick_test(vy, V, side, force, m, stick_dt, frozen, collided):
    """:func:`bar_hit`'s sticking test, ``force = kk U'(y_b)``: ``(vy, V, collided, stuck)``."""
    u = vy - V
    # the bar's push into the particle (side = +-1: exact)
    a_push = -side * force
    if (not frozen) and a_push > 0.0 and 2.0 * side * u <= a_push * stick_dt:
        ev_vert = 0.5 * V * V + 0.5 * m * vy * vy
        vc = (V + m * vy) / (1.0 + m)
        vc = math.copysign(math.sqrt(2.0 * ev_vert / (1.0 + m)), vc)
        return vc, vc, collided, True
    return vy, V, collided, False


@_jit
def bar_bounds(k, E2):
    """``(M2, M3)``: bounds of ``|y_b''|`` and ``|y_b'''|`` when ``v_b^2 + k y_b^2 <= E2``."""
    return math.sqrt(k * E2), k * math.sqrt(E2)


@_jit
def first_root(alpha, beta, gamma, Y, V, k, t0, t1):
    """First root in ``[t0, t1)`` of ``f(t) = alpha + beta t + gamma y_b(t)``.

    ``y_b`` starts at ``(Y, V)`` at time 0. Returns ``(t, y_b(t), v_b(t), iterations)``
    with ``t = inf`` if ``f`` stays positive on ``[t0, t1)``. The bounds come from the
    bar's own energy; see :func:`first_root_b`.
    """
    M2, M3 = bar_bounds(k, k * Y * Y + V * V)
    return first_root_b(alpha, beta, gamma, Y, V, k, M2, M3, t0, t1)


@_jit
def first_root_b(alpha, beta, gamma, Y, V, k, M2, M3, t0, t1):
    """:func:`first_root` given bounds ``M2 >= |y_b''|``, ``M3 >= |y_b'''|`` (any valid ones).

    Conservative advancement (module docstring); every step is a proven lower bound of
    the distance to the first root. Approaching (``fp < 0``): on ``[0, T]``, ``T = 2
    f/|fp|``, ``f(s + t) >= f + fp t - Mq t^2/2`` with ``Mq = min(|gamma| M2, max(0,
    |gamma| M3 T/3 - f2))``, stepped to by ``(f/|fp|)(1 - e)``, ``e = Mq f/(2 fp^2)``,
    below that quadratic's root (one division, no square root). Receding: the global
    quadratic bound, or the cubic one when the bar's curvature separates. The bar is
    advanced by increments from an anchor moved every 0.03 rad of its phase, so short
    steps near a tangency are not rounded away. When bounds at the new point prove the
    acceptance test (``f <= TOL``, approaching) it returns without evaluating there.
    """
    return first_root_inline(alpha, beta, gamma, Y, V, k, M2, M3, t0, t1)


@_inline
def first_root_inline(alpha, beta, gamma, Y, V, k, M2, M3, t0, t1):
    """:func:`first_root_b` inlined into a kernel's hot call site (result in registers)."""
    ag = abs(gamma)
    Mg = ag * M2
    M3g = ag * M3
    s = t0
    if s > 0.0:
        Ys, Vs = advance_bar(Y, V, k, s)
    else:
        Ys, Vs = Y, V
    # the bar is advanced from an anchor (Ya, Va; ds after it) moved on only once k ds^2 >
    # ANCHOR: increments carried step by step near a tangency would be rounded away, one
    # way. A short step adds its increments to those since the anchor (dYa, dVa), so the
    # bar is still rounded once from the anchor.
    ds = 0.0
    Ya = Ys
    Va = Vs
    dYa = 0.0
    dVa = 0.0
    it = 0
    ia = 0.0
    while it < MAX_ITER:
        it += 1
        found, s, step, accept, ia = search_step(alpha, beta, gamma, s, Ys, Vs, t1, ia, Mg, M3g,
                                                 gamma * k * Ys, -0.0, -gamma * k * Ys)
        if found == AT_ROOT:
            return s, Ys, Vs, it
        if found == NO_ROOT:
            return INF, Ys, Vs, it
        x2 = k * step * step
        if x2 < 1e-10 and ds > 0.0:
            dY, dV = advance_inc(Ys, Vs, k, step, x2)
            dYa += dY
            dVa += dV
            Ys = Ya + dYa
            Vs = Va + dVa
            ds += step
        else:
            ds += step
            x2 = k * ds * ds
            if x2 < 5e-3:
                dYa, dVa = advance_inc(Ya, Va, k, ds, x2)
                Ys = Ya + dYa
                Vs = Va + dVa
            else:
                Ys, Vs = advance_far(Ya, Va, k, ds)
        if k * ds * ds > ANCHOR:
            ds = 0.0
            Ya = Ys
            Va = Vs
            dYa = 0.0
            dVa = 0.0
        if accept:
            return s, Ys, Vs, it
    return s, Ys, Vs, it


@_inline
def local_curvature(lin, M3g, q, qe, Mg):
    """``Mq``, the bound of ``-f''`` on ``[s, s + 2 lin]``: ``q + M3g T/3`` (``T = 2 lin``,
    ``q = -f''(s)``, ``qe`` its error bound, ``-0.0`` where exact) clipped to ``[0, Mg]``."""
    Mq = M3g * (2.0 / 3.0) * lin + q + qe
    if Mq > Mg:
        Mq = Mg
    elif Mq < 0.0:
        Mq = 0.0
    return Mq


#: what a step of the search found (:func:`search_step`): go on, the root is where it
#: stands, no root before the search's end
GO, AT_ROOT, NO_ROOT = 0, 1, 2


@_inline
def search_step(alpha, beta, gamma, s, Y, V, t1, ia, Mg, M3g, q, qe, f2):
    """One step of every slow wall's search for the first root of ``f(s) = alpha + beta s +
    gamma y(s)``, the wall at ``(Y, V)`` at ``s``: ``(found, s, step, accept, ia)``.

    ``found``: ``AT_ROOT`` (``f <= TOL`` approaching, or no representable progress; ``s``
    is the root), ``NO_ROOT`` (receding with no curvature, or ``t1`` reached), else ``GO``
    with ``s`` moved on by ``step`` (:func:`first_root_b`); ``accept``: the bounds at the
    step's end prove the acceptance test. ``q``, ``qe``: :func:`local_curvature`; ``f2``: a
    lower bound of ``f''`` for a receding path; ``ia``: ``1/|f'|`` carried between steps.
    """
    f = alpha + beta * s + gamma * Y
    fp = beta + gamma * V
    if f < 0.0:
        f = 0.0  # round-off: the particle touches the wall
    accept = False
    if fp < 0.0:
        if f <= TOL:
            return AT_ROOT, s, 0.0, accept, ia
        a = -fp
        r = a * ia
        if abs(1.0 - r) < 1e-4:
            # one Newton step for 1/a from the last step's: x (2 - a x) <= 1/a
            ia *= 2.0 - r
        else:
            ia = 1.0 / a
        lin = f * ia
        if Mg == 0.0:
            step = lin
        else:
            Mq = local_curvature(lin, M3g, q, qe, Mg)
            e = 0.5 * Mq * lin * ia
            if e < 1e-4:
                # 2 f/(a + sqrt(a^2 + 4 e a^2)) >= (f/a)/(1 + e) >= (f/a)(1 - e)
                step = lin * (1.0 - e)
            else:  # (e may have overflowed when the approach is very slow)
                step = 2.0 * f / (a + math.sqrt(a * a + 2.0 * Mq * f))
        # bounds of f and f' at s + step: proving acceptance saves the next evaluation
        accept = f - a * step + 0.5 * Mg * step * step <= TOL and a > Mg * step
    else:
        if Mg == 0.0:
            return NO_ROOT, s, 0.0, accept, ia
        step = (fp + math.sqrt(fp * fp + 2.0 * Mg * f)) / Mg
        if f2 > 0.0 and M3g > 0.0:
            step = max(step, 3.0 * f2 / M3g)
    if s + step == s:
        # exact contact, the wall accelerating into the particle: a touch
        return AT_ROOT, s, step, accept, ia
    s += step
    if s >= t1:
        return NO_ROOT, s, step, accept, ia
    return GO, s, step, accept, ia


@_jit
def bar_range(x, vx, xmin, xmax, window):
    """Interval ``[t_in, t_out)`` within ``[0, window)`` in which ``xmin <= x(t) <= xmax``."""
    if vx > 0.0:
        ta = (xmin - x) / vx
        tb = (xmax - x) / vx
    elif vx < 0.0:
        ta = (xmax - x) / vx
        tb = (xmin - x) / vx
    else:
        if xmin <= x <= xmax:
            return 0.0, window
        return INF, INF
    return max(ta, 0.0), min(tb, window)


@_jit
def energy(Y, V, vx, vy, k, m, d):
    """``(E, E_p)``: total energy and the particle's share (``d = 1``: vertical motion only)."""
    ep = 0.5 * m * vy * vy
    if d == 2:
        ep += 0.5 * m * vx * vx
    return 0.5 * V * V + 0.5 * k * Y * Y + ep, ep


@_jit
def particle_energy(vx, vy, d):
    """``E_p`` per unit mass: ``v_y^2/2`` (``d = 1``) or ``|v|^2/2`` (the driven kernels')."""
    e = 0.5 * vy * vy
    if d == 2:
        e += 0.5 * vx * vx
    return e


# ---------------------------------------------------------------------- sticking episodes
@_jit
def separation_time(Y, V, ks):
    """Time until ``y_b`` next crosses 0 on the spring ``ks`` (the contact force vanishes)."""
    R = math.sqrt(Y * Y + V * V / ks)
    phi = math.atan2(Y, V / math.sqrt(ks))
    n_ = math.floor(phi / math.pi) + 1.0
    return (n_ * math.pi - phi) / math.sqrt(ks) if R > 0.0 else INF


@_inline
def exit_time(x, vx, xmin, xmax):
    """The time until ``x + vx t`` leaves ``[xmin, xmax]`` (inf at ``vx = 0``)."""
    if vx > 0.0:
        return (xmax - x) / vx
    if vx < 0.0:
        return (xmin - x) / vx
    return INF


@_inline
def ride_search(segs, x, vx, rest, t_sep, te, n_iter, tie, root, finder, rs):
    """Next event of a particle riding a slow wall at ``rest + y_b``, on every wall: ``(t,
    EV_SEP | EV_EXIT | EV_SEG, segment, iterations, rs)``.

    Separation at ``t_sep``, leaving the bar's span at ``te``, or the first fixed segment
    reached (a vertical one by the horizontal motion, any other by ``root(alpha, beta,
    gamma, t1, finder, rs) -> (t, iterations, rs)``, the wall's search from its state
    ``rs``; :func:`spring_root` on a springy wall). ``tie``: whether a candidate as early
    as the earliest so far wins (the prescribed wall's rule); a segment as early as leaving
    the span always wins (it only flips ``v_x`` and the ride goes on).
    """
    if (not t_sep < te) if tie else te < t_sep:
        t_ev = te
        ev = EV_EXIT
    else:
        t_ev = t_sep
        ev = EV_SEP
    idx = -1
    for s_i in range(segs.shape[0]):
        nx = segs[s_i].nx
        ny = segs[s_i].ny
        al = nx * (x - segs[s_i].ax) + ny * (rest - segs[s_i].ay)
        be = nx * vx
        if ny == 0.0:
            ts = al / (-be) if be < 0.0 else INF
            if not ts > 0.0:
                ts = INF
        else:
            ts, it, rs = root(al, be, ny, t_ev, finder, rs)
            n_iter += it
        # leaving there would free the particle on a bar that presses into it
        if (ts <= t_ev and ts < INF) if (tie or ev == EV_EXIT) else ts < t_ev:
            t_ev = ts
            ev = EV_SEG
            idx = s_i
    return t_ev, ev, idx, n_iter, rs


@_inline
def spring_root(alpha, beta, gamma, t1, finder, rs):
    """:func:`ride_search`'s root on a springy wall: ``finder`` is the wall's ``first_root``
    (:func:`first_root_b` on the harmonic spring), ``rs = (Y, V, ks, M2, M3)``."""
    Y, V, ks, M2, M3 = rs
    t, _, _, it = finder(alpha, beta, gamma, Y, V, ks, M2, M3, 0.0, t1)
    return t, it, rs


@_jit
def sticking_event(segs, x, vx, Y, V, ks, rest, xmin, xmax, M2, M3):
    """Next event of a sticking episode: ``(t, EV_SEP | EV_EXIT | EV_SEG, segment, iterations)``.

    Particle and bar move as one body at ``y_p = rest + y_b`` (stiffness ``ks``):
    separation, leaving ``[xmin, xmax]``, or a fixed segment (:func:`ride_search`).
    """
    t_sep = separation_time(Y, V, ks)
    te = exit_time(x, vx, xmin, xmax)
    t, ev, idx, n_iter, _ = ride_search(segs, x, vx, rest, t_sep, te, 0, False, spring_root,
                                        first_root_b, (Y, V, ks, M2, M3))
    return t, ev, idx, n_iter


@_jit
def sticking_end(segs, ev, idx, vx, V):
    """Apply a sticking episode's event: ``(still stuck, skip the bar next, v_x, v_y)``.

    A segment that only flips ``v_x`` keeps the particle on the bar; one that changes
    ``v_y``, separation and leaving the bar end it (``v_p = v_b = V`` then).
    """
    if ev == EV_SEG:
        vx2, vy2 = segment.reflect(segs, idx, 0.0, 0.0, vx, V)
        if abs(vy2 - V) > 0.0:
            return False, False, vx2, vy2
        return True, False, vx2, V
    return False, ev == EV_SEP, vx, V


# ---------------------------------------------------------------------- samples
@_jit
def abort_samples(i, ig, out, tally):
    """A member aborted at its event limit, or stopped by its wall's rule: NaN in every
    recorded quantity from grid index ``ig`` on."""
    for jg in range(ig, out.shape[2]):
        for r in range(out.shape[0]):
            out[r, i, jg] = np.nan
    tally.drift = np.nan


__all__ = ["ANCHOR", "AT_ROOT", "DITHER", "END", "GO", "INF", "MAX_ITER", "NEAR", "NO_ROOT",
           "STICK_DT", "TOL", "abort_samples", "advance_bar", "advance_far", "advance_long",
           "bar_bounds", "bar_hit", "bar_hit_force", "bar_hit_rounded",
           "bar_range", "collide", "collide_c", "energy", "exit_time", "first_root",
           "first_root_b", "first_root_inline", "impulse", "local_curvature", "member_start",
           "particle_energy", "ride_search", "rot", "rot_defect", "rot_m1",
           "run_constants", "search_step", "separation_time", "series_at", "spring_root",
           "stick_test", "sticking_end", "sticking_event", "to_event"]
