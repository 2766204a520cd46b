"""``slowfast.stress``: fuzz the direct simulation with every invariant checked.

.. code-block:: python

    import slowfast

    summary = slowfast.stress(["rob"], collisions=1e5, tables=2, out_dir="stress-out")
    summary["violations"], summary["reproducers"]
    found = slowfast.replay_reproducer("stress-out/reproducers/....json")
    found.reproduced

Random tables, masses and initial states run through checking builds of every kernel
(:mod:`slowfast.direct.stress`; docs/howto/validate-a-system.md); ``driven`` fuzzes the
driven kernels instead. The campaign checkpoints to ``out_dir/stress.json`` after every
case (a rerun continues it) and writes a reproducer for each failing member, which
:func:`replay_reproducer` reruns.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from .. import arguments as A  # noqa: N812
from ..errors import ParameterError
from .systems import registry

#: most collisions one campaign may be asked for (about a week on one core)
MAX_COLLISIONS = 1e13


def stress_systems(systems: Sequence[str] | None = None) -> tuple[str, ...]:
    """``systems`` checked (installed, with a direct-simulation table) in order, each once;
    default: every installed system with a table."""
    from ..direct.stress.campaign import fuzzable

    reg = registry()
    known = fuzzable(reg)
    if not systems:
        names: tuple[str, ...] = tuple(known)
    else:
        for w in systems:
            if w not in reg.systems:
                raise ParameterError(f"unknown system {w!r}; known: "
                                     f"{', '.join(sorted(reg.systems))}")
            if w not in known:
                raise ParameterError(f"system {w!r} has no direct-simulation table to fuzz")
        names = tuple(dict.fromkeys(systems))
    if not names:
        raise ParameterError("no installed system has a direct-simulation table")
    return names


def _check(collisions: float, seed: int, tables: int, members: int) -> None:
    try:
        c = float(collisions)
    except (TypeError, ValueError):
        raise ParameterError(f"{A.arg('collisions')} = {collisions!r} must be a number in "
                             f"[1, {MAX_COLLISIONS:g}]") from None
    if not (math.isfinite(c) and 1.0 <= c <= MAX_COLLISIONS):
        raise ParameterError(f"{A.arg('collisions')} = {c} must be a number in "
                             f"[1, {MAX_COLLISIONS:g}]")
    if seed < 0:
        raise ParameterError(f"{A.arg('seed')} = {seed} must be >= 0")
    if not 1 <= tables <= 1000:
        raise ParameterError(f"{A.arg('tables')} = {tables} must be an integer in [1, 1000]")
    if not 1 <= members <= 100_000:
        raise ParameterError(f"{A.arg('members')} = {members} must be an integer in [1, 100000]")


def _out_dir(path: str | Path) -> Path:
    if not str(path).strip():
        raise ParameterError(f"{A.arg('out_dir')} is empty")
    p = Path(path)
    for parent in (p, *p.parents):
        if parent.exists() and not parent.is_dir():
            raise ParameterError(f"{A.arg('out_dir')} {path}: {parent} is a file, not a directory")
    return p


def stress(systems: Sequence[str] | None = None, *, collisions: float = 1e7, seed: int = 0,
           tables: int = 8, members: int = 16, out_dir: str | Path = "slowfast-stress",
           driven: bool = False, potential: str | None = None,
           progress: Callable[[dict], None] | None = None,
           log: Callable[[str], None] | None = None) -> dict[str, Any]:
    """Run (or continue) a fuzzing campaign over ``systems`` (default: every installed
    system with a table) until ``collisions`` bar collisions (the last case is finished).

    ``tables`` random tables per system, drawn in turn; ``members`` members per case and
    kernel, each with its own mass and state; ``seed`` the campaign's seed. ``driven``:
    the driven kernels instead (a prescribed wall). ``potential``: the slow potential
    ``U(y)`` (text, in ``y`` and the systems' parameters, e.g. ``"k**2*y**4/4"``) every
    system is fuzzed with in place of its description's; any polynomial well runs the
    general wall (springy kernels only). ``progress(summary)`` is called after
    every case, ``log(message)`` with what the campaign does. Returns the summary that
    ``out_dir/stress.json`` holds: counts, ``violations`` and the ``reproducers`` written.
    """
    _check(collisions, seed, tables, members)
    out = _out_dir(out_dir)
    names = stress_systems(systems)
    import numba

    from ..direct.engine import system_table
    from ..direct.stress.campaign import Campaign, run_campaign, with_potential
    from ..driven.motion import free_bar_motion

    if potential is not None:
        if driven:
            raise ParameterError(f"{A.arg('potential')} fuzzes the springy kernels; "
                                 f"{A.arg('driven')} moves the wall as prescribed")
        reg = registry()
        for name in names:  # a potential no table can hold is refused before any work
            s = with_potential(reg.get(name), potential, A.arg("potential"))
            system_table(s, s.resolve({}))
    numba.set_num_threads(1)  # one member at a time: one core
    c = Campaign(names, float(collisions), seed=seed, tables=tables, members=members,
                 driven=driven, potential=potential)
    return run_campaign(c, out, registry(), progress=progress, log=log,
                        motion_of=free_bar_motion)


@dataclass
class Replay:
    """A reproducer rerun: the reproducer as written, the rerun member's result
    (:class:`~slowfast.direct.stress.records.MemberResult`) and whether the same violation
    appeared at the same event again."""

    path: str
    reproducer: dict
    result: Any
    reproduced: bool


def replay_reproducer(path: str | Path, *, trace: int = 12) -> Replay:
    """Rerun the reproducer at ``path`` (written by :func:`stress`) to its failing event
    and, clean there, on to the member's end, keeping the last ``trace`` events' counters."""
    from ..direct.stress.replay import load_reproducer, replay
    from ..driven.motion import free_bar_motion

    rep = load_reproducer(str(path), A.arg("replay"))  # its system installed, or refused
    res, again = replay(rep, registry(), trace=trace, motion_of=free_bar_motion)
    return Replay(str(path), rep, res, again)


__all__ = ["MAX_COLLISIONS", "Replay", "replay_reproducer", "stress", "stress_systems"]
