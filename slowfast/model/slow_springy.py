"""Slow law of the model kernel: the springy wall, ``(y, v)`` under the averaged force.

A template bound to a system's laws module (``laws``) and into :mod:`.kernel_template` as
its ``slow`` module by :func:`._kernels.build_kernel`; it is not imported directly. ``U``
and ``U'`` come from the laws module, so nothing here assumes a spring constant.

A member's slow state is ``(y, v)`` and ``E_p`` (:data:`._kernels.Y`, :data:`._kernels.V`,
:data:`._kernels.EP`); a sample records ``y``, ``v`` and ``E_p``.

The scheme (RK4 plus a Newton projection onto the segment's orbit ``J(y, v) = J``, steps
halved where they end ``STIFF`` off it, the capture hazard as a difference of tabulated
integrals of ``max(0, ±rho)``) is described in docs/explanation/random-model.md. Events
are located to round-off by Illinois regula falsi on the step length. Details: the
projection reads ``(Q, Q')`` with ``Q = G**(-2/d)`` (``E_p = J**(2/d) Q``: no ``exp`` on
the step's dependency chain); each RK4 stage gets ``g = G'/G`` from one ``force_terms``
call (the step is a latency-bound chain); a step containing the bar's turning point is
split there for the hazard, and a release is looked for there too (counted as
``turning_returns``), since a trapped orbit's largest ``w`` is often at that point.
Schedule boundaries and output times are hit exactly by shortening the step.
"""

from __future__ import annotations

import math

import laws  # slowfast: bind

from slowfast.cache import jit
from slowfast.model._kernels import (
    D_EDRIFT,
    D_JDRIFT,
    EP,
    N_QUICK_RETURN,
    N_TURNING_RETURN,
    V,
    Y,
    contract,
    law_constants,
)

META = laws.META
U = laws.U
dU = laws.dU
logG = laws.logG
force_terms = laws.force_terms
level_terms = laws.level_terms
cap_int = laws.capture_integrals
control = laws.control

two_d, half_d, kinds = law_constants(META)
E = float(META["E"])
#: a step whose end is this far off the segment's orbit (relative to ``E``; RK4 at 24
#: steps per bar period leaves about 1e-5) is taken again at half the length
STIFF = 1e-2


@jit
def rhs(c, y, v):
    """``y''``: the averaged equation with ``E_p = E - v**2/2 - U`` (trapped: free bar).

    ``g`` comes from one ``force_terms`` call (one table read, or one closed form with
    shared subexpressions).
    """
    if kinds[c] == 2:
        return -dU(y)
    g, _ = force_terms(c, y)
    return -dU(y) + two_d * (E - 0.5 * v * v - U(y)) * g

@jit
def fast_energy(c, logJ, Ep, y):
    """``E_p`` on the segment's invariant level at ``y`` (trapped: the frozen value)."""
    if kinds[c] == 2:
        return Ep
    return math.exp(two_d * (logJ - logG(c, y)))


@jit
def project(c, logJ, Ep, y, v):
    """Newton steps of ``(y, v)`` onto the segment's orbit, along the gradient.

    The orbit is ``F = v**2/2 + U(y) + P(y) - E = 0`` with
    ``P = (J/G_c(y))**(2/d) = J**(2/d) Q(y)`` (trapped: ``P = E_p`` frozen), i.e.
    ``J(y, v) = J``. ``F`` measures the error in absolute energy, so the step is
    well conditioned even where ``E_p`` is tiny (there the relative precision of
    ``J`` is limited to ``1e-16 E / E_p``).
    A second step is taken only when the first residual is large. Returns ``(y, v,
    res)``, ``res`` the first residual (how far the step left the orbit).
    """
    Jp = math.exp(two_d * logJ)  # J**(2/d): independent of y, off the critical path
    res0 = 0.0
    for _it in range(3):
        if kinds[c] == 2:
            P = Ep
            dP = 0.0
        else:
            q, dq = level_terms(c, y)
            P = Jp * q
            dP = Jp * dq
        res = 0.5 * v * v + U(y) + P - E
        if _it == 0:
            res0 = res
        fy = dU(y) + dP
        g2 = fy * fy + v * v
        if g2 < 1e-300:
            break
        lam = res / g2
        y = y - lam * fy
        v = v - lam * v
        if abs(res) < 1e-9 * E:
            break
    return y, v, res0


@jit
def turning_point(y0, v0, y1, v1, h):
    """Where the cubic Hermite path through ``(y0, v0)``, ``(y1, v1)`` over ``h`` turns.

    Called when ``v0`` and ``v1`` differ in sign: ``p'(s)`` is then a quadratic with
    exactly one root in ``(0, 1)``. Returns ``(s, y(s))``; the path's error is
    ``O(h**4)``, and the hazard near a turning point is small (``v`` is).
    """
    A = 6.0 * (y0 - y1) + 3.0 * h * (v0 + v1)
    B = 6.0 * (y1 - y0) - h * (4.0 * v0 + 2.0 * v1)
    C = h * v0
    if abs(A) <= 1e-14 * (abs(B) + abs(C)):
        sr = -C / B
    else:
        disc = max(B * B - 4.0 * A * C, 0.0)
        q = -0.5 * (B + math.copysign(math.sqrt(disc), B))
        sr = q / A
        if not 0.0 <= sr <= 1.0:
            sr = C / q
    sr = min(max(sr, 0.0), 1.0)
    s2 = sr * sr
    s3 = s2 * sr
    yt = ((2.0 * s3 - 3.0 * s2 + 1.0) * y0 + (s3 - 2.0 * s2 + sr) * h * v0
          + (3.0 * s2 - 2.0 * s3) * y1 + (s3 - s2) * h * v1)
    return sr, yt


@jit
def hazard_path(r, y0, v0, y1, v1, h):
    """Integrated capture hazard of rule ``r`` along the step's path in ``y``.

    ``max(0, rho(y) v) dt = max(0, rho dy)``: on a monotone stretch it is a
    difference of the tabulated integrals ``R+``/``R-``, exact whatever the step
    (RK4 on the hazard under-resolves the narrow band where the throat opens).
    """
    if r < 0:
        return 0.0
    p0, m0 = cap_int(r, y0)
    p1, m1 = cap_int(r, y1)
    if v0 * v1 >= 0.0:
        return max(0.0, p1 - p0) + max(0.0, m0 - m1)
    _, yt = turning_point(y0, v0, y1, v1, h)
    pt, mt = cap_int(r, yt)
    return (max(0.0, pt - p0) + max(0.0, m0 - mt)
            + max(0.0, p1 - pt) + max(0.0, mt - m1))


@jit
def rk4(c, y, v, h):
    """One classical RK4 step of the averaged equation."""
    a1 = rhs(c, y, v)
    y2 = y + 0.5 * h * v
    v2 = v + 0.5 * h * a1
    a2 = rhs(c, y2, v2)
    y3 = y + 0.5 * h * v2
    v3 = v + 0.5 * h * a2
    a3 = rhs(c, y3, v3)
    y4 = y + h * v3
    v4 = v + h * a3
    a4 = rhs(c, y4, v4)
    yn = y + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
    vn = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    return yn, vn


@jit
def step(c, r, logJ, Ep, y, v, H, h, proj):
    """RK4, the projection onto the orbit and the hazard over the step."""
    yn, vn = rk4(c, y, v, h)
    if proj:
        yn, vn, _ = project(c, logJ, Ep, yn, vn)
    Hn = H + hazard_path(r, y, v, yn, vn, h)
    return yn, vn, Hn


@jit
def event_value(kind, c, r, logJ, Ep, y, v, H, h, theta, label, rc, proj):
    yn, vn, Hn = step(c, r, logJ, Ep, y, v, H, h, proj)
    if kind == 1:
        return Hn - theta
    return control(rc, yn) - label


@jit
def locate(kind, c, r, logJ, Ep, y, v, H, h, f_hi, theta, label, rc, proj):
    """Smallest step in (0, h] at which the event function reaches 0 (Illinois)."""
    lo, hi = 0.0, h
    f_lo = event_value(kind, c, r, logJ, Ep, y, v, H, 0.0, theta, label, rc, proj)
    if f_lo >= 0.0:
        # the start is itself a root (a release label just set at capture, w then
        # falling): bracket the *next* root from a shorter step where f < 0
        found = False
        m = 0.5 * h
        for _ in range(60):
            f_m = event_value(kind, c, r, logJ, Ep, y, v, H, m, theta, label, rc, proj)
            if f_m < 0.0:
                lo, f_lo = m, f_m
                found = True
                break
            hi, f_hi = m, f_m
            m *= 0.5
        if not found:
            return 0.0, False
    side = 0
    ok = False
    for _ in range(200):
        if hi - lo <= 4e-16 * max(h, 1e-300) + 1e-300:
            ok = True
            break
        m = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        if not (lo < m < hi):
            m = 0.5 * (lo + hi)
        f_m = event_value(kind, c, r, logJ, Ep, y, v, H, m, theta, label, rc, proj)
        if f_m >= 0.0:
            hi, f_hi = m, f_m
            if side == 1:
                f_lo *= 0.5
            side = 1
        else:
            lo, f_lo = m, f_m
            if side == -1:
                f_hi *= 0.5
            side = -1
        if f_m == 0.0:
            ok = True
            break
    return hi, ok


@jit
def log_invariant(c, Ep, y):
    return half_d * math.log(Ep) + logG(c, y)


@jit
def segment_end(c, logJ, Ep, y, v, diag):
    """At a segment's end: the running maxima of the relative drift of ``J`` and of ``H``."""
    if kinds[c] == 2:
        Eb = 0.5 * v * v + U(y)
        de = abs(Eb - (E - Ep)) / E
    else:
        Ep_state = E - 0.5 * v * v - U(y)
        if Ep_state > 0.0:
            dj = abs(math.expm1(log_invariant(c, Ep_state, y) - logJ))
            if dj > diag[D_JDRIFT]:
                diag[D_JDRIFT] = dj
        de = abs(0.5 * v * v + U(y) + fast_energy(c, logJ, Ep, y) - E) / E
    if de > diag[D_EDRIFT]:
        diag[D_EDRIFT] = de


@contract
def energy(c, logJ, Ep, y, v):
    """``E_p`` of the state (trapped: the frozen value)."""
    if kinds[c] == 2:
        return Ep
    return E - 0.5 * v * v - U(y)


@contract
def load(row, t, law):
    """``(y, v, E_p)`` of a member's float state."""
    return row[Y], row[V], row[EP]


@contract
def store(row, y, v, Ep):
    row[Y] = y
    row[V] = v
    row[EP] = Ep


@contract
def record(rec, i, j, tj, c, logJ, Ep, y, v, law):
    """Sample ``j`` of member ``i``: ``y``, ``v`` and ``E_p`` into ``rec = (oy, ov, oep)``."""
    oy, ov, oep = rec
    oy[i, j] = y
    ov[i, j] = v
    oep[i, j] = energy(c, logJ, Ep, y, v)


@contract
def advance(c, r, rc, logJ, Ep, y, v, H, theta, label, fresh, t, t_target, law):
    """One RK4 step towards ``t_target`` (``law = (dt, project)``), cut at an event.

    ``r``/``rc``: the capture rule of a leaky member, the release control of a trapped
    one (-1: none); ``fresh``: captured at ``t`` (the control may be at its label and
    falling). Returns ``(event, t, y, v, H, reached, fresh, converged, f, moved,
    note)``: event 0 (none), 1 (capture) or 2 (release) with ``f`` the event function at
    the located instant; ``reached``: the step landed on ``t_target``; ``moved``: 1 for
    a step taken; ``note``: a counter column of this law to add one to (-1: none).
    """
    dt, proj = law
    remaining = t_target - t
    land = remaining <= 1.000001 * dt
    h = remaining if land else dt
    if h <= 0.0:
        return 0, t, y, v, H, land, fresh, True, 0.0, 0, -1
    yn, vn = rk4(c, y, v, h)
    if proj:
        yn, vn, res = project(c, logJ, Ep, yn, vn)
        # a step across a stiff stretch leaves the orbit by far more than RK4's error at
        # the bar's pace: where a gas holds the bar at a vanishing volume (a piston
        # under a constant force) its pressure grows without bound; halved until it
        # stays on the orbit (see STIFF)
        while abs(res) > STIFF * E and h > 1e-9 * dt:
            h *= 0.5
            land = False
            yn, vn = rk4(c, y, v, h)
            yn, vn, res = project(c, logJ, Ep, yn, vn)
    Hn = H + hazard_path(r, y, v, yn, vn, h)
    ev = 0
    note = -1
    h_hi = h
    if r >= 0 and Hn >= theta:
        ev = 1
    elif rc >= 0 and control(rc, yn) >= label:
        w_start = control(rc, y)
        if w_start < label:
            ev = 2
        elif fresh:
            # captured at the start of this step with w falling, and w is back at its
            # capture value by the end: a return inside the step
            ev = 2
            note = N_QUICK_RETURN
    elif rc >= 0 and v * vn < 0.0 and control(rc, y) < label:
        # w may peak inside the step, at the bar's turning point: where a trapped
        # orbit's largest w is, so labels just below it sit there
        st, yt = turning_point(y, v, yn, vn, h)
        if st > 0.0 and control(rc, yt) >= label:
            # bracket on the integrated path itself (the cubic only hinted)
            ys, _, _ = step(c, r, logJ, Ep, y, v, H, st * h, proj)
            if control(rc, ys) >= label:
                ev = 2
                h_hi = st * h
                note = N_TURNING_RETURN
    if ev == 0:
        return 0, (t_target if land else t + h), yn, vn, Hn, land, False, True, 0.0, 1, -1
    if h_hi < h:
        yn, _, Hn = step(c, r, logJ, Ep, y, v, H, h_hi, proj)
    f_hi = (Hn - theta) if ev == 1 else control(rc, yn) - label
    hs, ok = locate(ev, c, r, logJ, Ep, y, v, H, h_hi, f_hi, theta, label, rc, proj)
    if hs > 0.0:
        y, v, H = step(c, r, logJ, Ep, y, v, H, hs, proj)
    f = (H - theta) if ev == 1 else control(rc, y) - label
    return ev, t + hs, y, v, H, False, False, ok, f, 1, note
