"""Stem-and-cap direct kernel: the generic kernel's contract, specialised to one shape.

The shape (checked by :func:`stem_cap_geometry`): a half-disk *cap* of radius ``r``
above its diameter (the line ``y = c_y``), and below it a *stem* bounded by two
straight walls that start at the ends of the diameter, with a one-sided bar as
its floor that spans the whole stem. The diameter may carry a sliding gap (the
mushroom's throat: a wall along the diameter that leaves ``|x - c_x| < w(y_b)``
open); without one it is open everywhere (the stadium). Other segments are
allowed only below every height the bar can reach, so the particle never meets
them.

Why a second kernel: the generic loop tests every wall and arc after every
event and repairs corners after every event. Here the particle is in one of two
convex pieces, so each event needs only that piece's boundary:

* in the cap, the arc (one square root; the exit point is on the upper half
  whenever it comes before the diameter) or the diameter;
* in the stem, the two walls (one division each), the bar (the generic
  conservative root search, :func:`slowfast.direct._kernels.first_root_b`) or
  the diameter.

Passing through the open diameter is not an event: the straight path goes on
into the other piece, whose boundary is searched from the same starting point,
so one loop iteration still makes one boundary event. The piece the particle is
in is carried as state (flipped when a path crosses), not read from the sign of
``y - c_y``, so round-off at the diameter cannot put a particle in the wrong
piece. Corners are repaired only where they exist (the ends of the diameter and
the bar's ends on the walls), with the generic :func:`_relocate`.

Everything else is the generic kernel's (its module docstring): collision law,
sticking episodes (shared helpers), samples, counters and diagnostics. Short
runs from the same states make the same events and agree to round-off amplified
by the dynamics (tests).
"""

from __future__ import annotations

import math

import numba
import numpy as np

from slowfast.direct import _kernels as kern
from slowfast.direct.geometry import PackedTable
from slowfast.errors import ParameterError

_jit = kern._jit
INF = math.inf
EV_NONE, EV_SEG, EV_ARC, EV_GAP, EV_BAR = kern.EV_NONE, kern.EV_SEG, kern.EV_ARC, kern.EV_GAP, \
    kern.EV_BAR

# geo layout
G_K, G_REST, G_CX, G_CY, G_R, G_XMIN, G_XMAX, G_HASGAP, G_GC, G_WALL0, G_WALL1 = range(11)
N_GEO = 11
CORNER = 1e-12  # within this of a corner, the generic repair runs


@_jit
def arc_exit(qx, qy, vx, vy, a, inv_a, r2):
    """Time at which the line from ``q`` (relative to the centre) leaves the circle, or inf.

    The larger root of ``|q + v t|^2 = r^2`` in its cancellation-free form; the
    particle is inside the disk, or outside it on a path that enters (coming up the
    stem through the open diameter).
    """
    b = qx * vx + qy * vy
    c = qx * qx + qy * qy - r2
    disc = b * b - a * c
    if disc < 0.0:
        disc = 0.0  # a grazing path, rounded
    sq = math.sqrt(disc)
    if b <= 0.0:
        return (sq - b) * inv_a
    t = -c / (b + sq)
    return t if t > 0.0 else INF


@_jit
def throat_closed(hw, has_gap, dx, Y, V, k, dt):
    """Is the diameter a wall at offset ``dx`` from the gap's centre, ``dt`` after ``t_ref``?"""
    if not has_gap:
        return False
    Yl, _ = kern.advance_bar(Y, V, k, dt)
    return abs(dx) >= hw(Yl)


@_jit
def stem_event(segs, w0, w1, x, yp, vx, vy, rest, Y, V, t, t_ref, k, M2, M3, A, E2max,
               skip_bar, t_from, t_until):
    """First stem boundary event in ``[t_from, t_until)``: a wall or the bar.

    Returns ``(t, EV_SEG | EV_BAR | EV_NONE, wall, Y_b, V_b, Y, V, t_ref, iterations)``:
    the bar state at a bar collision, and the bar state carried to ``t`` if the search
    needed it. The bar is searched only if the path comes within its reach ``A`` of
    the rest line and it can meet the particle (the particle moves down, or is slow
    enough to be caught).
    """
    tw = kern.seg_time(segs, w0, x, yp, vx, vy)
    iw = w0
    tw1 = kern.seg_time(segs, w1, x, yp, vx, vy)
    if tw1 < tw:
        tw = tw1
        iw = w1
    t_lim = min(tw, t_until)
    ev = EV_SEG if tw < t_until else EV_NONE
    t_ev = tw if tw < t_until else INF
    Yb = 0.0
    Vb = 0.0
    it = 0
    z0 = yp - rest
    z_low = z0 if vy >= 0.0 else (z0 + vy * t_lim if t_lim < INF else -INF)  # path's lowest
    if not skip_bar and z_low <= A and not (vy > 0.0 and vy * vy > E2max):
        if t_ref != t:
            Y, V = kern.advance_bar(Y, V, k, t - t_ref)
            t_ref = t
        tb, Yb, Vb, it = kern.first_root_b(z0, vy, -1.0, Y, V, k, M2, M3, t_from, t_lim)
        if tb < t_ev:
            t_ev = tb
            ev = EV_BAR
    return t_ev, ev, iw, Yb, Vb, Y, V, t_ref, it


@_jit
def stem_cap_member(i, segs, arcs, geo, hw, opt, state0, t_grid, out, counts, diag):
    """Event loop of member ``i``; writes ``out[:, i, :]``, ``counts[i]``, ``diag[i]``."""
    k = geo[G_K]
    rest = geo[G_REST]
    cx = geo[G_CX]
    cy = geo[G_CY]
    r = geo[G_R]
    xmin = geo[G_XMIN]
    xmax = geo[G_XMAX]
    has_gap = geo[G_HASGAP] > 0.5
    gc = geo[G_GC]
    w0 = int(geo[G_WALL0])
    w1 = int(geo[G_WALL1])
    r2 = r * r
    m, frozen, max_events, cm, k, ks, stick_dt = kern.member_constants(opt, k)
    n_t = t_grid.shape[0]

    start = kern.member_start(i, state0, frozen, k, m, 2)
    Y, V, x, yp, vx, vy, E0, E2max, M2, M3, A = start
    vbar = 0.0 if frozen else math.sqrt(E2max)  # bound of the bar's speed
    a = vx * vx + vy * vy
    inv_a = 1.0 / a if a > 0.0 else 0.0
    cap = yp > cy or (yp == cy and vy > 0.0)
    maxdrift, minpy, viol = 0.0, yp, 0.0
    stuck = skip_bar = False
    t = t_ref = 0.0  # the bar state (Y, V) is kept at time t_ref <= t
    ig, nev = 0, 0.0
    n_bar = n_wall = n_arc = n_gap = n_stick = n_abort = n_iter = 0
    while ig < n_t:
        kk = ks if stuck else k
        # ------------------------------------------------ next event
        ev, idx, t_ev, Yb, Vb = EV_NONE, -1, INF, 0.0, 0.0
        crossed = False
        if stuck:
            t_ev, ev, idx, it = kern.sticking_event(segs, x, vx, Y, V, ks, rest, xmin, xmax,
                                                    M2, M3)
            n_iter += it
        elif a > 0.0 or not cap:  # (at rest in the cap nothing can reach the particle)
            tl = INF  # reaching the diameter
            if cap != (vy > 0.0) and vy != 0.0:
                tl = max(0.0, (cy - yp) / vy)
            if cap:
                ta = arc_exit(x - cx, yp - cy, vx, vy, a, inv_a, r2)
                if ta <= tl:
                    t_ev = ta
                    ev = EV_ARC
                elif throat_closed(hw, has_gap, x + vx * tl - gc, Y, V, k, t + tl - t_ref):
                    t_ev = tl
                    ev = EV_GAP
                else:  # down through the throat: the stem's boundary, from the diameter on
                    crossed = True
                    t_ev, ev, idx, Yb, Vb, Y, V, t_ref, it = stem_event(
                        segs, w0, w1, x, yp, vx, vy, rest, Y, V, t, t_ref, k, M2, M3, A,
                        E2max, skip_bar, tl, INF)
                    n_iter += it
            else:
                t_ev, ev, idx, Yb, Vb, Y, V, t_ref, it = stem_event(
                    segs, w0, w1, x, yp, vx, vy, rest, Y, V, t, t_ref, k, M2, M3, A, E2max,
                    skip_bar, 0.0, tl)
                n_iter += it
                if ev == EV_NONE and tl < INF:
                    if throat_closed(hw, has_gap, x + vx * tl - gc, Y, V, k, t + tl - t_ref):
                        t_ev = tl
                        ev = EV_GAP
                    else:  # up through the throat: straight on to the arc
                        crossed = True
                        t_ev = max(tl, arc_exit(x - cx, yp - cy, vx, vy, a, inv_a, r2))
                        ev = EV_ARC
        # ------------------------------------------------ samples up to the event
        ig, maxdrift = kern.record_samples(i, t_grid, ig, t + t_ev, Y, V, t_ref, kk, stuck, vx,
                                           vy, k, m, 2, E0, maxdrift, out, diag)
        if ig >= n_t:
            break
        nev += 1.0
        if nev > max_events:
            n_abort += 1
            kern.abort_samples(i, ig, out, diag)
            break
        # ------------------------------------------------ advance to the event
        t += t_ev
        x += vx * t_ev
        if ev == EV_BAR and not stuck:
            Y = Yb
            V = Vb
            t_ref = t
        elif stuck:
            Y, V = kern.advance_bar(Y, V, kk, t - t_ref)
            t_ref = t
        if stuck:
            yp = rest + Y
            vy = V
        else:
            yp += vy * t_ev
        if crossed:
            cap = not cap
        # ------------------------------------------------ apply it
        repair = False
        if stuck:
            if ev == EV_SEG:
                n_wall += 1
            stuck, skip_bar, vx, vy = kern.sticking_end(segs, ev, idx, vx, V)
            repair = not stuck
            a = vx * vx + vy * vy
            inv_a = 1.0 / a if a > 0.0 else 0.0
        elif ev == EV_SEG:
            n_wall += 1
            vx, vy = kern.reflect_seg(segs, idx, vx, vy)
            skip_bar = False
            repair = yp - cy > -CORNER  # the wall's top end: the diameter and the arc
        elif ev == EV_ARC:
            n_arc += 1
            vx, vy = kern.reflect_arc(arcs, 0, x, yp, vx, vy)
            skip_bar = False
            repair = yp - cy < CORNER
        elif ev == EV_GAP:
            n_gap += 1
            yp = cy
            vy = -vy
            skip_bar = False
            repair = abs(x - cx) > r * (1.0 - CORNER)
        elif ev == EV_BAR:
            yp = rest + Y
            vy, V, hit, stick = kern.bar_hit(vy, V, Y, 1.0, k, m, cm, stick_dt, frozen)
            n_bar += hit
            if stick:
                stuck = True
                n_stick += 1
            a = vx * vx + vy * vy
            inv_a = 1.0 / a if a > 0.0 else 0.0
            # the bar's ends on the walls
            for s_i in (w0, w1):
                dist = segs[s_i, 4] * (x - segs[s_i, 0]) + segs[s_i, 5] * (yp - segs[s_i, 1])
                repair = repair or dist < CORNER
        if repair and not stuck:
            x, yp, vx, vy, vl, nw, na = kern._relocate(segs, arcs, x, yp, vx, vy)
            n_wall += nw
            n_arc += na
            if vl > viol:
                viol = vl
            if abs(yp - cy) > CORNER:  # at the diameter the piece stays what it was
                cap = yp > cy
            a = vx * vx + vy * vy
            inv_a = 1.0 / a if a > 0.0 else 0.0
        if not stuck and not cap and yp - rest - Y <= vbar * (t - t_ref) + CORNER:
            # round-off at the bar's ends may leave the particle a hair below it
            if t_ref != t:
                Y, V = kern.advance_bar(Y, V, k, t - t_ref)
                t_ref = t
            g = yp - rest - Y
            if g < 0.0:
                if -g > viol:
                    viol = -g
                yp = rest + Y
        if yp < minpy:
            minpy = yp
    kern.member_store(i, counts, diag, n_bar, n_wall, n_arc, n_gap, n_stick, n_abort, n_iter,
                      maxdrift, minpy, viol)

@numba.njit(cache=False, parallel=True)
def stem_cap_members(segs, arcs, geo, hw, opt, state0, t_grid, out, counts, diag):
    """All members in parallel; see :func:`stem_cap_member`."""
    for i in numba.prange(state0.shape[0]):
        stem_cap_member(i, segs, arcs, geo, hw, opt, state0, t_grid, out, counts, diag)


def _near(a: float, b: float) -> bool:
    return abs(a - b) <= 1e-12 * max(1.0, abs(a), abs(b))


def stem_cap_geometry(packed: PackedTable) -> np.ndarray:
    """``geo`` for a packed stem-and-cap table (module docstring), or :class:`ParameterError`.

    The bar's reach is checked per member by :func:`stem_cap_kernel`.
    """
    par, segs, arcs = packed.par, packed.segs, packed.arcs
    why = None
    if int(par[kern.P_D]) != 2:
        why = "d != 2"
    elif par[kern.P_TWO] > 0.5:
        why = "its bar is two-sided"
    elif arcs.shape[0] != 1:
        why = "it does not have exactly one arc"
    else:
        cx, cy, r, a0x, a0y, a1x, a1y, big = arcs[0]
        walls = []
        for end in (cx + r, cx - r):
            found = [i for i, s in enumerate(segs) if (
                (_near(s[0], end) and _near(s[1], cy) and s[3] < cy)
                or (_near(s[2], end) and _near(s[3], cy) and s[1] < cy))]
            walls.append(found[0] if len(found) == 1 else -1)
        xs = segs[walls][:, [0, 2]] if min(walls) >= 0 else None
        if not (_near(a0x, 1.0) and _near(a0y, 0.0) and _near(a1x, -1.0) and _near(a1y, 0.0)
                and big < 0.5):
            why = "its arc is not the upper half of a circle"
        elif min(walls) < 0:
            why = "no wall starts at each end of the arc's diameter going down"
        elif not (par[kern.P_XMIN] <= xs.min() and par[kern.P_XMAX] >= xs.max()):
            why = "the bar does not span the stem"
        elif par[kern.P_HASGAP] > 0.5 and not (_near(par[kern.P_GH], cy)
                                              and _near(par[kern.P_GC], cx)
                                              and par[kern.P_GX] >= r * (1 - 1e-12)):
            why = "its sliding gap is not on the arc's diameter"
        else:
            return np.array([par[kern.P_K], par[kern.P_REST], cx, cy, r, par[kern.P_XMIN],
                             par[kern.P_XMAX], par[kern.P_HASGAP], par[kern.P_GC],
                             float(walls[0]), float(walls[1])])
    raise ParameterError(f"the 'stem-cap' direct kernel needs a stem-and-cap table: {why}; "
                         "use kernel='generic'")


def stem_cap_kernel(packed: PackedTable, opt: np.ndarray, state0: np.ndarray,
                    t_grid: np.ndarray, out: np.ndarray, counts: np.ndarray,
                    diag: np.ndarray) -> None:
    """Direct kernel ``"stem-cap"``: fills ``out``, ``counts``, ``diag`` as the generic one.

    A member whose energy would let the bar reach the diameter, or sink to the other
    walls (states far from the table's design energy), runs with the generic kernel.
    """
    geo = stem_cap_geometry(packed)
    k, rest, cy = geo[G_K], geo[G_REST], geo[G_CY]
    Y, V, vx, vy = state0[:, 0], state0[:, 1], state0[:, 4], state0[:, 5]
    E2 = (V**2 + k * Y**2 + opt[0] * (vx**2 + vy**2)) * (1.0 + 1e-9)
    reach = np.sqrt(E2 / k) * (1.0 + 1e-9) if k > 0 else np.abs(Y)
    others = [j for j in range(packed.segs.shape[0]) if j not in (geo[G_WALL0], geo[G_WALL1])]
    top_other = max((max(packed.segs[j, 1], packed.segs[j, 3]) for j in others), default=-INF)
    ok = (rest + reach < cy) & (rest - reach > top_other)
    if ok.all():
        stem_cap_members(packed.segs, packed.arcs, geo, packed.half_width, opt, state0, t_grid,
                         out, counts, diag)
        return
    for mask, fast in ((ok, True), (~ok, False)):
        idx = np.flatnonzero(mask)
        if len(idx) == 0:
            continue
        o, c, d = out[:, idx], counts[idx], diag[idx]
        st = np.ascontiguousarray(state0[idx])
        if fast:
            stem_cap_members(packed.segs, packed.arcs, geo, packed.half_width, opt, st, t_grid,
                             o, c, d)
        else:
            kern.run_members(packed.segs, packed.arcs, packed.par, packed.half_width, opt, st,
                             t_grid, o, c, d)
        out[:, idx], counts[idx], diag[idx] = o, c, d


__all__ = ["arc_exit", "stem_cap_geometry", "stem_cap_kernel", "stem_cap_member",
           "stem_cap_members"]
