"""The harmonic slow wall ``U = k y^2/2``: the springy bar's exact rotation numerics.

A *wall module* is what the event loop (:mod:`.loop`) and the generic kernel
(:mod:`.generic`) bind as ``wall`` (``import wall  # slowfast: bind``): the *wall
contract* (``run_constants``, ``member_start``, ``advance``, ``accel``, ``first_root``,
``bar_hit``, ``sticking_event``, ``energy``, ``force``), the loop's bookkeeping
(``book_start``, ``record_samples``, ``book_event``, ``book_end``, ``HOOKS``) and the
*bar-facing* names (written once for both springy walls in :mod:`.springy_bar`); their
signatures are listed in ``docs/toolkit.md``, "The slow wall".

Here the names are the compiled functions of :mod:`.numerics` themselves. The general
wall (any polynomial ``U(y)``) is :mod:`.wall_smooth`.
"""

from slowfast.cache import jit, specialise
from slowfast.direct.toolkit import numerics as nm
from slowfast.direct.toolkit.numerics import (
    advance_bar,
    bar_hit,
    energy,
    first_root_b,
    member_start,
    sticking_event,
)

#: the contract's names for the harmonic spring
advance = advance_bar
first_root = first_root_b

#: the wall's kind, as :attr:`slowfast.direct.walls.Harmonic.kind`
KIND = "harmonic"
#: the hooks a kernel needs on this wall beyond the loop's four
HOOKS = ()

_inline = jit(fastmath={"contract"}, error_model="numpy", inline="always")


@_inline
def accel(Y, kk):
    """``y_b'' = -k y_b``."""
    return -kk * Y


@_inline
def force(kk):
    """The force's scale (a number) of ``kk``: the spring constant itself."""
    return kk


# ---------------------------------------------------------------------- bar-facing names
# written once for both springy walls (:mod:`.springy_bar`, bound to this module)
_bar = specialise("slowfast.direct.toolkit.springy_bar", {"spring": __name__}, stem="bar")
NO_HIT, after, bar_now, collide, own, ride_at, ride_end, ride_event, search, tick, y_after = (
    _bar.NO_HIT, _bar.after, _bar.bar_now, _bar.collide, _bar.own, _bar.ride_at, _bar.ride_end,
    _bar.ride_event, _bar.search, _bar.tick, _bar.y_after)
#: the samples (the loop contract's): the bar's exact motion between events
record_samples = _bar.record_samples


# ---------------------------------------------------------------------- loop-facing names
@_inline
def run_constants(opt, consts, k):
    """:func:`~.numerics.run_constants` (a spring has no run-time constants)."""
    return nm.run_constants(opt, k)


@_inline
def book_start(mem):
    """The loop's bookkeeping: the largest relative energy drift of the samples."""
    return 0.0


@_inline
def book_event(tab, run, mem, P, B, tally):
    """Nothing to book after an event, and no stopping rule: ``(B, False)``."""
    return B, False


@_inline
def book_end(B, tally):
    tally.max_drift = B


__all__ = ["HOOKS", "KIND", "NO_HIT", "accel", "advance", "after", "bar_hit", "bar_now",
           "book_end", "book_event", "book_start", "collide", "energy", "first_root", "force",
           "member_start", "own", "record_samples", "ride_at", "ride_end", "ride_event",
           "run_constants", "search", "sticking_event", "tick", "y_after"]
