"""Template of the model kernel: one member loop, compiled per system and slow law.

:func:`slowfast.model._kernels.build_kernel` binds ``laws`` below to the system's generated
laws module (:func:`slowfast.symbolic.numeric.compile_laws`) and ``slow`` to a bound slow
law (:mod:`.slow_springy`, :mod:`.slow_prescribed`) with :func:`slowfast.cache.specialise`,
so numba compiles both into these loops and caches the result. Not imported directly.

Written once here: the component and its invariant ``J``, the rule tables, scheduled
splits, capture (``E_p`` frozen, the label ``w(y)``) and release (``J`` from ``E_p``
there, a new Exp(1) threshold), the splitmix64 stream, the samples and the loop over a range
of members. The slow law supplies, as jitted functions of its module (``e`` the fast
energy variable, ``E_p`` or ``ln E_p``):

* ``load(row, t, law)`` / ``store(row, y, v, e)``: its columns of a member's float state;
* ``record(rec, i, j, t_j, c, logJ, e, y, v, law)``: what sample ``j`` holds;
* ``energy(c, logJ, e, y, v)``: ``e`` of the current state (trapped: frozen) and
  ``log_invariant(c, e, y)``: ``ln J`` of component ``c`` there;
* ``segment_end(c, logJ, e, y, v, diag)``: its checks where a segment ends;
* ``advance(c, r, rc, logJ, e, y, v, H, theta, label, fresh, t, t_target, law)``: one
  move towards ``t_target`` (a sample time or a stage boundary), returning ``(event, t,
  y, v, H, reached, fresh, converged, f, moved, note)`` as :func:`.slow_springy.advance`
  documents. It takes no arrays but those in ``law``, which the template hands it as
  views without a reference count (:func:`._kernels.borrowed`).

``law`` is the slow law's run-time arguments (a tuple) and ``rec`` the tuple of sample
arrays it writes.
"""

from __future__ import annotations

import math

import laws  # slowfast: bind
import numpy as np
import slow  # slowfast: bind

from slowfast.cache import jit
from slowfast.model._kernels import (
    COMP,
    CYCLE,
    D_CAPTURE_MISMATCH,
    D_FIRST_CAPTURE,
    D_FIRST_RELEASE,
    D_RELEASE_MISMATCH,
    HAZ,
    LABEL,
    LOGJ,
    N_ADVANCE,
    N_CAPTURE,
    N_EVENT_FAIL,
    N_RELEASE,
    N_SPLIT,
    OFFSET,
    STAGE,
    THETA,
    borrowed,
    splitmix_next,
)

META = laws.META
volume = laws.volume
control = laws.control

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
# per trapped component: (leaky target, capture rule providing its control)
rel_target = np.full(n_comp, -1, dtype=np.int64)
rel_ctrl = np.full(n_comp, -1, dtype=np.int64)
for _src, _tgt in zip(META["release_source"], META["release_target"], strict=True):
    rel_target[_src] = _tgt
    rel_ctrl[_src] = cap_rule[_tgt]


@jit
def split(stage, y, s):
    """Draw a component of ``stage`` with probability proportional to its volume at ``y``."""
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
def member(i, fs, ist, rng, t_start, t_out, law, rec, oc, count, diag):
    logJ = fs[i, LOGJ]
    H = fs[i, HAZ]
    theta = fs[i, THETA]
    label = fs[i, LABEL]
    offset = fs[i, OFFSET]
    c = ist[i, COMP]
    stage = ist[i, STAGE]
    cycle = ist[i, CYCLE]
    s = rng[i]
    cnt = count[i]
    dg = diag[i]
    # the law's and the samples' arrays reach functions inlined into the loop below:
    # views without a reference count (the caller holds the arrays)
    law = borrowed(law)
    rec = borrowed(rec)
    y, v, e = slow.load(fs[i], t_start, law)
    fresh = False  # captured at t, by the event that ended the last move
    t = t_start
    n_out = len(t_out)
    j = 0
    while j < n_out and t_out[j] < t:
        j += 1
    while True:
        while j < n_out and t_out[j] <= t:
            slow.record(rec, i, j, t_out[j], c, logJ, e, y, v, law)
            oc[i, j] = c
            j += 1
        if j == n_out:
            break
        t_target = t_out[j]
        bound = False
        if has_schedule:
            t_bound = (cycle + cum[stage + 1]) * period - offset
            if t_bound <= t_target:
                t_target = t_bound
                bound = True
        r = cap_rule[c] if kinds[c] == 1 else -1
        rc = rel_ctrl[c] if kinds[c] == 2 else -1
        ev, t, y, v, H, reached, fresh, ok, f, moved, note = slow.advance(
            c, r, rc, logJ, e, y, v, H, theta, label, fresh, t, t_target, law)
        cnt[N_ADVANCE] += moved
        if note >= 0:
            cnt[note] += 1
        if ev != 0:
            if not ok:
                cnt[N_EVENT_FAIL] += 1
            slow.segment_end(c, logJ, e, y, v, dg)
            if ev == 1:
                # capture: E_p frozen until w returns to its value here
                e = slow.energy(c, logJ, e, y, v)
                label = control(r, y)
                fresh = True
                c = cap_target[r]
                cnt[N_CAPTURE] += 1
                if dg[D_FIRST_CAPTURE] < 0.0:
                    dg[D_FIRST_CAPTURE] = t
                if abs(f) > dg[D_CAPTURE_MISMATCH]:
                    dg[D_CAPTURE_MISMATCH] = abs(f)
            else:
                if abs(f) > dg[D_RELEASE_MISMATCH]:
                    dg[D_RELEASE_MISMATCH] = abs(f)
                c = rel_target[c]
                logJ = slow.log_invariant(c, e, y)
                H = 0.0
                s, u = splitmix_next(s)
                theta = -math.log1p(-u)
                cnt[N_RELEASE] += 1
                if dg[D_FIRST_RELEASE] < 0.0:
                    dg[D_FIRST_RELEASE] = t
            continue
        if reached and bound:
            slow.segment_end(c, logJ, e, y, v, dg)
            e = slow.energy(c, logJ, e, y, v)
            stage += 1
            if stage == n_stage:
                stage = 0
                cycle += 1
            c, s = split(stage, y, s)
            logJ = slow.log_invariant(c, e, y)
            cnt[N_SPLIT] += 1
    slow.segment_end(c, logJ, e, y, v, dg)
    e = slow.energy(c, logJ, e, y, v)
    slow.store(fs[i], y, v, e)
    fs[i, LOGJ] = logJ
    fs[i, HAZ] = H
    fs[i, THETA] = theta
    fs[i, LABEL] = label
    ist[i, COMP] = c
    ist[i, STAGE] = stage
    ist[i, CYCLE] = cycle
    rng[i] = s


@jit(nogil=True)
def advance(lo, hi, fs, ist, rng, t_start, t_out, law, rec, oc, count, diag):
    """Advance members ``lo .. hi - 1`` from ``t_start`` through ``t_out`` (state updated
    in place), writing the slow law's samples into ``rec`` and the component into ``oc``;
    ranges run on threads side by side (:func:`slowfast.threads.run_members`)."""
    for i in range(lo, hi):
        member(i, fs, ist, rng, t_start, t_out, law, rec, oc, count, diag)
