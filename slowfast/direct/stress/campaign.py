"""The fuzzing campaign: cases, budgets, checkpoints, reproducers, the summary table.

A campaign is a sequence of *cases*, each fully determined by ``(seed, case index)``:
case ``c`` fuzzes system ``systems[c % n]`` on a table drawn from its parameter ranges
(:func:`.states.draw_params`), with ``members`` members, each with its own mass
(log-uniform in ``[1e-9, 1e-2]``) and a state of a drawn kind (:mod:`.states`), run with
the table's own kernel and the generic one from the same state.

A member's run time is set by a short probe so that it makes about its share of the
case's collision budget (:func:`member_budget`), capped at ``T_CAP`` bar periods,
``EVENT_CAP`` times its budget in boundary events, and ``RUN_EVENTS`` times the events
its probe predicts. Reaching an event limit before time has advanced by
``PROBE_MIN_ADVANCE`` of the span is an ``abort`` violation.

The campaign's counts are checkpointed to ``OUT/stress.json`` after every case (a
rerun with the same seed and systems continues from there); a member with a violation
writes a reproducer ``OUT/reproducers/*.json`` that ``slowfast direct --replay``
reruns to the failing event.
"""

from __future__ import annotations

import dataclasses
import functools
import json
import math
import os
import time
from collections import Counter
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ...cache.state import atomic_write
from ...errors import ParameterError
from ..engine import system_table
from ..kernels import driven_kernel
from ..kernels import get as get_kernel
from .records import KINDS as VIOLATIONS
from .runner import (
    EPS,
    MemberResult,
    MotionOf,
    Tolerances,
    checked_driven_member,
    checked_member,
)
from .states import Setting, draw_kinds, draw_mass, draw_params, draw_state

FORMAT = "slowfast-stress"
REPRODUCER = "slowfast-stress-reproducer"
VERSION = 1
#: longest member run, in bar periods
T_CAP = 200.0
#: flights the probe aims at
PROBE_FLIGHTS = 300.0
#: most events of a probe (it then ends at its last event's time)
PROBE_EVENTS = 1e6
#: a probe that used up PROBE_EVENTS within this fraction of its span did not advance
PROBE_MIN_ADVANCE = 1e-6
#: most boundary events of a member's run, in units of its collision budget
EVENT_CAP = 10.0
#: a member's run ends after this many times the events its probe predicts (a particle
#: creeping along an arc a few ulps from it makes ever more events per unit time)
RUN_EVENTS = 3.0


def kernels_for(table, driven: bool = False) -> list[str]:
    """The table's own kernel (if it has one) and the generic kernel; ``driven``: their
    driven counterparts (``"<own>:driven"`` where the kernel has driven hooks, and
    ``"generic:driven"``)."""
    own = table.kernel or "generic"
    if driven:
        name, _ = driven_kernel(own)
        return ["generic:driven"] if name == "generic" else [name, "generic:driven"]
    if own != "generic" and not get_kernel(own).supports(getattr(table.wall, "kind", "harmonic")):
        own = "generic"  # (it would hand every member to the generic kernel)
    return [own] if own == "generic" else [own, "generic"]


def member_check(kernel: str, motion_of: MotionOf | None = None):
    """``(check, kernel name)``: the checking function of a :func:`kernels_for` name (a
    driven one moves the wall as ``motion_of`` says, :func:`.runner.checked_driven_member`)."""
    if kernel.endswith(":driven"):
        check = functools.partial(checked_driven_member, motion_of=motion_of)
        return check, "generic" if kernel == "generic:driven" else kernel
    return checked_member, kernel


def with_potential(system, potential: str | None, what: str = "--potential"):
    """``system`` with its slow potential replaced by the text ``potential`` (an
    expression in ``y`` and the system's parameters; none: ``system`` itself)."""
    if potential is None:
        return system
    from ...spec.expressions import parse_expression
    from ...spec.symbols import y

    U = parse_expression(potential, what=what, symbols={**system.symbols, "y": y},
                         kind="an expression in y and the system's parameters")
    unknown = sorted(str(s) for s in U.free_symbols if s != y and s.name not in system.symbols)
    if unknown:
        raise ParameterError(f"{what} = {potential!r} names {', '.join(unknown)}, not a "
                             f"parameter of {system.name} (its parameters: "
                             f"{', '.join(system.symbols) or 'none'})")
    return dataclasses.replace(system, potential=U)


def fuzzable(registry) -> list[str]:
    """Installed systems that have a direct-simulation table."""
    return sorted(n for n, s in registry.systems.items() if s.table is not None)


#: the :class:`Totals` figures a checkpoint holds as they are: attribute -> key
_STORED = {**{a: a for a in ("members", "bar_collisions", "events", "failing_members",
                             "worst_drift", "worst_drift_events", "worst_outside", "cpu_s")},
           "worst_drift_1e9": "worst_drift_per_1e9", "worst_ratio": "worst_energy_ratio",
           "worst_bar": "worst_bar_depth", "worst_pos": "worst_position",
           "worst_repair": "worst_kernel_repair", "unresolved": "unresolved_scans",
           "ambiguous": "ambiguous_sides", "zero_dt": "zero_time_events",
           "reflections": "shadow_reflections"}
#: the same, added since the first checkpoints (absent: the attribute's default)
_STORED_LATER = {"sum_drift2_per_event": "sum_drift2_per_event",
                 "drift_members": "drift_members", "capped": "event_capped_members",
                 "compile_s": "compile_s"}


@dataclass
class Totals:
    """The campaign's figures for one (system, kernel) pair."""

    members: int = 0
    tables: set = field(default_factory=set)
    m_min: float = math.inf
    m_max: float = 0.0
    kinds: Counter = field(default_factory=Counter)
    ran: Counter = field(default_factory=Counter)
    bar_collisions: int = 0
    events: int = 0
    violations: Counter = field(default_factory=Counter)
    failing_members: int = 0
    worst_drift: float = 0.0
    worst_drift_events: int = 0
    worst_drift_1e9: float = 0.0
    sum_drift2_per_event: float = 0.0
    drift_members: int = 0
    long_drift: list = field(default_factory=list)
    worst_ratio: float = 0.0
    worst_bar: float = 0.0
    worst_outside: float = 0.0
    worst_pos: float = 0.0
    worst_repair: float = 0.0
    unresolved: int = 0
    ambiguous: int = 0
    zero_dt: int = 0
    reflections: int = 0
    capped: int = 0
    cpu_s: float = 0.0
    compile_s: float = 0.0

    def add(self, table_id: str, m: float, kind: str, r: MemberResult, cpu: float) -> None:
        c = r.checks
        self.members += 1
        self.tables.add(table_id)
        self.m_min, self.m_max = min(self.m_min, m), max(self.m_max, m)
        self.kinds[kind] += 1
        self.ran[r.kernel] += 1
        self.bar_collisions += r.counters["bar_collisions"]
        n = r.events
        self.events += n
        self.violations.update(r.violations)  # (adds the counts)
        self.failing_members += r.n_violations > 0
        if c["worst_drift"] > self.worst_drift:
            self.worst_drift, self.worst_drift_events = c["worst_drift"], n
        if n >= 10_000:
            self.worst_drift_1e9 = max(self.worst_drift_1e9, c["worst_drift"] * math.sqrt(1e9 / n))
            self.sum_drift2_per_event += c["drift_end"] ** 2 / n
            self.drift_members += 1
        if n >= 1e7:
            self.long_drift.append((n, c["drift_end"], c["worst_drift"]))
        for k in ("worst_ratio", "worst_bar", "worst_outside", "worst_pos"):
            setattr(self, k, max(getattr(self, k), c[k]))
        self.worst_repair = max(self.worst_repair, r.max_violation)
        for k in ("unresolved", "ambiguous", "zero_dt", "reflections"):
            setattr(self, k, getattr(self, k) + int(c[k]))
        self.capped += int(r.capped)
        self.cpu_s += cpu

    def as_dict(self) -> dict:
        sigma = (math.sqrt(self.sum_drift2_per_event / self.drift_members) / EPS
                 if self.drift_members else None)
        return {
            "members": self.members, "tables": len(self.tables),
            "masses": [self.m_min, self.m_max] if self.members else None,
            "states": dict(sorted(self.kinds.items())), "kernels_ran": dict(self.ran),
            "bar_collisions": self.bar_collisions, "events": self.events,
            "violations": {k: self.violations.get(k, 0) for k in VIOLATIONS},
            "failing_members": self.failing_members,
            "worst_drift": self.worst_drift, "worst_drift_events": self.worst_drift_events,
            "worst_drift_per_1e9": self.worst_drift_1e9, "drift_sigma_per_event_ulps": sigma,
            "long_members": sorted(self.long_drift, reverse=True)[:8],
            "worst_energy_ratio": self.worst_ratio, "worst_bar_depth": self.worst_bar,
            "worst_outside": self.worst_outside, "worst_position": self.worst_pos,
            "worst_kernel_repair": self.worst_repair, "unresolved_scans": self.unresolved,
            "ambiguous_sides": self.ambiguous, "zero_time_events": self.zero_dt,
            "shadow_reflections": self.reflections, "event_capped_members": self.capped,
            "cpu_s": self.cpu_s, "compile_s": self.compile_s,
            "events_per_s": self.events / self.cpu_s if self.cpu_s else None,
            "collisions_per_s": self.bar_collisions / self.cpu_s if self.cpu_s else None,
        }

    @classmethod
    def from_dict(cls, d: dict) -> Totals:
        t = cls(tables=set(d.get("table_ids", [])), kinds=Counter(d["states"]),
                ran=Counter(d["kernels_ran"]), violations=Counter(d["violations"]),
                long_drift=[tuple(x) for x in d["long_members"]],
                **{a: d[key] for a, key in _STORED.items()},
                **{a: d.get(key, getattr(cls, a)) for a, key in _STORED_LATER.items()})
        if d["masses"]:
            t.m_min, t.m_max = d["masses"]
        return t

    def state(self) -> dict:
        return {**self.as_dict(), "table_ids": sorted(self.tables),
                "sum_drift2_per_event": self.sum_drift2_per_event,
                "drift_members": self.drift_members}


@dataclass
class Campaign:
    """A fuzzing campaign's settings (everything its results depend on)."""

    systems: tuple[str, ...]
    collisions: float
    seed: int = 0
    tables: int = 8
    members: int = 16
    tol: Tolerances = field(default_factory=Tolerances)
    driven: bool = False  # the driven kernels, the wall moved as the free springy bar
    #: the slow potential ``U(y)`` every system is fuzzed with in place of its own
    potential: str | None = None

    def config(self) -> dict:
        cfg = {"systems": list(self.systems), "seed": self.seed, "tables": self.tables,
               "members": self.members, "tolerances": self.tol.as_dict()}
        if self.driven:
            cfg["regime"] = "driven"
        if self.potential:
            cfg["potential"] = self.potential
        return cfg

    def case_budget(self) -> float:
        """Bar collisions per case and kernel."""
        pairs = len(self.systems) * self.tables
        return max(2e4, self.collisions / (2.0 * pairs))


def member_budget(case_budget: float, members: int, index: int) -> float:
    """Member 0 gets a third of the case's budget, the others share the rest."""
    if members == 1:
        return case_budget
    return case_budget / 3.0 if index == 0 else case_budget * 2.0 / 3.0 / (members - 1)


def run_member(setting: Setting, packed, kernel: str, m: float, state, budget: float,
               tol: Tolerances, motion_of: MotionOf | None = None
               ) -> tuple[MemberResult, float, float]:
    """Probe, then the member's run sized to ``budget`` bar collisions:
    ``(result, t_end, max_events)`` (the probe's, if the probe already failed)."""
    period = setting.period
    x0, x1, y0, y1 = setting.table.bounding_box()
    size = math.hypot(x1 - x0, y1 - y0)
    speed = max(math.hypot(state[4], state[5]) if setting.table.d == 2 else abs(state[5]),
                math.sqrt(2 * setting.E))
    t_probe = min(period, PROBE_FLIGHTS * size / speed)
    check, kernel = member_check(kernel, motion_of)
    probe = check(packed, kernel, m, state, t_probe, PROBE_EVENTS, tol, trace=1)
    capped(probe, t_probe)  # the probe's event limit: the probe ends there
    t_seen = probe.trace[-1]["t"] if probe.capped else t_probe
    if probe.n_violations:
        return probe, t_probe, PROBE_EVENTS
    rate = probe.counters["bar_collisions"] / t_seen
    T = budget / rate if rate > 0 else T_CAP * period
    T = min(max(T, t_seen), T_CAP * period)
    per_t = max(probe.events, 1) / t_seen
    T = min(T, max(EVENT_CAP * budget / per_t, t_seen))
    expected = per_t * T
    max_events = float(RUN_EVENTS * expected + 1e5)
    r = check(packed, kernel, m, state, T, max_events, tol, trace=1)
    capped(r, T)
    return r, T, max_events


def capped(r: MemberResult, span: float) -> None:
    """A member that reached its event limit after time had advanced by
    ``PROBE_MIN_ADVANCE`` of its span ended there (``r.capped``), not a violation."""
    if r.violations["abort"] and r.n_violations == 1 and r.trace and \
            r.trace[-1]["t"] > PROBE_MIN_ADVANCE * span:
        r.violations["abort"] = 0
        r.checks.update(first_kind=None, first_event=-1.0)
        r.capped = True


class CampaignError(ParameterError):
    """An output directory that holds something else."""


def _json_default(o):
    if isinstance(o, (np.integer, np.floating)):
        return int(o) if isinstance(o, np.integer) else float(o)
    raise TypeError(type(o))


def write_json(path: Path, obj: dict) -> None:
    atomic_write(path, (json.dumps(obj, indent=1, default=_json_default) + "\n").encode())


def reproducer(setting: Setting, name: str, kernel: str, m: float, state, t_end: float,
               max_events: float, tol: Tolerances, seed: int, case: int, member: int,
               kind: str, r: MemberResult, potential: str | None = None) -> dict:
    return {**({"potential": potential} if potential else {}),
        "format": REPRODUCER, "version": VERSION, "system": name,
        "params": dict(setting.params), "m": m, "kernel": kernel, "ran": r.kernel,
        "state": list(state), "t_end": t_end, "max_events": max_events,
        "tolerances": tol.as_dict(), "seed": seed, "case": case, "member": member,
        "kind": kind, "regime": "driven" if kernel.endswith(":driven") else "springy",
        "event_index": int(r.checks["first_event"]),
        "violation": {"kind": r.checks["first_kind"], "value": r.checks["first_value"]},
        "violations": r.violations, "counters": r.counters,
    }


def run_campaign(c: Campaign, out_dir: str | os.PathLike, registry, progress=None,
                 log=None, motion_of: MotionOf | None = None) -> dict:
    """Run (or continue) campaign ``c``, checkpointing to ``out_dir/stress.json``;
    ``motion_of(k, y_b, v_b)`` builds the prescribed wall of a driven campaign's members
    (``slowfast.driven.motion.free_bar_motion``; a driven campaign needs it)."""
    if c.driven and motion_of is None:
        raise ParameterError("a driven stress campaign needs motion_of (the wall's motion, "
                             "e.g. slowfast.driven.motion.free_bar_motion)")
    out = Path(out_dir)
    ckpt = out / "stress.json"
    totals: dict[str, Totals] = {}
    done = 0
    reproducers: list[str] = []
    wall0 = 0.0
    if ckpt.exists():
        try:
            old = json.loads(ckpt.read_text())
        except (OSError, ValueError) as exc:
            raise CampaignError(f"--out-dir {out}: {ckpt.name} is not a stress checkpoint "
                                f"({exc})") from None
        if not isinstance(old, dict) or old.get("format") != FORMAT:
            raise CampaignError(f"--out-dir {out}: {ckpt.name} is not a stress checkpoint")
        if old.get("config") != c.config():
            raise CampaignError(f"--out-dir {out} holds a campaign with other settings "
                                f"({old.get('config')}); use another directory")
        done = int(old["cases_done"])
        totals = {key: Totals.from_dict(v) for key, v in old["pairs"].items()}
        reproducers = list(old.get("reproducers", []))
        wall0 = float(old.get("wall_s", 0.0))
    out.mkdir(parents=True, exist_ok=True)
    budget = c.case_budget()
    t_start = time.time()

    def total_collisions():
        return sum(t.bar_collisions for t in totals.values())

    def checkpoint(finished: bool):
        summary = {
            "format": FORMAT, "version": VERSION, "config": c.config(),
            "target_collisions": c.collisions, "cases_done": done, "finished": finished,
            "bar_collisions": total_collisions(), "events": sum(t.events for t in totals.values()),
            "violations": sum(sum(t.violations.values()) for t in totals.values()),
            "wall_s": wall0 + time.time() - t_start,
            "pairs": {key: t.state() for key, t in sorted(totals.items())},
            "reproducers": reproducers,
        }
        write_json(ckpt, summary)
        return summary

    while total_collisions() < c.collisions:
        case = done
        name = c.systems[case % len(c.systems)]
        system = with_potential(registry.get(name), c.potential)
        table_no = (case // len(c.systems)) % c.tables
        trng = np.random.default_rng([c.seed, 1, c.systems.index(name), table_no])
        params = draw_params(system, trng)
        table = system_table(system, params)
        packed = table.pack()
        E = system.total_energy(params)
        rng = np.random.default_rng([c.seed, 2, case])
        members = []
        for kind in draw_kinds(Setting(system, params, table, E, 0.0), c.members, rng):
            st = Setting(system, params, table, E, draw_mass(rng))
            members.append((st.m, *draw_state(st, kind, rng), st))
        table_id = f"{name}#{table_no}"
        for kernel in kernels_for(table, c.driven):
            key = f"{name}/{kernel}"
            tot = totals.setdefault(key, Totals())
            # compile (or load) the checking build first: its time is not the kernel's
            t0 = time.process_time()
            m, kind, state, st = members[0]
            check, kname = member_check(kernel, motion_of)
            check(packed, kname, m, state, 0.0, 1.0, c.tol)
            tot.compile_s += time.process_time() - t0
            for i, (m, kind, state, st) in enumerate(members):
                t0 = time.process_time()
                r, T, max_ev = run_member(st, packed, kernel, m, state,
                                          member_budget(budget, c.members, i), c.tol,
                                          motion_of)
                tot.add(table_id, m, kind, r, time.process_time() - t0)
                if r.n_violations:
                    rdir = out / "reproducers"
                    rdir.mkdir(exist_ok=True)
                    path = rdir / f"{name}-{kernel}-s{c.seed}-c{case}-m{i}.json"
                    write_json(path, reproducer(st, name, kernel, m, state, T, max_ev, c.tol,
                                                c.seed, case, i, kind, r, c.potential))
                    reproducers.append(str(path))
                    if log:
                        log(f"violation: {key} case {case} member {i} ({kind}, m = {m:.3g}): "
                            f"{r.checks['first_kind']} at event {int(r.checks['first_event'])}"
                            f" -> {path}")
        done += 1
        summary = checkpoint(False)
        if progress:
            progress(summary)
    return checkpoint(True)


# ---------------------------------------------------------------------- the table
def table_rows(summary: dict) -> list[dict]:
    return [{"table": system, "kernel": kernel, **t} for key, t in summary["pairs"].items()
            for system, kernel in [key.split("/")]]


def markdown_table(summary: dict) -> str:
    """The campaign's table (docs/reliability.md)."""
    head = ("| table | kernel | tables | masses | members (states) | bar collisions | "
            "events | violations | worst drift | drift per 1e9 | checked speed |\n"
            "|---|---|---|---|---|---|---|---|---|---|---|\n")
    lines = []
    for r in table_rows(summary):
        states = ", ".join(f"{k} {v}" for k, v in r["states"].items())
        viol = sum(r["violations"].values())
        lo, hi = r["masses"]
        rate = r["events_per_s"] or 0.0
        lines.append(
            f"| {r['table']} | {r['kernel']} | {r['tables']} | {lo:.1e} .. {hi:.1e} | "
            f"{r['members']} ({states}) | {r['bar_collisions']:.3e} | {r['events']:.3e} | "
            f"{viol} | {r['worst_drift']:.1e} ({r['worst_drift_events']:.1e} events) | "
            f"{r['worst_drift_per_1e9']:.1e} | {rate:.2e} events/s |")
    return head + "\n".join(lines) + "\n"


__all__ = ["Campaign", "CampaignError", "EVENT_CAP", "FORMAT", "PROBE_EVENTS",
           "PROBE_MIN_ADVANCE", "REPRODUCER", "RUN_EVENTS", "T_CAP", "Totals",
           "fuzzable", "kernels_for", "markdown_table", "member_budget", "member_check",
           "reproducer", "run_campaign", "run_member", "table_rows", "with_potential",
           "write_json"]
