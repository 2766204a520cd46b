"""The slow wall for any polynomial potential ``U(y)`` (a template: bound per degree).

:meth:`slowfast.direct.walls.Smooth.module` binds ``import degree  # slowfast: bind`` to a
module holding ``D``, the degree of ``U'`` (so the series' loops are unrolled);
:meth:`~slowfast.direct.walls.Smooth.consts` packs the potential into run-time constants,
which :func:`run_constants` unpacks into a :data:`~.records.Poly` carried as the run's
``k`` and ``ks`` (force scale ``kk = 1``, ``1/(1+m)`` while a particle rides, 0 frozen).
The module keeps :mod:`.wall_harmonic`'s contract, with a ``Poly`` where the spring has a
number.

``y'' = -kk U'(y)`` is integrated by Taylor series (:func:`expand`, within the radius
where the last ``D + 1`` terms are below round-off, :func:`radius`), each anchor, advanced
and collision state projected onto the bar's energy level (:func:`project`). The root
search is the harmonic wall's conservative advancement, with bounds of the bar's
derivatives from the total energy (:func:`member_start`). Sticking ends where ``y_b``
crosses the rest; never for a linear ``U`` (``D = 0``, the exact parabola). The
derivation and why no hit is missed: ``docs/toolkit.md``, "The general wall".
"""

import math

import degree  # slowfast: bind
import numpy as np
from numba.np.unsafe.ndarray import to_fixed_tuple

from slowfast.cache import jit, specialise
from slowfast.direct.toolkit import wall_harmonic as _harmonic
from slowfast.direct.toolkit.numerics import (
    AT_ROOT,
    INF,
    MAX_ITER,
    NO_ROOT,
    STICK_DT,
    bar_hit_force,
    exit_time,
    particle_energy,
    ride_search,
    search_step,
    series_at,
    spring_root,
)
from slowfast.direct.toolkit.records import Member, Motion, Poly, Run

#: the loop-facing names: a springy wall's bookkeeping, the harmonic wall's
HOOKS, book_end, book_event, book_start = (_harmonic.HOOKS, _harmonic.book_end,
                                           _harmonic.book_event, _harmonic.book_start)

_jit = jit(fastmath={"contract"}, error_model="numpy")
_inline = jit(fastmath={"contract"}, error_model="numpy", inline="always")

#: the wall's kind, as :attr:`slowfast.direct.walls.Smooth.kind`
KIND = "smooth"
#: the Taylor series' degree
N = 24
#: the series' last terms stay below this times the table's scale within its radius
EPS = 2.0 ** -53 / N
#: where the coefficients start in the packed constants (:meth:`~slowfast.direct.walls.
#: Smooth.consts`): scale, lo, hi, omega, D
HEAD = 5
#: the degree of ``U'``, and how many coefficients ``U``, ``U'`` and ``U''`` have (tuples)
D = degree.D
NU, NC, NC2 = D + 2, D + 1, max(D, 1)


# ---------------------------------------------------------------------- set-up
@_jit
def unpack(consts, kk):
    """The packed potential (:meth:`slowfast.direct.walls.Smooth.consts`) as a
    :data:`~.records.Poly` with its force scaled by ``kk``."""
    o = HEAD + NU
    e = o + NC
    return Poly(kk, to_fixed_tuple(consts[HEAD:o], NU), to_fixed_tuple(consts[o:e], NC),
                to_fixed_tuple(consts[e:e + NC2], NC2), consts[0], consts[1], consts[2])


@_jit
def run_constants(opt, consts, k):
    """:class:`~.records.Run` from the options and the packed potential ``consts`` (``k``
    unused): ``run.k`` the potential with force scale 1 (0 frozen), ``run.ks`` ``1/(1+m)``."""
    m = opt.m
    frozen = opt.frozen
    m_law = 0.0 if frozen else m
    cm = 2.0 * m_law / (1.0 + m_law)
    kk = 0.0 if frozen else 1.0
    stick_dt = STICK_DT * 2.0 * math.pi / consts[3] if kk > 0.0 else 0.0
    return Run(m, frozen, opt.max_events, cm, unpack(consts, kk),
               unpack(consts, kk / (1.0 + m)), stick_dt)


@_inline
def force(kk):
    """The force's scale (a number) of ``kk``."""
    return kk.kk


@_inline
def U(p, y):
    """``U(y)`` (Horner, over the degree known when compiled)."""
    s = 0.0
    for j in range(D + 1, -1, -1):
        s = s * y + p.u[j]
    return s


@_inline
def dU(p, y):
    """``U'(y)``."""
    s = 0.0
    for j in range(D, -1, -1):
        s = s * y + p.c[j]
    return s


@_jit
def poly_abs(c, R):
    """``sum_j |c_j| R^j``: a bound of ``|sum_j c_j y^j|`` on ``|y| <= R``."""
    s = 0.0
    for j in range(len(c) - 1, -1, -1):
        s = s * R + abs(c[j])
    return s


@_jit
def reach_side(p, E, sgn):
    """A ``y`` on the side ``sgn`` with ``U(y) > E``, within ``1 + 2^-40`` of the first
    crossing, or the held end ``p.lo``/``p.hi`` if reached first (a linear ``U``'s open side)."""
    held = p.lo if sgn < 0.0 else p.hi
    lo = 0.0
    hi = sgn * p.scale * 1e-9
    n = 0
    while not U(p, hi) > E:
        if sgn * (hi - held) >= 0.0:
            return held
        lo = hi
        hi *= 2.0
        n += 1
        if n > 2000 or not math.isfinite(hi):
            return sgn * INF
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if abs(hi - lo) <= 2.0 ** -40 * abs(hi):
            break
        if U(p, mid) > E:
            hi = mid
        else:
            lo = mid
    return hi


@_jit
def member_start(i, state0, run, d):
    """Member ``i``'s :class:`~.records.Motion` and :class:`~.records.Member`, the bounds
    from the total energy: ``|y_b| <= R``, ``M2 = sum_j |c_j| R^j``, ``M3`` from ``U''``."""
    p = run.k
    Y = state0[i, 0]
    V = 0.0 if run.frozen else state0[i, 1]
    vx = state0[i, 4]
    vy = state0[i, 5]
    E0, _ = energy(Y, V, vx, vy, p, run.m, d)
    E2max = 2.0 * E0 * (1.0 + 1e-9)
    P = Motion(0.0, 0.0, Y, V, state0[i, 2], state0[i, 3], vx, vy, False, False)
    if p.kk == 0.0:
        return P, Member(E0, E2max, 0.0, 0.0, abs(Y))
    Eb = 0.5 * E2max
    lo = reach_side(p, Eb, -1.0)
    hi = reach_side(p, Eb, 1.0)
    R = max(-lo, hi, abs(Y)) * (1.0 + 1e-12)
    if D == 0:
        # a linear U falls below 0 towards its held end, where the bar is faster
        Umin = min(0.0, U(p, lo), U(p, hi))
        E2max = 2.0 * (E0 - Umin) * (1.0 + 1e-9)
    M2 = poly_abs(p.c, R) * (1.0 + 1e-9)
    M3 = poly_abs(p.c2, R) * math.sqrt(E2max) * (1.0 + 1e-9)
    return P, Member(E0, E2max, M2, M3, R)


# ---------------------------------------------------------------------- the bar
@_jit
def accel(Y, kk):
    """``y_b'' = -kk U'(y_b)``."""
    return -kk.kk * dU(kk, Y)


@_jit
def energy(Y, V, vx, vy, k, m, d):
    """``(E, E_p)``: ``V^2/2 + U(Y) + m |v|^2/2`` (``d = 1``: vertical motion only)."""
    ep = m * particle_energy(vx, vy, d)
    return 0.5 * V * V + U(k, Y) + ep, ep


@_jit
def expand(Y, V, kk, span):
    """The Taylor series of ``y_b(t)`` about ``(Y, V)`` for use on ``[0, span]``: ``(a, n,
    h)``, coefficients ``a[0..n]`` and the radius ``h`` within which they are exact.

    ``s[j]`` is the series of Horner's ``j``-th stage ``c_j + y (c_{j+1} + ...)``, so
    ``s[0]`` is ``U'(y(t))``, whose ``n``-th coefficient gives ``a[n + 2]``. It stops at the
    first degree whose last terms are below ``EPS scale`` at ``span`` (``h = span``), else
    takes all ``N`` terms (:func:`radius`)."""
    C = kk.c
    # at the rest only every (p + 1)-th coefficient is nonzero (U' ~ y^p, p <= D): D + 1
    # consecutive ones always hold a nonzero one
    L = max(2, D + 1)
    span = abs(span)
    # rows 0..D the stages, row D + 1 the series
    s = np.empty((D + 2, N + 1))
    a = s[D + 1]
    a[0] = Y
    a[1] = V
    tol = EPS * kk.scale
    small = 1 if abs(V) * span <= tol else 0  # how many of the last terms are below tol
    for n in range(N - 1):
        s[D, n] = C[D] if n == 0 else 0.0
        for j in range(D - 1, -1, -1):
            acc = C[j] if n == 0 else 0.0
            for i in range(n + 1):
                acc += s[j + 1, i] * a[n - i]
            s[j, n] = acc
        c = -kk.kk * s[0, n] / ((n + 1) * (n + 2))
        a[n + 2] = c
        small = small + 1 if abs(c) * span ** (n + 2) <= tol else 0
        if small >= L and n >= 2:
            return a, n + 2, span
    return a, N, radius(a, kk.scale, L)


@_jit
def radius(a, scale, L):
    """The step within which the full series is exact to round-off: its last ``L`` terms
    below ``EPS scale`` (INF for a polynomial motion that the series holds exactly)."""
    tol = EPS * scale
    h = INF
    for j in range(N - L + 1, N + 1):
        c = abs(a[j])
        if c > 0.0:
            h = min(h, (tol / c) ** (1.0 / j))
    return h


@_inline
def dU_between(kk, Y, Y0):
    """``(U(Y) - U(Y0)) / (Y - Y0)``: the divided difference, by Horner's stages at ``Y0``
    (``r_j = Y r_{j+1} + q_{j+1}``, ``q_j = u_j + Y0 q_{j+1}``)."""
    q = kk.u[D + 1]
    r = 0.0
    for j in range(D, -1, -1):
        r = r * Y + q
        q = q * Y0 + kk.u[j]
    return r


@_jit
def project(Y, V, kk, Y0, V0):
    """``(Y, V)`` moved onto the energy level of the anchor ``(Y0, V0)`` (one Newton step:
    the error it corrects is round-off).

    The residual is the energy's change from the anchor, ``(V - V0)(V + V0)/2 + kk (Y -
    Y0) dU_between``, accurate relative to that change: over a short flight it is far below
    an ulp of the energy, so the step lands on the double nearest the level. A residual
    from ``H(Y, V)`` evaluated whole would carry the evaluation's round-off, about an ulp
    of ``U``, and steer every state by it: a particle chattering on a bar near its turning
    point then drifted the energy by 0.02 ulp per collision.

    On a linear ``U`` (``D = 0``) what the step leaves goes into ``Y`` alone: under a
    constant force a rider's flights repeat, and the step's share for ``V``, below an ulp
    of ``V``, rounded away the same way at every event (-0.14 ulp of the energy per
    collision, a rider on the piston). Other degrees keep the one step: their force
    changes along the flight, and their campaigns found no trend."""
    g = kk.kk * dU(kk, Y)
    res = -(0.5 * (V - V0) * (V + V0) + kk.kk * (Y - Y0) * dU_between(kk, Y, Y0))
    den = g * g + V * V
    if den > 0.0 and res != 0.0:
        lam = res / den
        Y += lam * g
        V += lam * V
        if D == 0:
            res = -(0.5 * (V - V0) * (V + V0) + kk.kk * (Y - Y0) * dU_between(kk, Y, Y0))
            if g != 0.0:
                Y += res / g
    return Y, V


@_jit
def advance(Y, V, kk, dt):
    """The bar moved by ``dt >= 0`` on ``y'' = -kk U'(y)``: Taylor steps within their radius,
    each state projected onto the bar's energy level."""
    if kk.kk == 0.0 or dt == 0.0:
        return Y + V * dt, V
    Y0, V0 = Y, V
    a, n, h = expand(Y, V, kk, dt)
    while dt > h:
        Y, V = series_at(a, n, h)
        Y, V = project(Y, V, kk, Y0, V0)
        dt -= h
        a, n, h = expand(Y, V, kk, dt)
    Y, V = series_at(a, n, dt)
    return project(Y, V, kk, Y0, V0)


@_inline
def along(a, n, h, sa, s, kk, Y0, V0, t1):
    """The bar at ``s`` on the series ``a[0..n]`` anchored at ``sa`` (radius ``h``): ``(a, n,
    h, sa, y_b, v_b)``, the anchor moved on (projected, re-expanded) until ``s`` is within."""
    while s - sa > h:
        Ya, Va = series_at(a, n, h)
        Ya, Va = project(Ya, Va, kk, Y0, V0)
        sa += h
        a, n, h = expand(Ya, Va, kk, t1 - sa)
    Y, V = series_at(a, n, s - sa)
    return a, n, h, sa, Y, V


@_jit
def first_root(alpha, beta, gamma, Y, V, kk, M2, M3, t0, t1):
    """First root in ``[t0, t1)`` of ``f(t) = alpha + beta t + gamma y_b(t)``, ``y_b`` from
    ``(Y, V)`` at time 0: ``(t, y_b(t), v_b(t), iterations)``, ``t = inf`` if none.

    The steps of :func:`slowfast.direct.toolkit.numerics.first_root_b`, with the bar on its
    Taylor series and the local curvature ``f'' = -gamma kk U'(y_b)``."""
    ag = abs(gamma)
    Mg = ag * M2
    M3g = ag * M3
    if kk.kk == 0.0:
        Mg = 0.0
        M3g = 0.0
    # the series is needed up to the root: about f/|f'| when approaching, else t1
    span = t1
    f0 = alpha + gamma * Y
    fp0 = beta + gamma * V
    if fp0 < 0.0 and f0 > 0.0:
        span = min(t1, -2.0 * f0 / fp0)
    a, n, h = expand(Y, V, kk, span)
    sa = 0.0  # the anchor's time
    s = t0
    a, n, h, sa, Ys, Vs = along(a, n, h, sa, s, kk, Y, V, t1)
    it = 0
    ia = 0.0
    while it < MAX_ITER:
        it += 1
        f2 = -gamma * kk.kk * dU(kk, Ys)
        found, s, _, accept, ia = search_step(alpha, beta, gamma, s, Ys, Vs, t1, ia, Mg, M3g,
                                              -f2, -0.0, f2)
        if found == AT_ROOT:
            Ys, Vs = project(Ys, Vs, kk, Y, V)
            return s, Ys, Vs, it
        if found == NO_ROOT:
            return INF, Ys, Vs, it
        a, n, h, sa, Ys, Vs = along(a, n, h, sa, s, kk, Y, V, t1)
        if accept:
            Ys, Vs = project(Ys, Vs, kk, Y, V)
            return s, Ys, Vs, it
    return s, Ys, Vs, it


# ---------------------------------------------------------------------- collisions
@_jit
def bar_hit(vy, V, Y, side, k, m, cm, stick_dt, frozen):
    """:func:`~.numerics.bar_hit` with the potential's force ``k U'(Y)``."""
    return bar_hit_force(vy, V, Y, side, k.kk * dU(k, Y), m, cm, stick_dt, frozen)


@_jit
def sticking_event(segs, x, vx, Y, V, ks, rest, xmin, xmax, M2, M3):
    """:func:`~.numerics.sticking_event`, separating where ``y_b`` crosses the rest (never
    for a linear ``U``)."""
    n_iter = 0
    if D == 0:
        # a constant force presses on its rider for ever
        t_sep = INF
    elif Y == 0.0:
        t_sep = 0.0
    else:
        t_sep, _, _, n_iter = first_root(0.0, 0.0, 1.0 if Y > 0.0 else -1.0, Y, V, ks, M2, M3,
                                         0.0, INF)
    te = exit_time(x, vx, xmin, xmax)
    t, ev, idx, n_iter, _ = ride_search(segs, x, vx, rest, t_sep, te, n_iter, False,
                                        spring_root, first_root, (Y, V, ks, M2, M3))
    return t, ev, idx, n_iter


# ---------------------------------------------------------------------- bar-facing names
# those of the harmonic wall, on this wall's numerics (:mod:`.springy_bar`)
_bar = specialise("slowfast.direct.toolkit.springy_bar", {"spring": __name__}, stem="bar")
NO_HIT, after, bar_now, collide, own, ride_at, ride_end, ride_event, search, tick, y_after = (
    _bar.NO_HIT, _bar.after, _bar.bar_now, _bar.collide, _bar.own, _bar.ride_at, _bar.ride_end,
    _bar.ride_event, _bar.search, _bar.tick, _bar.y_after)
#: the samples (the loop contract's), on this wall's motion
record_samples = _bar.record_samples
