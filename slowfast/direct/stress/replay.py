"""Reproducers: what a failing member needs to fail again, and its replay.

A reproducer (written by :func:`slowfast.direct.stress.campaign.run_campaign`) is a
JSON file with the system and its parameters (and the potential it was fuzzed with, where
the campaign replaced the description's), the mass, the kernel, the member's
initial state (floats written exactly), its run time and event limit, the
tolerances, the campaign's seed, case and member, and the first violation (kind,
value, event index). :func:`replay` runs the same member with the same checking build
up to that event and reports the violation it finds there, with the last events; a member
clean there runs on to its end.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

from ...errors import ParameterError
from ..engine import system_table
from .campaign import REPRODUCER, VERSION, capped, kernels_for, member_check, with_potential
from .records import MEANING
from .runner import MemberResult, MotionOf, Tolerances

#: Most events a replay runs: a hundred times the largest limit a campaign case sets
#: (its reproducers stop below 1e9), so a damaged or hand-edited index cannot hang it.
MAX_REPLAY_EVENTS = 1e10

#: Longest member a replay runs: campaigns stop members at 200 bar periods (runs of
#: about 1e3 time units on the built-in tables).
MAX_T_END = 1e6

REQUIRED = {"system": str, "params": dict, "m": float, "kernel": str, "state": list,
            "t_end": float, "max_events": float, "tolerances": dict, "event_index": int,
            "violation": dict}


def load_reproducer(path: str, option: str = "--replay") -> dict:
    """The reproducer at ``path``, or :class:`ParameterError` (one line) saying why not."""
    p = Path(path)
    if not str(path).strip():
        raise ParameterError(f"{option} is empty: give a reproducer file (slowfast stress "
                             "writes them under OUT/reproducers/)")
    if p.is_dir():
        raise ParameterError(f"{option} {path}: is a directory, not a reproducer file")
    if not p.is_file():
        raise ParameterError(f"{option} {path}: no such file")
    try:
        rep = json.loads(p.read_text())
    except (OSError, UnicodeDecodeError, ValueError):
        raise ParameterError(f"{option} {path}: not a slowfast stress reproducer "
                             "(not JSON)") from None
    if not isinstance(rep, dict) or rep.get("format") != REPRODUCER:
        raise ParameterError(f"{option} {path}: not a slowfast stress reproducer (no "
                             f"'format': '{REPRODUCER}')")
    if rep.get("version") != VERSION:
        raise ParameterError(f"{option} {path}: reproducer version {rep.get('version')!r} is "
                             f"not {VERSION}, the one this slowfast reads")
    for key, typ in REQUIRED.items():
        v = rep.get(key)
        if not isinstance(v, (int, float) if typ is float else typ) or isinstance(v, bool):
            raise ParameterError(f"{option} {path}: reproducer field {key!r} is missing or "
                                 f"not a {typ.__name__}")
    st = rep["state"]
    if len(st) != 6 or not all(isinstance(v, (int, float)) and math.isfinite(v) for v in st):
        raise ParameterError(f"{option} {path}: reproducer field 'state' must be 6 finite "
                             "numbers (y_b, v_b, x, y, v_x, v_y)")
    if not (0.0 < rep["m"] < 1.0) or not (rep["t_end"] >= 0.0) or rep["event_index"] < 0:
        raise ParameterError(f"{option} {path}: reproducer fields m, t_end or event_index "
                             "out of range")
    for key in ("event_index", "max_events"):
        if not 0 <= rep[key] <= MAX_REPLAY_EVENTS:
            raise ParameterError(f"{option} {path}: reproducer field {key!r} = {rep[key]:.6g} "
                                 f"must lie in [0, {MAX_REPLAY_EVENTS:g}] (the most events a "
                                 "replay runs)")
    if not (math.isfinite(rep["t_end"]) and rep["t_end"] <= MAX_T_END):
        raise ParameterError(f"{option} {path}: reproducer field 't_end' = {rep['t_end']:g} "
                             f"must be a finite time in [0, {MAX_T_END:g}]")
    names = {f.name for f in dataclasses.fields(Tolerances)}
    if set(rep["tolerances"]) != names:
        raise ParameterError(f"{option} {path}: reproducer field 'tolerances' is not "
                             f"slowfast's (it needs exactly {', '.join(sorted(names))})")
    try:
        Tolerances(**rep["tolerances"])
    except (TypeError, ValueError):
        raise ParameterError(f"{option} {path}: reproducer field 'tolerances' is not "
                             "slowfast's") from None
    kind = rep["violation"].get("kind")
    if kind not in MEANING:
        raise ParameterError(f"{option} {path}: reproducer violation kind {kind!r} is not one "
                             f"of {', '.join(sorted(MEANING))}")
    _check_system(rep, f"{option} {path}")
    return rep


def _check_system(rep: dict, where: str) -> None:
    """The system installed, its parameters in range, the kernel one a campaign runs."""
    from ...plugins import registry

    reg = registry()
    system = reg.systems.get(rep["system"])
    if system is None:
        raise ParameterError(f"{where}: system {rep['system']!r} is not installed")
    if system.table is None:
        raise ParameterError(f"{where}: system {rep['system']!r} has no billiard table")
    pot = rep.get("potential")
    if pot is not None and not isinstance(pot, str):
        raise ParameterError(f"{where}: reproducer field 'potential' is not a string")
    system = with_potential(system, pot, f"{where}: reproducer field 'potential'")
    try:
        params = system.resolve(rep["params"])
        table = system_table(system, params)
    except ParameterError as exc:
        fields = "'params'" if pot is None else "'params' or 'potential'"
        raise ParameterError(f"{where}: reproducer field {fields}: {exc}") from None
    known = set(kernels_for(table)) | set(kernels_for(table, driven=True))
    if rep["kernel"] not in known:
        raise ParameterError(f"{where}: reproducer kernel {rep['kernel']!r} is not one of "
                             f"{', '.join(sorted(known))} (the kernels of {rep['system']})")


def replay(rep: dict, registry, trace: int = 12, motion_of: MotionOf | None = None,
           whole: bool = True) -> tuple[MemberResult, bool]:
    """Rerun a reproducer's member to its failing event: ``(result, reproduced)``.

    ``reproduced``: the same kind of violation first appears at the same event (an
    ``abort`` at the event limit the replay itself sets is not one). ``whole``: a member
    clean to that event runs on to its own end (its ``t_end`` and event limit), where a
    trend's violation may now come later; ``False`` stops at the event. ``motion_of``: the
    wall's motion of a driven reproducer (:func:`.campaign.run_campaign`)."""
    system = with_potential(registry.get(rep["system"]), rep.get("potential"))
    params = system.resolve(rep["params"])
    table = system_table(system, params)
    tol = Tolerances(**rep["tolerances"])
    first = rep["event_index"]
    want = rep["violation"].get("kind")
    limit = float(first) if want != "abort" and first > 0 else float(rep["max_events"])
    check, kernel = member_check(rep["kernel"], motion_of)
    res = check(table.pack(), kernel, rep["m"], rep["state"], rep["t_end"], limit, tol, trace=trace)
    if want != "abort" and res.violations.get("abort"):
        res.violations["abort"] -= 1  # the replay's own limit
        if res.checks["first_kind"] == "abort":
            res.checks["first_kind"] = None
    if whole and res.checks["first_kind"] is None and limit < rep["max_events"]:
        res = check(table.pack(), kernel, rep["m"], rep["state"], rep["t_end"],
                    float(rep["max_events"]), tol, trace=max(trace, 1))
        capped(res, rep["t_end"])  # the member's own event limit, as in its campaign
    found = res.checks["first_kind"]
    return res, found == want and int(res.checks["first_event"]) == first


__all__ = ["MAX_REPLAY_EVENTS", "REQUIRED", "load_reproducer", "replay"]
