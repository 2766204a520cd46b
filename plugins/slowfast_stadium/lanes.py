"""Lane hooks of the ``stem-cap`` kernel (stadium, mushroom): a template bound with the
scalar hooks ``kernel``, the table's module ``table`` and the lane width ``width``.

Bound by :func:`slowfast.direct.lanes.compile_lanes` into the lanes driver; never
imported as itself. The block holds the scalar kernel's whole state (``Motion``, its
``State`` and the ``Member``).

:func:`step` does every lane's next boundary event when it is a common one (an arc
bounce, the closed throat, a stem wall or the bar, also through the open throat into
the other piece): the scalar ``next_event`` + ``apply`` with every branch a select and
the same functions. Both pieces' candidate times are computed for every lane and the
lane's own picked by a masked minimum; the bar's search runs :data:`ITERS` iterations of
:func:`slowfast.direct.lanes.block.root_iter`. A lane leaves for the scalar hooks for
sticking, a corner repair, a particle at rest, a bar rotation beyond ``k dt^2 = 5e-3``,
a longer or square-root search, the bar's end clamp, a sample or the event limit.
"""

import kernel  # slowfast: bind
import table  # slowfast: bind
import width  # slowfast: bind

from slowfast.cache import jit
from slowfast.direct import toolkit as tk
from slowfast.direct.lanes import block as bk
from slowfast.direct.lanes.block import INF
from slowfast.direct.toolkit import EV_ARC, EV_BAR, EV_GAP, EV_NONE, EV_SEG
from slowfast.direct.toolkit.obstacles import segment
from slowfast.direct.toolkit.obstacles.arc import reflect_circle

K = width.K
#: root-search iterations the step runs
ITERS = bk.ITERS
#: the scalar hooks' corner distance
CORNER = 1e-12

_hook = jit(fastmath={"contract"}, error_model="numpy", inline="always")
_step = jit(fastmath={"contract"}, error_model="numpy")

(T, Y_, V_, X, YP, VX, VY, STUCK, SKIP, TREF, CAP, A2, INVA, VBAR,
 E0, E2, M2, M3, AR) = range(bk.N_DRIVER, bk.N_DRIVER + 19)
#: fields of the block (driver's and the kernel's)
NF = bk.N_DRIVER + 19


@_hook
def store(tab, run, mem, P, S, B, j):
    """Write member state ``(mem, P, S)`` into lane ``j``."""
    bk.store_motion(P, B, T, K, j)
    B[TREF * K + j] = P.t_ref
    B[CAP * K + j] = 1.0 if S.cap else 0.0
    B[A2 * K + j] = S.a
    B[INVA * K + j] = S.inv_a
    B[VBAR * K + j] = S.vbar
    bk.store_member(mem, B, E0, K, j)


@_hook
def load(tab, run, B, j):
    """Lane ``j``'s member state ``(mem, P, S)``."""
    P = bk.load_motion(B, T, K, j, B[TREF * K + j])
    S = kernel.State(B[CAP * K + j] != 0.0, B[A2 * K + j], B[INVA * K + j], B[VBAR * K + j])
    return bk.load_member(B, E0, K, j), P, S


@_step
def step(tab, run, B):
    """One boundary event of every lane that is in a common case (module docstring)."""
    width.prefer_vectors()
    k = run.k
    m = run.m
    cm = run.cm
    stick_dt = run.stick_dt
    frozen = run.frozen
    max_ev = run.max_events
    cx = tab.cx
    cy = tab.cy
    r = tab.r
    r2 = tab.r * tab.r
    gc = tab.gc
    has_gap = tab.has_gap
    rest = tab.rest
    w0 = tab.w0
    w1 = tab.w1
    segs = table.SEGS
    n0x, n0y, a0x, a0y = segs[w0].nx, segs[w0].ny, segs[w0].ax, segs[w0].ay
    n1x, n1y, a1x, a1y = segs[w1].nx, segs[w1].ny, segs[w1].ax, segs[w1].ay
    for j in range(K):
        t = B[T * K + j]
        t_ref = B[TREF * K + j]
        Y = B[Y_ * K + j]
        V = B[V_ * K + j]
        x = B[X * K + j]
        yp = B[YP * K + j]
        vx = B[VX * K + j]
        vy = B[VY * K + j]
        skip = B[SKIP * K + j] != 0.0
        cap = B[CAP * K + j] != 0.0
        a = B[A2 * K + j]
        inv_a = B[INVA * K + j]
        vbar = B[VBAR * K + j]
        E2max = B[E2 * K + j]
        reach = B[AR * K + j]
        tg = B[bk.F_TG * K + j]
        nev = B[bk.F_NEV * K + j]
        miny = B[bk.F_MINY * K + j]
        ok = ((B[bk.F_LIVE * K + j] != 0.0) & (B[STUCK * K + j] == 0.0)
              & ((a > 0.0) | (not cap)))
        # ---------------------------------------------- next_event
        tl = INF  # reaching the diameter
        tlq = max(0.0, (cy - yp) / vy)
        if (cap != (vy > 0.0)) & (vy != 0.0):
            tl = tlq
        ta = kernel.arc_exit(x - cx, yp - cy, vx, vy, a, inv_a, r2)
        # on the arc and moving out (a creeping particle): the scalar hooks put it back
        ok = ok & (not (cap & (ta == INF)))
        # the stem's boundary: from the diameter on (coming down from the cap) or up to it
        t_from = tl if cap else 0.0
        t_until = INF if cap else tl
        tw = segment.time(segs, w0, x, yp, vx, vy)
        tw1 = segment.time(segs, w1, x, yp, vx, vy)
        first_w0 = not (tw1 < tw)
        if tw1 < tw:
            tw = tw1
        t_lim = min(tw, t_until)
        s_seg = tw < t_until
        t_s = tw if s_seg else INF
        z0 = yp - rest
        z_low = z0 if vy >= 0.0 else (z0 + vy * t_lim if t_lim < INF else -INF)
        search = (not skip) & (z_low <= reach) & (not ((vy > 0.0) & (vy * vy > E2max)))
        # the bar now (the scalar hooks advance it lazily, when a search needs it)
        Ya, Va, out_a = bk.lane_advance(Y, V, k, t - t_ref, False)
        fresh = t_ref != t
        Y0 = Ya if fresh else Y
        V0 = Va if fresh else V
        done, res, Ys, Vs, it, out = bk.root_search(Y0, V0, k, t_from, fresh & out_a, z0, vy,
                                                    -1.0, B[M2 * K + j], B[M3 * K + j], t_lim)
        s_bar = search & (res < t_s)
        s_ev = EV_BAR if s_bar else (EV_SEG if s_seg else EV_NONE)
        s_t = res if s_bar else t_s
        # after the stem search the bar is at t (if a search ran)
        Yss = Y0 if search else Y
        Vss = V0 if search else V
        tref_s = t if search else t_ref
        # the throat where the path meets the diameter: cap side with the bar as it is,
        # stem side after the stem's search
        Yt = Y if cap else Yss
        Vt = V if cap else Vss
        trt = t_ref if cap else tref_s
        Yl, _, out_l = bk.lane_advance(Yt, Vt, k, t + tl - trt, False)
        closed = has_gap & (abs(x + vx * tl - gc) >= table.half_width(Yl))
        # choose
        arc_first = ta <= tl
        to_stem = cap & (not arc_first) & (not closed)  # down through the open throat
        throat_cap = cap & (not arc_first)
        throat_stem = (not cap) & (s_ev == EV_NONE) & (tl < INF)
        use_stem = to_stem | (not cap)
        crossed = to_stem | (throat_stem & (not closed))
        if cap:
            kind = EV_ARC if arc_first else (EV_GAP if closed else s_ev)
            t_ev = ta if arc_first else (tl if closed else s_t)
        else:
            kind = s_ev
            t_ev = s_t
            if throat_stem:
                kind = EV_GAP if closed else EV_ARC
                t_ev = tl if closed else max(tl, ta)
        ok = ok & (not ((throat_cap | throat_stem) & has_gap & out_l))
        ok = ok & (not (use_stem & search & ((not done) | out)))
        ok = ok & (kind != EV_NONE)
        # the bar state next_event leaves (the stem's search moved it to t)
        Y1 = Yss if use_stem else Y
        V1 = Vss if use_stem else V
        tref1 = tref_s if use_stem else t_ref
        iters = it if (use_stem & search) else 0.0
        # ---------------------------------------------- apply
        t_n = t + t_ev
        x_n = x + vx * t_ev
        is_bar = kind == EV_BAR
        Y2 = Ys if is_bar else Y1
        V2 = Vs if is_bar else V1
        tref2 = t_n if is_bar else tref1
        yp_n = yp + vy * t_ev
        cap_n = (not cap) if crossed else cap
        # a wall (both: the lane's own is selected)
        vx_0, vy_0 = segment.reflect(segs, w0, x_n, yp_n, vx, vy)
        vx_1, vy_1 = segment.reflect(segs, w1, x_n, yp_n, vx, vy)
        vx_w = vx_0 if first_w0 else vx_1
        vy_w = vy_0 if first_w0 else vy_1
        # the arc
        vx_a, vy_a = reflect_circle(cx, cy, x_n, yp_n, vx, vy)
        # the bar
        yp_b = rest + Y2
        vy_b, V_b, hit, sticks = tk.bar_hit_rounded(vy, V2, Y2, 1.0, k, m, cm, stick_dt,
                                                    frozen)
        # an impulse the scalar hooks round without bias: theirs
        sticks = sticks | (hit & (abs(cm * (vy - V2)) < tk.DITHER * abs(V2)))
        a_b = vx * vx + vy_b * vy_b
        inv_b = 1.0 / a_b if a_b > 0.0 else 0.0
        d0 = n0x * (x_n - a0x) + n0y * (yp_b - a0y)
        d1 = n1x * (x_n - a1x) + n1y * (yp_b - a1y)
        is_seg = kind == EV_SEG
        is_arc = kind == EV_ARC
        is_gap = kind == EV_GAP
        repair = ((is_seg & (yp_n - cy > -CORNER)) | (is_arc & (yp_n - cy < CORNER))
                  | (is_gap & (abs(x_n - cx) > r * (1.0 - CORNER)))
                  | (is_bar & ((d0 < CORNER) | (d1 < CORNER))))
        ok = ok & (not repair) & (not (is_bar & sticks))
        vx_n = vx_w if is_seg else (vx_a if is_arc else vx)
        vy_n = vy
        if is_seg:
            vy_n = vy_w
        if is_arc:
            vy_n = vy_a
        if is_gap:
            vy_n = -vy
        if is_bar:
            vy_n = vy_b
        if is_gap:
            yp_n = cy
        if is_bar:
            yp_n = yp_b
            V2 = V_b
        a_n = a_b if is_bar else a
        inv_n = inv_b if is_bar else inv_a
        skip_n = skip & is_bar
        # round-off at the bar's ends may leave the particle a hair below it
        low = (not cap_n) & (yp_n - rest - Y2 <= vbar * (t_n - tref2) + CORNER)
        # (the bar then needs advancing: rare, 0.1 % of the mushroom's events, so scalar)
        ok = ok & (not (low & (tref2 != t_n)))
        Y3 = Y2
        V3 = V2
        tref3 = tref2
        g = yp_n - rest - Y3
        viol = B[bk.F_VIOL * K + j]
        if low & (g < 0.0):
            if -g > viol:
                viol = -g
            yp_n = rest + Y3
        if yp_n < miny:
            miny = yp_n
        ok = ok & (t_n < tg) & (not (nev + 1.0 > max_ev))
        # ---------------------------------------------- commit where ok
        B[bk.F_OK * K + j] = 1.0 if ok else 0.0
        B[T * K + j] = t_n if ok else t
        B[TREF * K + j] = tref3 if ok else t_ref
        B[Y_ * K + j] = Y3 if ok else Y
        B[V_ * K + j] = V3 if ok else V
        B[X * K + j] = x_n if ok else x
        B[YP * K + j] = yp_n if ok else yp
        B[VX * K + j] = vx_n if ok else vx
        B[VY * K + j] = vy_n if ok else vy
        B[SKIP * K + j] = (1.0 if skip_n else 0.0) if ok else B[SKIP * K + j]
        B[CAP * K + j] = (1.0 if cap_n else 0.0) if ok else B[CAP * K + j]
        B[A2 * K + j] = a_n if ok else a
        B[INVA * K + j] = inv_n if ok else inv_a
        B[bk.F_MINY * K + j] = miny if ok else B[bk.F_MINY * K + j]
        B[bk.F_VIOL * K + j] = viol if ok else B[bk.F_VIOL * K + j]
        one = 1.0 if ok else 0.0
        B[bk.F_NEV * K + j] = nev + one
        B[bk.F_LANE_EV * K + j] += one
        B[bk.F_BAR * K + j] += one if (is_bar & hit) else 0.0
        B[bk.F_WALL * K + j] += one if is_seg else 0.0
        B[bk.F_ARC * K + j] += one if is_arc else 0.0
        B[bk.F_GAP * K + j] += one if is_gap else 0.0
        B[bk.F_ITERS * K + j] += iters if ok else 0.0
