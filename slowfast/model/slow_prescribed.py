"""Slow law of the model kernel: the prescribed path ``y = y(t)`` (the driven regime).

A template bound to a system's laws module (``laws``) and to the prescribed motion's
generated module (``motion``, :meth:`slowfast.driven.motion.PrescribedMotion.module`), then
into :mod:`.kernel_template` as its ``slow`` module by :func:`._kernels.build_kernel`; it
is not imported directly.

In an ergodic or leaky component ``J`` is fixed and ``ln E_p(t) = (2/d) (ln J - ln
G_c(y(t)))``; a trapped member keeps its ``E_p``. A member's slow state, and what a sample
records, is ``ln E_p`` (:data:`._kernels.ENERGY`). A member moves through *pieces* of time
between consecutive ``breaks`` (where ``y(t)`` turns and where it crosses a ``y`` at which
a control ``w(y)`` turns, computed once per motion in Python), also ended at stage
boundaries and sample times, so on a piece ``y(t)`` and every ``w(y(t))`` are monotone.
On a piece a leaky member's hazard is the difference of the tabulated ``R+``/``R-`` at its
ends, and a trapped member is released there exactly when ``w`` at its end reaches the
label; either event is located by Illinois on ``t``, so every event is exact in time to
round-off whatever the sample spacing.
"""

from __future__ import annotations

import math

import laws  # slowfast: bind
import motion  # slowfast: bind
import numpy as np

from slowfast.cache import jit
from slowfast.model._kernels import ENERGY, contract, law_constants

META = laws.META
logG = laws.logG
cap_int = laws.capture_integrals
control = laws.control
y_of_t = motion.y_of_t

two_d, half_d, kinds = law_constants(META)


@jit
def next_break(t, breaks, mperiod):
    """The first break time after ``t``: ``breaks`` in ``[0, mperiod)`` repeat with the
    motion's period (``mperiod > 0``), else they are absolute times (``inf`` past the last)."""
    n = len(breaks)
    if mperiod <= 0.0:
        j = np.searchsorted(breaks, t, side="right")
        return breaks[j] if j < n else np.inf
    if n == 0:
        return (math.floor(t / mperiod) + 1.0) * mperiod
    k = math.floor(t / mperiod)
    j = np.searchsorted(breaks, t - k * mperiod, side="right")
    for _ in range(n + 2):
        if j >= n:
            j -= n
            k += 1.0
        tb = k * mperiod + breaks[j]
        if tb > t:
            return tb
        j += 1
    return (k + 1.0) * mperiod + breaks[0]


@jit
def path_hazard(r, ya, yb):
    """Capture hazard of rule ``r`` along a monotone stretch of ``y`` from ``ya`` to ``yb``."""
    p0, m0 = cap_int(r, ya)
    p1, m1 = cap_int(r, yb)
    return max(0.0, p1 - p0) + max(0.0, m0 - m1)


@jit
def event_value(kind, r, ya, t, H, theta, label, mp):
    """Capture (kind 1): accumulated hazard minus threshold; release (2): ``w - label``."""
    if kind == 1:
        return H + path_hazard(r, ya, y_of_t(t, mp)) - theta
    return control(r, y_of_t(t, mp)) - label


@jit
def locate(kind, r, ta, ya, tb, H, theta, label, mp):
    """Smallest ``t`` in ``(ta, tb]`` where the event function (monotone on the piece)
    reaches 0 (Illinois regula falsi); ``(t, converged)``."""
    lo, hi = ta, tb
    f_lo = event_value(kind, r, ya, lo, H, theta, label, mp)
    if f_lo >= 0.0:
        return ta, True
    f_hi = event_value(kind, r, ya, hi, H, theta, label, mp)
    side = 0
    for _ in range(200):
        if hi - lo <= 4e-16 * max(abs(hi), 1.0):
            return hi, True
        m = hi - f_hi * (hi - lo) / (f_hi - f_lo)
        if not (lo < m < hi):
            m = 0.5 * (lo + hi)
        f_m = event_value(kind, r, ya, m, H, theta, label, mp)
        if f_m >= 0.0:
            hi, f_hi = m, f_m
            if side == 1:
                f_lo *= 0.5
            side = 1
            if f_m == 0.0:
                return hi, True
        else:
            lo, f_lo = m, f_m
            if side == -1:
                f_hi *= 0.5
            side = -1
    return hi, False


@contract
def energy(c, logJ, lnEp, y, v):
    """``ln E_p`` at ``y`` on the member's invariant (trapped: the frozen value)."""
    if kinds[c] == 2:
        return lnEp
    return two_d * (logJ - logG(c, y))


@contract
def log_invariant(c, lnEp, y):
    return half_d * lnEp + logG(c, y)


@contract
def segment_end(c, logJ, lnEp, y, v, diag):
    """Nothing to check: ``ln E_p`` follows the invariant exactly."""


@contract
def load(row, t, law):
    """``(y(t), 0, ln E_p)``: the path's position, no velocity state, the member's energy."""
    return y_of_t(t, law[2]), 0.0, row[ENERGY]


@contract
def store(row, y, v, lnEp):
    row[ENERGY] = lnEp


@contract
def record(rec, i, j, tj, c, logJ, lnEp, y, v, law):
    """Sample ``j`` of member ``i``: ``ln E_p`` at ``y(t_j)`` into ``rec = (oln,)``."""
    rec[0][i, j] = energy(c, logJ, lnEp, y_of_t(tj, law[2]), v)


@contract
def advance(c, r, rc, logJ, lnEp, y, v, H, theta, label, fresh, t, t_target, law):
    """One piece of the path towards ``t_target`` (``law = (breaks, period, mp)``), cut
    at an event located on the path; returns as :func:`slow_springy.advance` does."""
    breaks, mperiod, mp = law
    tb = t_target
    reached = True
    t_brk = next_break(t, breaks, mperiod)
    if t_brk < tb:
        tb = t_brk
        reached = False
    yb = y_of_t(tb, mp)
    if r >= 0:
        dH = path_hazard(r, y, yb)
        if H + dH >= theta:
            # kinds as int64, not literals: a literal kind would compile locate and
            # event_value (the whole capture law inlined) once per kind
            te, ok = locate(np.int64(1), r, t, y, tb, H, theta, label, mp)
            ye = y_of_t(te, mp)
            return 1, te, ye, v, H, False, False, ok, H + path_hazard(r, y, ye) - theta, 1, -1
        H += dH
    elif rc >= 0 and control(rc, yb) >= label:
        te, ok = locate(np.int64(2), rc, t, y, tb, H, theta, label, mp)
        ye = y_of_t(te, mp)
        return 2, te, ye, v, H, False, False, ok, control(rc, ye) - label, 1, -1
    return 0, tb, yb, v, H, reached, False, True, 0.0, 1, -1
