"""Records of the checking build: the table record the check hooks read, the per-member
check buffer's layout, and the names of the invariants.

Everything a check finds goes to the member's buffer ``CheckTable.buf``: violation
counts by kind, the first violation (event index, kind, value), the worst values of
every measured quantity, and a ring of the last ``trace`` events (for ``slowfast direct
--replay``).
"""

from __future__ import annotations

from collections import namedtuple

import numpy as np

from ..toolkit.views import FIELDS

#: The check hooks' table record: ``k``, ``d`` (as every kernel's); ``inner``, the checked
#: kernel's record; the bar and gap as in :class:`~slowfast.direct.toolkit.GenericTable`
#: (read at run time); ``t_end``, the last sample time; the tolerances ``tol``, ``tol_x``,
#: ``tol_pos`` and the energy bound ``e0 + e1 sqrt(n)`` (:class:`.runner.Tolerances`);
#: ``trace`` events kept in the ring; ``buf``, the check buffer; ``ucoef``, the bar's
#: ``U'(y) = sum_j ucoef[j] y^j`` (empty: the harmonic spring).
CheckTable = namedtuple("CheckTable", "k d inner xmin xmax rest two has_gap gh gc gx t_end "
                        "tol tol_x tol_pos e0 e1 trace buf ucoef " + FIELDS)

#: The driven check hooks' table record (:mod:`.driven_hooks`): :class:`CheckTable` and the
#: prescribed wall as the harmonic motion ``y'' = -wk (y - wa)`` it must be (the
#: independent propagation follows a harmonic bar), of amplitude ``wamp`` about ``wa``
#: and ``wM2 = wk wamp >= |y''|``.
DrivenCheckTable = namedtuple("DrivenCheckTable", CheckTable._fields + ("wk", "wa", "wamp",
                                                                       "wM2"))

#: The check hooks' state beside the kernel's ``inner`` one: the propagation's horizontal
#: position and velocity (authoritative for d = 1, where kernels need not track ``x``),
#: the bar side (``side_ok`` False while undetermined), the predicted position and
#: velocity just before the next event (``ok``: predicted), and the events so far.
Shadow = namedtuple("Shadow", "inner sx svx side side_ok px py pvx pvy ok nev t_prev")
#: The driven check hooks' shadow: :class:`Shadow`, the check's own phase time ``tau`` and
#: the largest energy so far ``Emax``.
DrivenShadow = namedtuple("DrivenShadow", Shadow._fields + ("tau", "Emax"))

# ---------------------------------------------------------------------- invariants
#: unit round-off of binary64
EPS = 2.0**-52
#: violation kinds, in buffer order
KINDS = ("nan", "time", "outside", "bar", "energy", "shadow", "throat", "stall", "abort")
V_NAN, V_TIME, V_OUTSIDE, V_BAR, V_ENERGY, V_SHADOW, V_THROAT, V_STALL, V_ABORT = range(9)
#: what each kind means (docs, reports)
MEANING = {
    "nan": "a NaN or infinity in the state after an event",
    "time": "an event earlier than the one before it (dt < 0 or NaN)",
    "outside": "the particle outside the table's walls (or inside a disk) by more than tol",
    "bar": "the particle on the wrong side of the bar by more than tol, at an event or "
           "anywhere on the path between two events (validated bound)",
    "energy": "relative energy error above e0 + e1 sqrt(events)",
    "shadow": "the particle's position at an event differs by more than tol_pos (plus a "
              "few roundings of the flight's length) from an "
              "independent propagation of the previous event's state through the fixed "
              "walls (a missed wall), or its velocity changed away from every wall, the bar "
              "and a closed gap (a spurious one), or the general wall's bar differs by more "
              "than tol_pos from an independent integration of its potential",
    "throat": "the path crossed the sliding gap's line where the gap was closed",
    "stall": "more than STALL consecutive events at the same time",
    "abort": "the member reached its event limit (a loop that does not advance)",
}
#: consecutive zero-time events that count as a stall
STALL = 1000

# ---------------------------------------------------------------------- buffer layout
_FIELDS = (
    # counts by kind
    *(f"n_{k}" for k in KINDS),
    # the first violation
    "first_event", "first_kind", "first_value",
    # measured worst values
    "events", "worst_bar", "worst_outside", "worst_pos", "worst_ratio", "worst_drift",
    "drift_end", "zero_dt", "zero_run", "ambiguous", "unresolved", "reflections",
    "scan_iters", "worst_throat",
    # the trace ring: next slot
    "trace_next",
)
F = {name: i for i, name in enumerate(_FIELDS)}
NF = len(_FIELDS)
#: per traced event: event index, t, x, y, vx, vy, y_b, v_b, and the counters bar, wall,
#: arc, disk, gap, stick after it, and the kernel's stuck flag
TRACE_FIELDS = ("event", "t", "x", "y", "vx", "vy", "y_b", "v_b", "bar", "wall", "arc", "disk",
                "gap", "stick", "stuck")
TW = len(TRACE_FIELDS)


def new_buffer(trace: int = 0) -> np.ndarray:
    """A member's zeroed check buffer with room for ``trace`` traced events."""
    buf = np.zeros(NF + TW * trace)
    buf[[F["first_event"], F["first_kind"]]] = -1.0
    return buf


def read_buffer(buf: np.ndarray) -> dict:
    """The buffer's scalar fields by name, the violation counts under ``violations``."""
    out = {name: float(buf[i]) for name, i in F.items()}
    out["violations"] = {k: int(buf[F[f"n_{k}"]]) for k in KINDS}
    fk = int(out["first_kind"])
    out["first_kind"] = KINDS[fk] if fk >= 0 else None
    return out


def read_trace(buf: np.ndarray, trace: int) -> list[dict]:
    """The traced events, oldest first."""
    if trace <= 0:
        return []
    nxt = int(buf[F["trace_next"]])
    return [{name: float(buf[NF + TW * (j % trace) + i]) for i, name in enumerate(TRACE_FIELDS)}
            for j in range(max(0, nxt - trace), nxt)]


__all__ = ["EPS", "CheckTable", "DrivenCheckTable", "DrivenShadow", "F", "KINDS", "MEANING", "NF",
           "STALL", "Shadow", "TRACE_FIELDS", "TW", "new_buffer", "read_buffer", "read_trace"]

# buffer indices as module constants (numba compiles them in)
I_FIRST_EVENT, I_FIRST_KIND, I_FIRST_VALUE = F["first_event"], F["first_kind"], F["first_value"]
I_EVENTS, I_WORST_BAR, I_WORST_OUTSIDE = F["events"], F["worst_bar"], F["worst_outside"]
I_WORST_POS, I_WORST_RATIO, I_WORST_DRIFT = F["worst_pos"], F["worst_ratio"], F["worst_drift"]
I_DRIFT_END, I_ZERO_DT, I_ZERO_RUN = F["drift_end"], F["zero_dt"], F["zero_run"]
I_AMBIGUOUS, I_UNRESOLVED, I_REFLECTIONS = F["ambiguous"], F["unresolved"], F["reflections"]
I_SCAN_ITERS, I_WORST_THROAT, I_TRACE_NEXT = F["scan_iters"], F["worst_throat"], F["trace_next"]
