"""The fuzzer (``slowfast stress``): a failing member writes a reproducer that replays to
its event. (Its checks: ``test_stress_checks.py``; the CI slice over every table:
``test_stress_tables.py``; the bugs it found: ``test_stress_reproducers.py``.)"""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from slowfast.cli import main
from slowfast.direct import system_table
from slowfast.direct.stress.campaign import Campaign, fuzzable, run_campaign
from slowfast.direct.stress.replay import load_reproducer, replay
from slowfast.direct.stress.runner import (
    Tolerances,
)
from slowfast.direct.stress.states import Setting
from slowfast.plugins import load

REPRODUCERS = Path(__file__).parent / "reproducers"
#: the table of the failing-member test (the slice over every table: test_stress_tables.py)
SYSTEMS = ("rob",)


@pytest.fixture(scope="module")
def registry():
    return load()


def test_stress_fuzzes_every_installed_table(registry):
    """``slowfast stress`` with no system names every installed system that has a table:
    the built-ins and the sinai example; the plate example is model-only (no table)."""
    from slowfast.cli.stress import _systems

    names = fuzzable(registry)
    assert names == sorted(n for n, s in registry.systems.items() if s.table is not None)
    assert {"rob", "stadium", "mushroom"} <= set(names)
    assert ("sinai" in names) == ("sinai" in registry.systems)
    assert "plate" not in names
    assert _systems([], registry) == tuple(names)


@pytest.mark.slow  # the fuzzer's own checks: each compiles checking builds
def test_a_failing_member_writes_a_reproducer_that_replays_to_its_event(registry, tmp_path,
                                                                       capsys):
    """A deliberately violated invariant, end to end: a campaign whose energy bound (4 ulp,
    not growing with the events) the kernels' round-off walk crosses after some tens of
    events. Every failing member writes a reproducer under ``OUT/reproducers``, and
    ``slowfast direct --replay`` reruns it to the very event that failed (same kind, same
    event index), stops there and exits 1."""
    tight = Tolerances(e0=4.0, e1=0.0)
    c = Campaign(SYSTEMS, 1.0, seed=0, tables=1, members=3, tol=tight)
    s = run_campaign(c, tmp_path / "out", registry)
    assert s["cases_done"] == 1 and s["violations"] > 0
    paths = [Path(p) for p in s["reproducers"]]
    assert paths and all(p.parent == tmp_path / "out" / "reproducers" for p in paths)
    assert json.loads((tmp_path / "out" / "stress.json").read_text())["reproducers"] == \
        s["reproducers"]
    firsts = set()
    for path in paths:
        rep = load_reproducer(str(path))
        assert rep["violation"]["kind"] == "energy" and rep["tolerances"] == tight.as_dict()
        firsts.add(rep["event_index"])
        res, again = replay(rep, registry)
        assert again, (path.name, res.checks["first_kind"], res.checks["first_event"])
        assert res.checks["first_event"] == rep["event_index"]
        assert res.checks["events"] == rep["event_index"]  # and not one event further
        assert res.checks["first_value"] == rep["violation"]["value"]  # bit for bit
    assert max(firsts) > 5  # not only the first event
    capsys.readouterr()
    rep = json.loads(paths[0].read_text())
    assert main(["direct", "--replay", str(paths[0])]) == 1
    out = capsys.readouterr().out
    ev = rep["event_index"]
    assert f"recorded: energy at event {ev} " in out
    assert f"replayed: energy at event {ev} " in out and out.rstrip().endswith("reproduced")
    assert f"\n    {ev:>6} " in out  # the trace ends at the failing event


@pytest.mark.slow  # the stadium's stem-cap checking build (10 s cold)
def test_a_whispering_gallery_member_is_sized_by_its_events(registry, monkeypatch):
    """Found by the campaign's first run (seed 13, mushroom table 0, a ``grazing-wall``
    start at m = 3e-7, stem-cap kernel): a particle a hair inside an arc, moving along it,
    makes ~1e8 arc events per unit time and no bar collision, and its probe ran into the
    probe's event limit (then 1e8): an ``abort`` violation, though the kernel was right
    (1e8 events, every check clean); then the run sized from a probe of 1e6 events crept
    on, a few ulps from the arc, at ever more events per unit time. The probe now ends at
    ``PROBE_EVENTS`` and sizes the run by the time it reached, a member's run makes at most
    ``EVENT_CAP`` times its budget in events and ends at ``RUN_EVENTS`` times its
    predicted events; an event limit reached before time advanced stays an abort. (The
    stadium reproducers' table, here 1e-12 inside its cap, 5e5 arc events before the
    gallery's end.)"""
    import slowfast.direct.stress.campaign as cp

    rep = json.loads((REPRODUCERS / "stadium-wall-normal-bias.json").read_text())
    system = registry.get("stadium")
    params = system.resolve(rep["params"])
    table = system_table(system, params)
    m, budget = 3e-7, 1e4
    st = Setting(system, params, table, system.total_energy(params), m)
    a = table.arcs[0]
    th, r, sp = 1.5, a.r * (1 - 1e-12), math.sqrt(2 * 0.5 / m)
    state = [0.0, 0.0, a.cx + r * math.cos(th), a.cy + r * math.sin(th), -sp * math.sin(th),
             sp * math.cos(th)]
    monkeypatch.setattr(cp, "PROBE_EVENTS", 2e4)
    res, T, _ = cp.run_member(st, table.pack(), "stem-cap", m, state, budget, Tolerances())
    assert res.n_violations == 0, res.violations
    assert res.counters["bar_collisions"] == 0 and res.counters["arc_events"] > 2e4
    assert res.events <= cp.RUN_EVENTS * cp.EVENT_CAP * budget + 1e5
    # a run that makes more events than its probe predicts ends at its limit, no violation
    monkeypatch.setattr(cp, "RUN_EVENTS", 0.1)
    res, T, max_events = cp.run_member(st, table.pack(), "stem-cap", m, state, 1e5,
                                       Tolerances())
    assert res.capped and res.n_violations == 0 and res.checks["first_kind"] is None
    assert res.events == max_events < cp.EVENT_CAP * 1e5  # before the 1e6 it was sized for
    monkeypatch.setattr(cp, "PROBE_MIN_ADVANCE", 1.0)
    res, T, max_events = cp.run_member(st, table.pack(), "stem-cap", m, state, budget,
                                       Tolerances())
    assert res.violations["abort"] == 1 and res.checks["first_kind"] == "abort"
    assert max_events == 2e4
