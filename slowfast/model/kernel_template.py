"""Template of the model kernel: compiled once per system from its laws module.

:func:`slowfast.model._kernels.build_kernel` binds ``laws`` below to the system's
generated laws module (:func:`slowfast.symbolic.numeric.compile_laws`) with
:func:`slowfast.cache.specialise`, so numba compiles the law functions into these
loops (as it did when this was a closure) and caches the result per system. The
integration scheme is described in :mod:`slowfast.model._kernels`. This file is
not imported directly.
"""

from __future__ import annotations

import math

import laws  # slowfast: bind
import numba
import numpy as np

from slowfast.cache import jit
from slowfast.model._kernels import (
    COMP,
    CYCLE,
    D_CAPTURE_MISMATCH,
    D_EDRIFT,
    D_FIRST_CAPTURE,
    D_JDRIFT,
    D_RELEASE_MISMATCH,
    EP,
    HAZ,
    LABEL,
    LOGJ,
    N_CAPTURE,
    N_EVENT_FAIL,
    N_QUICK_RETURN,
    N_RELEASE,
    N_SPLIT,
    N_STEP,
    N_TURNING_RETURN,
    OFFSET,
    STAGE,
    THETA,
    V,
    Y,
    splitmix_next,
)

META = laws.META
U = laws.U
dU = laws.dU
logG = laws.logG
force_terms = laws.force_terms
level_terms = laws.level_terms
cap_int = laws.capture_integrals
volume = laws.volume
control = laws.control

d = float(META["d"])
two_d = 2.0 / d
half_d = 0.5 * d
E = float(META["E"])
kinds = np.array(META["kinds"], dtype=np.int64)
n_comp = len(kinds)
period = float(META["period"])
fractions = np.array(META["stage_fractions"], dtype=np.float64)
has_schedule = period > 0.0 and len(fractions) > 0
n_stage = len(fractions)
cum = np.zeros(n_stage + 1)
if n_stage:
    cum[1:] = np.cumsum(fractions)
    cum[-1] = 1.0
stage_comp = np.array(META["stage_components"], dtype=np.int64).reshape(META["stage_shape"])
if stage_comp.shape[0] == 0:
    stage_comp = np.full((1, 1), -1, dtype=np.int64)
# per component: capture rule whose source it is (-1: none)
cap_rule = np.full(n_comp, -1, dtype=np.int64)
for _r, _src in enumerate(META["capture_source"]):
    cap_rule[_src] = _r
cap_target = np.array(META["capture_target"] or [0], dtype=np.int64)
laws_cap_source = np.array(META["capture_source"] or [0], dtype=np.int64)
# per trapped component: (leaky target, capture rule providing its control)
rel_target = np.full(n_comp, -1, dtype=np.int64)
rel_ctrl = np.full(n_comp, -1, dtype=np.int64)
for _src, _tgt in zip(META["release_source"], META["release_target"], strict=True):
    rel_target[_src] = _tgt
    rel_ctrl[_src] = cap_rule[_tgt]


@jit
def rhs(c, r, y, v):
    """``(y'', hazard)``: the averaged equation with ``E_p = E - v**2/2 - U`` (trapped:
    free bar) and ``max(0, rho(y) v)`` of capture rule ``r`` (0 for ``r < 0``).

    ``g`` and ``rho`` come from one ``force_terms`` call (one table read, or one
    closed form with shared subexpressions).
    """
    if kinds[c] == 2:
        return -dU(y), 0.0
    g, rho = force_terms(c, y)
    a = -dU(y) + two_d * (E - 0.5 * v * v - U(y)) * g
    if r < 0:
        return a, 0.0
    x = rho * v
    return a, (x if x > 0.0 else 0.0)

@jit
def accel(c, Ep, y, v):
    """``y''`` alone (tests)."""
    return rhs(c, -1, y, v)[0]

@jit
def hazard(r, y, v):
    """The capture hazard of rule ``r`` alone (tests)."""
    if r < 0:
        return 0.0
    return rhs(laws_cap_source[r], r, y, v)[1]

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
    A second step is taken only when the first residual is large.
    """
    Jp = math.exp(two_d * logJ)  # J**(2/d): independent of y, off the critical path
    for _it in range(3):
        if kinds[c] == 2:
            P = Ep
            dP = 0.0
        else:
            q, dq = level_terms(c, y)
            P = Jp * q
            dP = Jp * dq
        res = 0.5 * v * v + U(y) + P - E
        fy = dU(y) + dP
        g2 = fy * fy + v * v
        if g2 < 1e-300:
            break
        lam = res / g2
        y = y - lam * fy
        v = v - lam * v
        if abs(res) < 1e-9 * E:
            break
    return y, v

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
def step(c, r, logJ, Ep, y, v, H, h, proj):
    a1, _ = rhs(c, -1, y, v)
    y2 = y + 0.5 * h * v
    v2 = v + 0.5 * h * a1
    a2, _ = rhs(c, -1, y2, v2)
    y3 = y + 0.5 * h * v2
    v3 = v + 0.5 * h * a2
    a3, _ = rhs(c, -1, y3, v3)
    y4 = y + h * v3
    v4 = v + h * a3
    a4, _ = rhs(c, -1, y4, v4)
    yn = y + h / 6.0 * (v + 2.0 * v2 + 2.0 * v3 + v4)
    vn = v + h / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4)
    if proj:
        yn, vn = project(c, logJ, Ep, yn, vn)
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
def segment_drift(c, logJ, Ep, y, v, diag):
    """Update the running maxima of the relative drift of ``J`` and of ``H``."""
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

@jit
def split(stage, y, s):
    """Draw a component of ``stage`` with probability proportional to its volume."""
    total = 0.0
    for j in range(stage_comp.shape[1]):
        cj = stage_comp[stage, j]
        if cj >= 0:
            total += volume(cj, y)
    s, u = splitmix_next(s)
    u *= total
    acc = 0.0
    last = -1
    for j in range(stage_comp.shape[1]):
        cj = stage_comp[stage, j]
        if cj >= 0:
            last = cj
            acc += volume(cj, y)
            if u < acc:
                return cj, s
    return last, s

@jit
def member(i, fs, ist, rng, t_start, t_out, dt, proj, oy, ov, oep, oc, count, diag):
    y = fs[i, Y]
    v = fs[i, V]
    Ep = fs[i, EP]
    logJ = fs[i, LOGJ]
    H = fs[i, HAZ]
    theta = fs[i, THETA]
    label = fs[i, LABEL]
    offset = fs[i, OFFSET]
    c = ist[i, COMP]
    stage = ist[i, STAGE]
    cycle = ist[i, CYCLE]
    s = rng[i]
    dg = diag[i]
    fresh = False  # trapped at the start of the coming step by a capture there
    t = t_start
    n_out = len(t_out)
    j = 0
    while j < n_out and t_out[j] < t:
        j += 1
    while j < n_out:
        if t_out[j] <= t:
            oy[i, j] = y
            ov[i, j] = v
            oep[i, j] = Ep if kinds[c] == 2 else E - 0.5 * v * v - U(y)
            oc[i, j] = c
            j += 1
            continue
        t_target = t_out[j]
        t_bound = np.inf
        if has_schedule:
            t_bound = (cycle + cum[stage + 1]) * period - offset
            if t_bound < t_target:
                t_target = t_bound
        r = cap_rule[c] if kinds[c] == 1 else -1
        rc = rel_ctrl[c] if kinds[c] == 2 else -1
        remaining = t_target - t
        land = remaining <= 1.000001 * dt
        h = remaining if land else dt
        if h > 0.0:
            yn, vn, Hn = step(c, r, logJ, Ep, y, v, H, h, proj)
            count[i, N_STEP] += 1
            ev = 0
            h_hi = h
            if r >= 0 and Hn >= theta:
                ev = 1
            elif rc >= 0 and control(rc, yn) >= label:
                w_start = control(rc, y)
                if w_start < label:
                    ev = 2
                elif fresh:
                    # captured at the start of this step with w falling, and w is
                    # back at its capture value by the end: a return inside the step
                    ev = 2
                    count[i, N_QUICK_RETURN] += 1
            elif rc >= 0 and v * vn < 0.0 and control(rc, y) < label:
                # w may peak inside the step, at the bar's turning point: where a
                # trapped orbit's largest w is, so labels just below it sit there
                st, yt = turning_point(y, v, yn, vn, h)
                if st > 0.0 and control(rc, yt) >= label:
                    # bracket on the integrated path itself (the cubic only hinted)
                    ys, _, _ = step(c, r, logJ, Ep, y, v, H, st * h, proj)
                    if control(rc, ys) >= label:
                        ev = 2
                        h_hi = st * h
                        count[i, N_TURNING_RETURN] += 1
            fresh = False
            if ev != 0:
                if h_hi < h:
                    yn, _, Hn = step(c, r, logJ, Ep, y, v, H, h_hi, proj)
                f_hi = (Hn - theta) if ev == 1 else control(rc, yn) - label
                hs, ok = locate(ev, c, r, logJ, Ep, y, v, H, h_hi, f_hi, theta, label, rc,
                                proj)
                if not ok:
                    count[i, N_EVENT_FAIL] += 1
                if hs > 0.0:
                    y, v, H = step(c, r, logJ, Ep, y, v, H, hs, proj)
                t += hs
                segment_drift(c, logJ, Ep, y, v, dg)
                if ev == 1:
                    # capture: E_p frozen, bar moves freely until w returns here
                    Ep = E - 0.5 * v * v - U(y)
                    label = control(r, y)
                    fresh = True
                    c = cap_target[r]
                    count[i, N_CAPTURE] += 1
                    if dg[D_FIRST_CAPTURE] < 0.0:
                        dg[D_FIRST_CAPTURE] = t
                    mm = abs(H - theta)
                    if mm > dg[D_CAPTURE_MISMATCH]:
                        dg[D_CAPTURE_MISMATCH] = mm
                else:
                    mm = abs(control(rc, y) - label)
                    if mm > dg[D_RELEASE_MISMATCH]:
                        dg[D_RELEASE_MISMATCH] = mm
                    c = rel_target[c]
                    logJ = log_invariant(c, Ep, y)
                    H = 0.0
                    s, u = splitmix_next(s)
                    theta = -math.log1p(-u)
                    count[i, N_RELEASE] += 1
                continue
            y, v, H = yn, vn, Hn
            t = t_target if land else t + h
        if land and has_schedule and t_target == t_bound:
            segment_drift(c, logJ, Ep, y, v, dg)
            stage += 1
            if stage == n_stage:
                stage = 0
                cycle += 1
            if kinds[c] != 2:
                Ep = E - 0.5 * v * v - U(y)
            c, s = split(stage, y, s)
            logJ = log_invariant(c, Ep, y)
            count[i, N_SPLIT] += 1
    segment_drift(c, logJ, Ep, y, v, dg)
    if kinds[c] != 2:
        Ep = E - 0.5 * v * v - U(y)
    fs[i, Y] = y
    fs[i, V] = v
    fs[i, EP] = Ep
    fs[i, LOGJ] = logJ
    fs[i, HAZ] = H
    fs[i, THETA] = theta
    fs[i, LABEL] = label
    ist[i, COMP] = c
    ist[i, STAGE] = stage
    ist[i, CYCLE] = cycle
    rng[i] = s

@jit(parallel=True)
def advance(fs, ist, rng, t_start, t_out, dt, proj, oy, ov, oep, oc, count, diag):
    """Advance every member from ``t_start`` through ``t_out``; state updated in place."""
    n = fs.shape[0]
    for i in numba.prange(n):
        # one index type: prange's is uint64 inside the parallel loop and int64 when typed
        # first, and each compiled the whole member loop (measured: a second, 6 s compile of
        # member in a cold `slowfast model rob`)
        member(np.int64(i), fs, ist, rng, t_start, t_out, dt, proj, oy, ov, oep, oc, count, diag)
