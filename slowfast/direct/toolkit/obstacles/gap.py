"""The sliding gap: the horizontal line ``y = gh`` over ``|x - gc| <= gx``, closed where
``|x - gc| >= half_width(y_b)`` (the throat opens and closes with the bar).

Only the throat's opening depends on the bar, so the hit has two parts: :func:`time`,
the path's crossing of the line within the throat's span (no bar needed), then the
kernel's test of the opening at that time (``table.half_width`` of the bar's position
there, from the slow wall). The gap is reached exactly (``y = gh``), so it needs no
corner repair; its distance is ``|y - gh|`` along the line's span.
"""

from __future__ import annotations

from ..arith import INF, inline
from ..records import EV_GAP

EVENT = EV_GAP
COUNTER = "gap"


@inline
def time(gh, gc, gx, x, y, vx, vy, t_max):
    """``(t, |x(t) - gc|)``: the path's crossing of the line before ``t_max`` within the
    throat's span ``gx``, or ``(inf, 0)``."""
    if vy != 0.0:
        tg = (gh - y) / vy
        if tg > 0.0 and tg < t_max:
            dx = abs(x + vx * tg - gc)
            if dx <= gx:
                return tg, dx
    return INF, 0.0


@inline
def reflect(gh, vy):
    """``(y, vy)`` after the reflection at the closed throat: on its line, ``v_y`` reversed."""
    return gh, -vy


__all__ = ["COUNTER", "EVENT", "reflect", "time"]
