"""Lane hooks of the ROB's ``rob`` kernel (a template: bound with the scalar hooks ``kernel``
and the lane width ``width``).

Bound by :func:`slowfast.direct.lanes.compile_lanes` into the lanes driver
(:mod:`slowfast.direct.lanes.loop`); never imported as itself. The block holds the
scalar kernel's whole state (``Motion``, ``RobState``, ``Member``), so :func:`load` and
:func:`store` lose nothing.

:func:`step` does, for every lane at once, nearly all of the ROB's events: beside the
bar, not sticking, a fast particle's next bar collision (the wall bounce on the way
folded in), the scalar ``next_event`` + ``apply`` of that case with every branch a
select. The collision law is :func:`~slowfast.direct.toolkit.bar_hit_rounded`; the
return-leg search runs :data:`ITERS` iterations of
:func:`slowfast.direct.lanes.block.root_iter`. Any other event (horizontal, sticking, a
catch-up or longer search, a sample, the event limit) is flagged and left to the scalar
hooks.
"""

import kernel  # slowfast: bind
import width  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct import toolkit as tk
from slowfast.direct.lanes import block as bk
from slowfast.direct.lanes.block import INF

K = width.K
#: root-search iterations the step runs (a fast particle's collision takes 2)
ITERS = bk.ITERS

_hook = jit(fastmath={"contract"}, error_model="numpy", inline="always")
_step = jit(fastmath={"contract"}, error_model="numpy")

(T, Y_, V_, X, YP, VX, VY, STUCK, SKIP, TH, HK, INBAR, SIDE, LEGB, LEGF, SAFE,
 E0, E2, M2, M3, A) = range(bk.N_DRIVER, bk.N_DRIVER + 21)
#: fields of the block (driver's and the kernel's)
NF = bk.N_DRIVER + 21


@_hook
def store(tab, run, mem, P, S, B, j):
    """Write member state ``(mem, P, S)`` into lane ``j``."""
    bk.store_motion(P, B, T, K, j)  # t_ref is t (the bar is kept at the current time)
    B[TH * K + j] = S.th
    B[HK * K + j] = S.hk
    B[INBAR * K + j] = 1.0 if S.in_bar else 0.0
    B[SIDE * K + j] = S.side
    B[LEGB * K + j] = S.leg_bar
    B[LEGF * K + j] = S.leg_free
    B[SAFE * K + j] = 1.0 if S.safe else 0.0
    bk.store_member(mem, B, E0, K, j)


@_hook
def load(tab, run, B, j):
    """Lane ``j``'s member state ``(mem, P, S)``."""
    P = bk.load_motion(B, T, K, j, B[T * K + j])
    S = kernel.RobState(B[TH * K + j], int(B[HK * K + j]), B[INBAR * K + j] != 0.0,
                        B[SIDE * K + j], B[LEGB * K + j], B[LEGF * K + j],
                        B[SAFE * K + j] != 0.0)
    return bk.load_member(B, E0, K, j), P, S


@_step
def step(tab, run, B):
    """One bar collision of every lane that is in the common case (module docstring)."""
    width.prefer_vectors()
    k = run.k
    rest = tab.rest
    ybot = tab.ybot
    ytop = tab.ytop
    m = run.m
    cm = run.cm
    stick_dt = run.stick_dt
    frozen = run.frozen
    max_ev = run.max_events
    for j in range(K):
        t = B[T * K + j]
        Y = B[Y_ * K + j]
        V = B[V_ * K + j]
        yp = B[YP * K + j]
        vy = B[VY * K + j]
        side = B[SIDE * K + j]
        skip = B[SKIP * K + j] != 0.0
        E2max = B[E2 * K + j]
        tg = B[bk.F_TG * K + j]
        nev = B[bk.F_NEV * K + j]
        miny = B[bk.F_MINY * K + j]
        ok = ((B[bk.F_LIVE * K + j] != 0.0) & (B[INBAR * K + j] != 0.0)
              & (B[STUCK * K + j] == 0.0))
        # ---------------------------------------------- next_event, the common case
        te = B[TH * K + j] - t
        Zw = (ytop - rest) if side > 0.0 else (rest - ybot)
        z = side * (yp - rest)
        w = side * vy
        away = w > 0.0
        tw_a = (Zw - z) / w
        t_w = tw_a if away else INF
        ok = ok & (not (away & (not skip) & (w * w <= E2max)))  # a catch-up search
        ok = ok & (not (away & (not (t_w < te))))  # the wall comes after the horizontal event
        ok = ok & (away | (not skip))  # no search at all
        alpha = (2.0 * Zw - z) if away else z
        beta = -w if away else w
        gamma = -side
        t0 = t_w if (away & (B[SAFE * K + j] == 0.0)) else 0.0
        ag = abs(gamma)
        Mg = ag * B[M2 * K + j]
        M3g = ag * B[M3 * K + j]
        done, tb, Ys, Vs, it, out = bk.root_search(Y, V, k, t0, False, alpha, beta, gamma,
                                                   Mg, M3g, te)
        ok = ok & done & (not out) & (tb < te) & (t + tb < tg) & (not (nev + 1.0 > max_ev))
        # ---------------------------------------------- apply: the bar, the wall on the way
        t_n = t + tb
        yp_n = rest + Ys
        wallhit = t_w <= tb
        vy1 = -vy if wallhit else vy
        if wallhit & (side < 0.0) & (ybot < miny):
            miny = ybot
        vy2, V2, hit, sticks = tk.bar_hit_rounded(vy1, Vs, Ys, side, k, m, cm, stick_dt,
                                                  frozen)
        # an impulse the scalar hooks round without bias (tk.impulse): theirs
        ok = ok & (not sticks) & (not (hit & (abs(cm * (vy1 - Vs)) < tk.DITHER * abs(Vs))))
        if yp_n < miny:
            miny = yp_n
        # ---------------------------------------------- commit where ok
        B[bk.F_OK * K + j] = 1.0 if ok else 0.0
        B[T * K + j] = t_n if ok else t
        B[Y_ * K + j] = Ys if ok else Y
        B[V_ * K + j] = V2 if ok else V
        B[YP * K + j] = yp_n if ok else yp
        B[VY * K + j] = vy2 if ok else vy
        B[SKIP * K + j] = 0.0 if ok else B[SKIP * K + j]
        B[bk.F_MINY * K + j] = miny if ok else B[bk.F_MINY * K + j]
        one = 1.0 if ok else 0.0
        B[bk.F_NEV * K + j] = nev + one
        B[bk.F_LANE_EV * K + j] += one
        B[bk.F_BAR * K + j] += one if hit else 0.0
        B[bk.F_WALL * K + j] += one if wallhit else 0.0
        B[bk.F_ITERS * K + j] += it if ok else 0.0
