"""The harmonic slow wall ``U = k y^2/2``: the springy bar's exact rotation numerics.

A *wall module* is what the event loop (:mod:`.loop`) and the generic kernel
(:mod:`.generic`) bind as ``wall`` (``import wall  # slowfast: bind``): everything they
need from the slow wall, under one set of names (the *wall contract*)::

    run_constants(opt, k) -> Run                 per-run constants (k: the table record's)
    member_start(i, state0, run, d) -> (Motion, Member)   bounds from the total energy
    advance(Y, V, kk, dt) -> (Y, V)              the bar moved by dt (kk = run.k, or run.ks
                                                 while a particle rides it: mass 1 + m)
    accel(Y, kk) -> y_b''                        the bar's acceleration at Y
    first_root(alpha, beta, gamma, Y, V, kk, M2, M3, t0, t1) -> (t, Y, V, iterations)
                                                 the first root of alpha + beta t + gamma y_b(t)
    bar_hit(vy, V, Y, side, k, m, cm, stick_dt, frozen) -> (vy, V, collided, stuck)
    sticking_event(segs, x, vx, Y, V, ks, rest, xmin, xmax, M2, M3) -> (t, kind, seg, it)
    record_samples(...), energy(Y, V, vx, vy, k, m, d) -> (E, E_p)

This module is that contract for the harmonic spring: the names are today's numerics of
:mod:`.numerics` themselves (the same compiled functions), so a kernel bound to it runs
bit for bit as before. The general wall (any smooth ``U(y)``) is :mod:`.wall_smooth`.
"""

from slowfast.cache import jit
from slowfast.direct.toolkit.numerics import (
    advance_bar,
    bar_hit,
    energy,
    first_root_b,
    member_start,
    record_samples,
    run_constants,
    sticking_event,
)

#: the contract's names for the harmonic spring: today's compiled functions themselves
advance = advance_bar
first_root = first_root_b

#: the wall's kind, as :attr:`slowfast.direct.walls.Harmonic.kind`
KIND = "harmonic"


@jit(fastmath={"contract"}, error_model="numpy", inline="always")
def accel(Y, kk):
    """``y_b'' = -k y_b``."""
    return -kk * Y


__all__ = ["KIND", "accel", "advance", "bar_hit", "energy", "first_root", "member_start",
           "record_samples", "run_constants", "sticking_event"]
