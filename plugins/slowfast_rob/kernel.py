"""ROB-specialised direct kernel: the same contract as the generic one, much less work.

Why a second kernel: in the ROB the horizontal motion never changes speed, so the
times at which the particle reaches the bar's free end ``x = lam`` and the end
walls are known in closed form (four legs of fixed duration per horizontal
period), and the vertical motion is a 1D problem:

* away from the bar (``x > lam``) the particle bounces between the fixed walls and
  does not touch the bar, so a whole leg is one fold of a triangle wave (its wall
  bounces are counted, not stepped through);
* beside the bar, in the chamber on side ``s`` (``+1`` above, ``-1`` below), the
  particle moves between the harmonic bar and one fixed wall. In the mirrored
  coordinate ``z = s (y_p - rest)`` the wall is at ``Z`` and the bar at
  ``s y_b(t)``. A particle moving away from the bar faster than the bar can ever
  move (``w^2 > v_b^2 + k y_b^2`` bound) cannot be caught before the wall; after the
  wall it comes back along ``z = 2 Z - z_0 - w t``, so the next bar collision is the
  first root of ``f(t) = (2 Z - z_0) - w t - s y_b(t)``, searched from the collision
  itself (``f > 0`` until the wall because the bar cannot reach the wall, which the
  kernel checks per member and otherwise starts the search at the wall). One bar
  collision plus one wall hit then cost one root search of about two bar
  evaluations, found by :func:`slowfast.direct._kernels.first_root_b`, the generic
  kernel's conservative advancement (a proven lower bound at every step, so no
  collision is missed, slow particles and grazing hits included).

Everything else follows the generic kernel (its module docstring): the same
collision law (:func:`~slowfast.direct._kernels.collide_c`), the same sticking
rule and episodes (one body of mass ``1 + m`` until ``y_b`` crosses 0 or the
particle leaves the bar; the end wall ``x = 0`` only flips ``v_x`` and keeps it
stuck), the same samples, counters and diagnostics. Differences from the generic
kernel are round-off only (the generic one steps ``x`` event by event, this one
uses the horizontal schedule), so short runs agree to round-off amplified by the
dynamics.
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
TWO_PI = 2.0 * math.pi

# kinds of the next horizontal event
H_WALL0, H_EXIT, H_WALL1, H_ENTRY = range(4)
# geo layout
G_K, G_REST, G_YBOT, G_YTOP, G_X0, G_XB, G_X1 = range(7)
EV_BAR, EV_HOR, EV_SEP = range(3)


@_jit
def fold(yp, vy, dt, ybot, ytop):
    """Free vertical motion between the walls over ``dt``: ``(y, v_y, bounces, hit_bottom)``."""
    hh = ytop - ybot
    zz = (yp - ybot) + vy * dt if vy >= 0.0 else (ytop - yp) - vy * dt
    n = math.floor(zz / hh)
    r = zz - n * hh
    if r < 0.0:
        n -= 1.0
        r += hh
    elif r > hh:
        n += 1.0
        r -= hh
    if n < 0.0:  # round-off at the start
        n = 0.0
        r = 0.0
    odd = (n % 2.0) == 1.0
    if vy >= 0.0:
        y = ytop - r if odd else ybot + r
        bottom = n >= 2.0
    else:
        y = ybot + r if odd else ytop - r
        bottom = n >= 1.0
    if y < ybot:
        y = ybot
    elif y > ytop:
        y = ytop
    return y, -vy if odd else vy, int(n), bottom


@_jit
def rob_member(i, geo, opt, state0, t_grid, out, counts, diag):
    """Event loop of member ``i``; writes ``out[:, i, :]``, ``counts[i]``, ``diag[i]``."""
    k = geo[G_K]
    rest = geo[G_REST]
    ybot = geo[G_YBOT]
    ytop = geo[G_YTOP]
    x0 = geo[G_X0]
    xb = geo[G_XB]
    x1 = geo[G_X1]
    m, frozen, max_events, cm, k, ks, stick_dt = kern.member_constants(opt, k)
    n_t = t_grid.shape[0]

    Y, V, x, yp, vx, vy, E0, E2max, M2, M3, A = kern.member_start(i, state0, frozen, k, m, 1)
    u_h = abs(vx)
    leg_bar = (xb - x0) / u_h if u_h > 0.0 else INF
    leg_free = (x1 - xb) / u_h if u_h > 0.0 else INF
    in_bar = x <= xb
    if u_h == 0.0:
        th = INF
        hk = H_WALL0
    elif in_bar:
        if vx < 0.0:
            th = (x - x0) / u_h
            hk = H_WALL0
        else:
            th = (xb - x) / u_h
            hk = H_EXIT
    elif vx > 0.0:
        th = (x1 - x) / u_h
        hk = H_WALL1
    else:
        th = (x - xb) / u_h
        hk = H_ENTRY
    side = 1.0 if yp >= rest + Y else -1.0
    # the bar cannot reach either wall: the return-leg search may start at the collision
    safe = ytop - rest > A and rest - ybot > A
    maxdrift, minpy, viol = 0.0, yp, 0.0
    stuck = skip_bar = False
    t = 0.0
    ig, nev = 0, 0.0
    n_bar = n_wall = n_stick = n_abort = n_iter = 0
    t_end = t_grid[n_t - 1]
    while ig < n_t:
        te = th - t
        t_w = INF
        Zw = 0.0
        z = 0.0
        w = 0.0
        Yb = 0.0
        Vb = 0.0
        # ------------------------------------------------ next event
        if stuck:
            R = math.sqrt(Y * Y + V * V / ks)
            wk = math.sqrt(ks)
            phi = math.atan2(Y, V / wk)
            tsep = ((math.floor(phi / math.pi) + 1.0) * math.pi - phi) / wk if R > 0.0 else INF
            if tsep < te:
                ev = EV_SEP
                t_ev = tsep
            else:
                ev = EV_HOR
                t_ev = te
        elif in_bar:
            Zw = ytop - rest if side > 0.0 else rest - ybot
            z = side * (yp - rest)
            w = side * vy
            tb = INF
            if w > 0.0:
                t_w = (Zw - z) / w
                if not skip_bar and w * w <= E2max:
                    # slow: the bar may catch the particle before the wall
                    tb, Yb, Vb, it = kern.first_root_b(z, w, -side, Y, V, k, M2, M3, 0.0,
                                                    min(t_w, te))
                    n_iter += it
                if tb == INF and t_w < te:
                    tb, Yb, Vb, it = kern.first_root_b(2.0 * Zw - z, -w, -side, Y, V, k, M2, M3,
                                                    0.0 if safe else t_w, te)
                    n_iter += it
            elif not skip_bar:
                tb, Yb, Vb, it = kern.first_root_b(z, w, -side, Y, V, k, M2, M3, 0.0, te)
                n_iter += it
            if tb < te:
                ev = EV_BAR
                t_ev = tb
            else:
                ev = EV_HOR
                t_ev = te
        else:
            ev = EV_HOR
            t_ev = te
        # ------------------------------------------------ samples up to the event
        kk = ks if stuck else k
        while ig < n_t and t_grid[ig] <= t + t_ev:
            Yg, Vg = kern.advance_bar(Y, V, kk, t_grid[ig] - t)
            vyg = Vg if stuck else vy
            Eg = 0.5 * Vg * Vg + 0.5 * k * Yg * Yg + 0.5 * m * vyg * vyg
            out[0, i, ig] = Yg
            out[1, i, ig] = Vg
            out[2, i, ig] = 0.5 * m * vyg * vyg
            dr = abs(Eg - E0) / E0
            if dr > maxdrift:
                maxdrift = dr
            if ig == n_t - 1:
                diag[i, kern.D_DRIFT] = (Eg - E0) / E0
            ig += 1
        if ig >= n_t:
            # count the boundary hits of this last stretch that come before t_end
            if not stuck:
                if in_bar:
                    if t + t_w <= t_end:
                        n_wall += 1
                else:
                    _, _, nb, _ = fold(yp, vy, t_end - t, ybot, ytop)
                    n_wall += nb
            break
        nev += 1.0
        if nev > max_events:
            n_abort += 1
            for jg in range(ig, n_t):
                out[0, i, jg] = np.nan
                out[1, i, jg] = np.nan
                out[2, i, jg] = np.nan
            diag[i, kern.D_DRIFT] = np.nan
            break
        # ------------------------------------------------ advance to the event
        if ev == EV_HOR:
            t = th
        else:
            t += t_ev
        if ev == EV_BAR:
            Y = Yb
            V = Vb
            yp = rest + Y
            if t_w <= t_ev:  # the wall on the way back
                n_wall += 1
                vy = -vy
                if side < 0.0 and ybot < minpy:
                    minpy = ybot
        else:
            Y, V = kern.advance_bar(Y, V, kk, t_ev)
            if stuck:
                yp = rest + Y
                vy = V
            elif in_bar:
                if t_w <= t_ev:
                    n_wall += 1
                    vy = -vy
                    zn = 2.0 * Zw - z - w * t_ev
                    if side < 0.0 and ybot < minpy:
                        minpy = ybot
                else:
                    zn = z + w * t_ev
                if zn > Zw:
                    viol = max(viol, zn - Zw)
                    zn = Zw
                g = zn - side * Y
                if g < 0.0:
                    viol = max(viol, -g)
                    zn = side * Y
                yp = rest + side * zn
            else:
                yp, vy, nb, bottom = fold(yp, vy, t_ev, ybot, ytop)
                n_wall += nb
                if bottom and ybot < minpy:
                    minpy = ybot
        skip_bar = False
        # ------------------------------------------------ apply it
        if ev == EV_BAR:
            vy, V, hit, stick = kern.bar_hit(vy, V, Y, side, k, m, cm, stick_dt, frozen)
            n_bar += hit
            if stick:
                stuck = True
                n_stick += 1
        elif ev == EV_SEP:
            stuck = False
            skip_bar = True
            vy = V
        elif hk == H_WALL0:
            n_wall += 1
            hk = H_EXIT
            th = t + leg_bar
        elif hk == H_EXIT:
            if stuck:
                stuck = False
                vy = V
            in_bar = False
            hk = H_WALL1
            th = t + leg_free
        elif hk == H_WALL1:
            n_wall += 1
            hk = H_ENTRY
            th = t + leg_free
        else:
            in_bar = True
            side = 1.0 if yp - rest - Y >= 0.0 else -1.0
            hk = H_WALL0
            th = t + leg_bar
        if yp < minpy:
            minpy = yp
    kern.member_store(i, counts, diag, n_bar, n_wall, 0, 0, n_stick, n_abort, n_iter, maxdrift,
                      minpy, viol)

@numba.njit(cache=False, parallel=True)
def rob_members(geo, opt, state0, t_grid, out, counts, diag):
    """All members in parallel; see :func:`rob_member`."""
    for i in numba.prange(state0.shape[0]):
        rob_member(i, geo, opt, state0, t_grid, out, counts, diag)


def rob_geometry(packed: PackedTable) -> tuple[np.ndarray, bool]:
    """``(geo, mirrored)`` for a packed ROB-shaped table, or :class:`ParameterError`.

    ROB-shaped: ``d = 1``, no arcs or gaps, four segments forming an axis-aligned
    rectangle, and a two-sided bar that starts at one end wall and ends inside.
    ``mirrored`` means the bar hangs from the right wall (the kernel then runs in
    ``x -> x_0 + x_1 - x``).
    """
    par = packed.par
    segs = packed.segs
    why = None
    if int(par[kern.P_D]) != 1:
        why = "d != 1"
    elif packed.arcs.shape[0] or par[kern.P_HASGAP] > 0.5:
        why = "it has arcs or a sliding gap"
    elif par[kern.P_TWO] < 0.5:
        why = "its bar is one-sided"
    elif segs.shape[0] != 4:
        why = "it does not have exactly four walls"
    if why is None:
        xs, ys = segs[:, [0, 2]], segs[:, [1, 3]]
        xa, xz, ya, yz = xs.min(), xs.max(), ys.min(), ys.max()
        sides = set()
        for s in segs:
            if s[1] == s[3] and {s[0], s[2]} == {xa, xz} and s[1] in (ya, yz):
                sides.add(("h", s[1]))
            elif s[0] == s[2] and {s[1], s[3]} == {ya, yz} and s[0] in (xa, xz):
                sides.add(("v", s[0]))
        bx0, bx1, rest = par[kern.P_XMIN], par[kern.P_XMAX], par[kern.P_REST]
        if len(sides) != 4:
            why = "its walls are not an axis-aligned rectangle"
        elif not ya < rest < yz:
            why = "the bar's rest height is outside the rectangle"
        elif bx0 == xa and bx1 < xz:
            return np.array([par[kern.P_K], rest, ya, yz, xa, bx1, xz]), False
        elif bx1 == xz and bx0 > xa:
            return np.array([par[kern.P_K], rest, ya, yz, xa, xa + xz - bx0, xz]), True
        else:
            why = "the bar does not hang from an end wall"
    raise ParameterError(f"the 'rob' direct kernel needs a ROB-shaped table: {why}; "
                         "use kernel='generic'")


def rob_kernel(packed: PackedTable, opt: np.ndarray, state0: np.ndarray, t_grid: np.ndarray,
               out: np.ndarray, counts: np.ndarray, diag: np.ndarray) -> None:
    """Direct kernel ``"rob"``: fills ``out``, ``counts``, ``diag`` as the generic kernel does."""
    geo, mirrored = rob_geometry(packed)
    if mirrored:
        state0 = state0.copy()
        state0[:, 2] = geo[G_X0] + geo[G_X1] - state0[:, 2]
        state0[:, 4] = -state0[:, 4]
    rob_members(geo, opt, state0, t_grid, out, counts, diag)


__all__ = ["fold", "rob_geometry", "rob_kernel", "rob_member", "rob_members"]
