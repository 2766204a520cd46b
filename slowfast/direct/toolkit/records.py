"""Named records of the direct-simulation toolkit: what every kernel reads and writes.

A member's state is named tuples: a member's events form one dependency chain, and
named tuples returned from inlined jitted functions stay in registers (a numba record
would cost a store and a load per event; jitclasses cannot be cached). A hook unpacks a
record, works on scalars and returns a new one. What is memory anyway is a structured
array: the walls (:data:`SEGMENT`, :data:`ARC`, :data:`DISK`) and the per-member
:data:`TALLY`. See ``docs/toolkit.md``, "Design decisions, measured".

Records
-------
:class:`Options`
    what a run is asked for (``m``, ``frozen``, ``max_events``), built by the API.
:class:`Run`
    per-run constants derived from it and the spring (:func:`~.numerics.run_constants`).
:class:`Member`
    per-member bounds from the conserved energy (:func:`~.numerics.member_start`).
:class:`Motion`
    the member's shared dynamic state: time, the bar (kept at time ``t_ref``), the
    particle, and the sticking flags.
:class:`DrivenRun`, :class:`DrivenMember`
    the same for a prescribed wall ``y(t)`` (:mod:`.driven_wall`); ``Motion.t_ref`` is
    then the *phase time* of the wall state ``(Y, V)``.
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

#: What a run asks for: mass ratio, frozen bar (infinitely heavy, no spring), event limit,
#: and the slow wall's run-time constants (the general wall's packed potential; None for
#: the spring), which :func:`~.driver.loop_options` hands to the loop as ``consts``.
Options = namedtuple("Options", "m frozen max_events consts", defaults=(None,))

#: Per-run constants: ``cm = 2 m/(1 + m)`` of the collision law (0 with the bar frozen),
#: the spring ``k`` (0 when frozen), ``ks = k/(1 + m)`` of particle and bar stuck together,
#: and ``stick_dt``, the time below which the next bounce counts as sticking.
Run = namedtuple("Run", "m frozen max_events cm k ks stick_dt")

#: The general wall's polynomial potential at run time (:mod:`.wall_smooth`; a springy
#: run's ``k`` and ``ks`` on that wall): the force's scale ``kk``, the coefficients of
#: ``U``, ``U'`` and ``U''`` in rising powers of ``y`` (``u``, ``c``, ``c2``: tuples), the table's
#: length scale and the held range ``[lo, hi]`` (infinite but where a vanishing volume
#: holds a linear ``U``'s bar back).
Poly = namedtuple("Poly", "kk u c c2 scale lo hi")

#: Per-member constants from the conserved total energy ``E0``: ``E2max = 2 E0`` with a
#: 1e-9 margin, bounds ``M2 >= |y_b''|`` and ``M3 >= |y_b'''|``, and the bar's reach
#: ``A >= |y_b|`` -- valid whatever share of the energy the bar holds.
Member = namedtuple("Member", "E0 E2max M2 M3 A")

#: A member's shared dynamic state. ``(Y, V)`` is the bar at time ``t_ref <= t`` (kernels
#: advance it lazily, only when an event needs it); ``(x, y, vx, vy)`` the particle at
#: ``t``; ``stuck`` during a sticking episode (the particle rides the bar, ``vy = V``);
#: ``skip_bar`` right after an episode ends at separation (no bar search needed).
Motion = namedtuple("Motion", "t t_ref Y V x y vx vy stuck skip_bar")

# ---------------------------------------------------------------------- wall tables
#: Fixed straight walls: end points ``a -> b``, unit inward normal ``n`` (the table is on
#: the left of ``a -> b``), ``two_nn = 2/(n.n)`` and ``inv_len2 = 1/|b - a|^2``.
SEGMENT = np.dtype([("ax", "f8"), ("ay", "f8"), ("bx", "f8"), ("by", "f8"), ("nx", "f8"),
                    ("ny", "f8"), ("two_nn", "f8"), ("inv_len2", "f8")], align=True)
#: Circular arcs seen from inside: centre, radius, unit vectors ``a0``/``a1`` to the end
#: points (counter-clockwise from ``a0``), ``big`` when the arc spans more than pi.
ARC = np.dtype([("cx", "f8"), ("cy", "f8"), ("r", "f8"), ("a0x", "f8"), ("a0y", "f8"),
                ("a1x", "f8"), ("a1y", "f8"), ("big", "?")], align=True)
#: Fixed disks seen from outside (dispersing scatterers): centre and radius.
DISK = np.dtype([("cx", "f8"), ("cy", "f8"), ("r", "f8")], align=True)

#: A prescribed wall's run (shared by every member): the motion's period (0: aperiodic)
#: and constants ``mp`` (a tuple of floats, :attr:`slowfast.driven.motion.Motion.constants`),
#: the event limit, the stopping ratio (``E_p/E_p(0)``; 0: none), ``stick_dt``, the wall at
#: ``t = 0`` (``Y0, V0``), its bounds ``M2 >= |y''|``, ``M3``, ``M4``, the reach ``A >= |y|``,
#: the top speed ``vmax``, its range ``[ylo, yhi]``, the wall cache's radius ``wr`` (-1: no
#: cache) and second-derivative error bound ``weA``, and for a harmonic motion
#: (``y'' = -k (y - a)``) its ``wk = k`` and ``wa = a``.
DrivenRun = namedtuple("DrivenRun", "period mp max_events stop_ratio stick_dt Y0 V0 "
                                    "M2 M3 M4 A vmax ylo yhi wr weA wk wa")
#: A member on a prescribed wall: ``E0 = E_p(0)``, ``E2max = vmax^2`` (1e-9 margin: a
#: particle receding faster is never caught), the wall's bounds (the :class:`Member`
#: names, so hooks read them alike) and the energy at which it stops (``inf``: never).
DrivenMember = namedtuple("DrivenMember", "E0 E2max M2 M3 A M4 vmax stopE")

# ---------------------------------------------------------------------- per member
#: Counters and diagnostics of one member, on every wall (each wall's loop contract fills
#: its own; the public names below pick them); every sum of boundary events is over
#: :data:`BOUNDARY` (``bar + wall + arc + disk + gap``). A prescribed wall adds the work of
#: its collisions ``work``, the stopping rule (``stop``, ``t_stop``), the bookkeeping error
#: ``max_book = max |E_p - E_p(0) - W| / max E_p`` and the final energy ``E_end``.
TALLY = np.dtype([
    ("bar", "i8"), ("wall", "i8"), ("arc", "i8"), ("disk", "i8"), ("gap", "i8"),
    ("stick", "i8"), ("abort", "i8"), ("iters", "i8"), ("stop", "i8"),
    ("drift", "f8"), ("max_drift", "f8"), ("min_y", "f8"), ("max_violation", "f8"),
    ("t_stop", "f8"), ("work", "f8"), ("max_book", "f8"), ("E_end", "f8"),
], align=True)
#: public counter name -> :data:`TALLY` field
COUNTERS = {"bar_collisions": "bar", "wall_events": "wall", "arc_events": "arc",
            "disk_events": "disk", "gap_events": "gap", "sticking_episodes": "stick",
            "aborted_members": "abort", "root_iterations": "iters"}
#: public diagnostic name -> :data:`TALLY` field
DIAGNOSTICS = {"energy_drift": "drift", "max_energy_drift": "max_drift",
               "min_particle_height": "min_y", "max_violation": "max_violation"}
#: the same on a prescribed wall
DRIVEN_COUNTERS = {"bar_collisions": "bar", "wall_events": "wall", "arc_events": "arc",
                   "disk_events": "disk", "gap_events": "gap", "sticking_episodes": "stick",
                   "aborted_members": "abort", "stopped_members": "stop",
                   "root_iterations": "iters"}
DRIVEN_DIAGNOSTICS = {"bookkeeping_error": "max_book", "stop_time": "t_stop",
                      "work": "work", "min_particle_height": "min_y",
                      "max_violation": "max_violation", "final_energy": "E_end"}
#: the counters that are boundary events
BOUNDARY = ("bar", "wall", "arc", "disk", "gap")

# ---------------------------------------------------------------------- event kinds
#: Event kinds shared by the kernels (a kernel may add its own above ``EV_USER``).
EV_NONE, EV_SEG, EV_ARC, EV_GAP, EV_BAR, EV_SEP, EV_EXIT, EV_DISK = range(8)
EV_USER = 16


def new_tally(n: int) -> np.ndarray:
    """Zeroed :data:`TALLY` records for ``n`` members (``t_stop`` NaN: none stopped)."""
    tl = np.zeros(n, TALLY)
    tl["t_stop"] = np.nan
    return tl


__all__ = ["ARC", "BOUNDARY", "COUNTERS", "DIAGNOSTICS", "DISK", "DRIVEN_COUNTERS",
           "DRIVEN_DIAGNOSTICS", "DrivenMember", "DrivenRun", "EV_ARC", "EV_BAR", "EV_DISK",
           "EV_EXIT", "EV_GAP", "EV_NONE", "EV_SEG", "EV_SEP", "EV_USER", "Member", "Motion",
           "Options", "Poly", "Run", "SEGMENT", "TALLY", "new_tally"]
