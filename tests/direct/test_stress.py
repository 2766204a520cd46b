"""The fuzzer (``slowfast stress``): its checks catch what they should, a 1e7 slice of the
campaign is clean, and every bug it found stays fixed (``tests/direct/reproducers``)."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numba
import numpy as np
import pytest

from slowfast.cli import main
from slowfast.direct import toolkit as tk
from slowfast.direct.stress import numerics as cn
from slowfast.direct.stress.campaign import Campaign, fuzzable, kernels_for, run_campaign
from slowfast.direct.stress.records import KINDS
from slowfast.direct.stress.replay import load_reproducer, replay
from slowfast.direct.stress.runner import (
    EPS,
    Tolerances,
    checked_member,
    checked_run_kernel,
    checking,
)
from slowfast.direct.stress.states import KINDS as STATE_KINDS
from slowfast.direct.stress.states import Setting, draw_params, draw_state
from slowfast.errors import ParameterError
from slowfast.plugins import load

REPRODUCERS = Path(__file__).parent / "reproducers"
#: the CI slice: 1e7 bar collisions on one random table of ``SLICE_SYSTEMS`` (its own
#: kernel and the generic one), seed 0. One system, because each table's checking builds
#: compile afresh in a cold cache (docs/reliability.md: the slice's cost); every installed
#: table gets its 1e7 in the slow test below.
SLICE = 1e7
SLICE_SYSTEMS = ("rob",)


@pytest.fixture(scope="module")
def registry():
    return load()


def _slice(registry, systems, out):
    numba.set_num_threads(1)
    return run_campaign(Campaign(tuple(systems), SLICE, seed=0, tables=1, members=8), out,
                        registry)


@pytest.fixture(scope="module")
def slice_summary(registry, tmp_path_factory):
    return _slice(registry, SLICE_SYSTEMS, tmp_path_factory.mktemp("stress"))


def _assert_clean(s, registry, systems):
    assert s["bar_collisions"] >= SLICE
    assert s["violations"] == 0, {k: v["violations"] for k, v in s["pairs"].items()}
    assert s["reproducers"] == []
    # every table with its own kernel and with the generic one
    want = {f"{n}/{k}" for n in systems
            for k in kernels_for(registry.get(n).table(registry.get(n).resolve({})))}
    assert want == set(s["pairs"]), want ^ set(s["pairs"])
    for key, p in s["pairs"].items():
        assert p["bar_collisions"] > 0, key
        assert p["worst_bar_depth"] < 1e-13 and p["worst_outside"] < 1e-13, key
        assert p["unresolved_scans"] == 0, key
        # the energy error per event is round-off: a fraction of an ulp, no trend
        assert p["drift_sigma_per_event_ulps"] < 1.5, key
        assert p["worst_energy_ratio"] < 1.0, key
        # the kernels ran their own hooks (not only the generic fallback)
        assert key.split("/")[1] in p["kernels_ran"], (key, p["kernels_ran"])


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


def test_slice_of_the_campaign_is_clean(slice_summary, registry):
    _assert_clean(slice_summary, registry, SLICE_SYSTEMS)


@pytest.mark.slow
def test_slice_over_every_table_is_clean(registry, tmp_path):
    """The CI slice over every installed table: 8 (system, kernel) pairs, ~2 min of CPU
    in a cold cache, most of it compiling their checking builds."""
    systems = fuzzable(registry)
    assert {"rob", "stadium", "mushroom"} <= set(systems)
    _assert_clean(_slice(registry, systems, tmp_path), registry, systems)


# ---------------------------------------------------------------------- the checks work
def _setting(registry, name, m=1e-5, seed=0):
    s = registry.get(name)
    p = s.resolve({})
    return Setting(s, p, s.table(p), s.total_energy(p), m)


def _run_with(packed, tab, m, state, t_end, tol=None):
    """The generic kernel's checking build with a (possibly wrong) table record ``tab``."""
    opt = tk.Options(m, False, 1e9)
    st = np.asarray(state, float).reshape(1, 6)
    out = np.empty((3, 1, 2))
    tally = tk.new_tally(1)
    with checking(packed, t_end, tol or Tolerances()) as ctx:
        checked_run_kernel(tk.GENERIC, tab, opt, st, np.array([0.0, t_end]), out, tally,
                           tk.table_module(packed), name="generic")
    return ctx.runs[-1][1]


@pytest.mark.slow  # the fuzzer's own checks: each compiles checking builds
def test_a_kernel_that_crosses_the_bar_is_caught(registry):
    """The kernel's bar rests 1e-8 below the real one: every collision is across it."""
    s = _setting(registry, "sinai")
    packed = s.table.pack()
    rng = np.random.default_rng(1)
    _, state = draw_state(s, "ensemble", rng)
    wrong = tk.generic_table(packed)._replace(rest=packed.bar.rest_height - 1e-8)
    buf = _run_with(packed, wrong, s.m, state, 1.0)
    from slowfast.direct.stress.records import F, read_buffer

    r = read_buffer(buf)
    assert r["violations"]["bar"] > 0 and r["first_kind"] == "bar"
    assert 0.5e-8 < r["worst_bar"] < 2e-8
    assert buf[F["n_energy"]] == 0


def test_a_kernel_that_reflects_where_there_is_no_wall_is_caught(registry):
    """A phantom closed gap across the table: the independent propagation passes through."""
    s = _setting(registry, "sinai")
    packed = s.table.pack()
    _, state = draw_state(s, "ensemble", np.random.default_rng(2))
    wrong = tk.generic_table(packed)._replace(has_gap=True, gh=0.95, gc=0.0, gx=10.0)
    from slowfast.direct.stress.records import read_buffer

    r = read_buffer(_run_with(packed, wrong, s.m, state, 1.0))
    assert r["violations"]["shadow"] > 0


@pytest.mark.slow  # the fuzzer's own checks: each compiles checking builds
def test_the_energy_bound_is_enforced(registry):
    s = _setting(registry, "rob")
    _, state = draw_state(s, "ensemble", np.random.default_rng(3))
    res = checked_member(s.table.pack(), "rob", s.m, state, 2.0, 1e9, Tolerances(e0=0.0, e1=1e-3))
    assert res.violations["energy"] > 0
    ok = checked_member(s.table.pack(), "rob", s.m, state, 2.0, 1e9)
    assert ok.n_violations == 0 and ok.checks["worst_ratio"] < 1.0


def test_bar_scan_finds_a_grazing_double_crossing():
    """A path above the bar at both ends that dips 1e-9 into it in between (a grazing miss)."""
    k = 81.0
    Y, V = 0.1, 0.0  # bar at its top, turning
    # f(t) = a0 + b0 t - y_b(t): choose a0 so the minimum over t of f is -1e-9
    ts = np.linspace(0.0, 0.2, 200001)
    yb = Y * np.cos(9 * ts)
    b0 = -0.05
    a0 = float(np.max(yb - b0 * ts)) - 1e-9
    fmin, it, un = cn.bar_scan(a0, b0, 1.0, Y, V, k, k * 0.1, 0.0, 0.2, 1e-10, 20000)
    assert a0 + b0 * 0.0 - Y > 0 and a0 + b0 * 0.2 - Y * math.cos(1.8) > 0
    assert fmin < -1e-10 and un == 0
    # the same path 1e-9 higher never touches: certified
    fmin, it, un = cn.bar_scan(a0 + 2e-9, b0, 1.0, Y, V, k, k * 0.1, 0.0, 0.2, 1e-10, 20000)
    assert fmin > 0 and un == 0


def test_outside_depth_is_zero_inside_and_on_walls(registry):
    packed = _setting(registry, "stadium").table.pack()
    segs, arcs, disks = packed.segs, packed.arcs, packed.disks
    assert cn.outside_depth(segs, arcs, disks, 0.0, 0.5) == 0.0
    assert cn.outside_depth(segs, arcs, disks, 0.0, 1.0) < 1e-15  # on the cap
    assert cn.outside_depth(segs, arcs, disks, 0.0, 1.0 + 1e-6) == pytest.approx(1e-6, rel=1e-6)
    assert cn.outside_depth(segs, arcs, disks, 3.0, 0.0) == pytest.approx(2.0, rel=1e-12)


# ---------------------------------------------------------------------- states, reproducers
@pytest.mark.parametrize("name", ["rob", "stadium", "mushroom", "sinai"])
def test_every_state_kind_is_drawn_inside_the_table(registry, name):
    s = registry.get(name)
    rng = np.random.default_rng(5)
    p = draw_params(s, rng)
    st = Setting(s, p, s.table(p), s.total_energy(p), 1e-6)
    lo, hi = st.table.y_range
    for kind in STATE_KINDS:
        if kind == "throat" and not st.table.gaps:
            continue
        got = [draw_state(st, kind, rng) for _ in range(10)]
        assert sum(k == kind for k, _ in got) >= 8, kind  # rarely a fallback
        for _, state in got:
            assert lo < state[0] < hi
            assert st.table.inside(np.array([state[2]]), np.array([state[3]]), state[0])[0]


@pytest.mark.parametrize("path", sorted(REPRODUCERS.glob("*.json")), ids=lambda p: p.stem)
def test_found_bugs_stay_fixed(path, registry):
    """Each file made a kernel fail (energy trends: see docs/reliability.md); not any more."""
    rep = load_reproducer(str(path))
    assert rep["violation"]["kind"] in KINDS
    res, again = replay(rep, registry)
    assert not again and res.n_violations == 0, res.violations
    assert res.checks["events"] >= rep["event_index"] - 1


def test_replay_command(tmp_path, capsys):
    path = sorted(REPRODUCERS.glob("rob-*.json"))[0]
    assert main(["direct", "--replay", str(path)]) == 0
    out = capsys.readouterr().out
    assert "no violation (fixed)" in out and "recorded: energy at event 815" in out
    # a reproducer of a violation that still happens: exit 1
    rep = json.loads(path.read_text())
    rep["tolerances"]["e1"] = 1e-3
    rep["tolerances"]["e0"] = 0.0
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps(rep))
    assert main(["direct", "--replay", str(bad)]) == 1
    assert "replayed: energy at event" in capsys.readouterr().out


@pytest.mark.slow  # the fuzzer's own checks: each compiles checking builds
def test_a_failing_member_writes_a_reproducer_that_replays_to_its_event(registry, tmp_path,
                                                                       capsys):
    """A deliberately violated invariant, end to end: a campaign whose energy bound (4 ulp,
    not growing with the events) the kernels' round-off walk crosses after some tens of
    events. Every failing member writes a reproducer under ``OUT/reproducers``, and
    ``slowfast direct --replay`` reruns it to the very event that failed (same kind, same
    event index), stops there and exits 1. (The CI slice's table, so no new compile.)"""
    tight = Tolerances(e0=4.0, e1=0.0)
    c = Campaign(SLICE_SYSTEMS, 1.0, seed=0, tables=1, members=3, tol=tight)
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
    table = system.table(params)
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


def test_not_a_reproducer_is_one_line(tmp_path, capsys):
    for content in ("not json", json.dumps({"format": "slowfast-stress-reproducer"}),
                    json.dumps([1, 2])):
        f = tmp_path / "f.json"
        f.write_text(content)
        with pytest.raises(ParameterError):
            load_reproducer(str(f))
        assert main(["direct", "--replay", str(f)]) == 2
        err = capsys.readouterr().err.strip().splitlines()
        assert len(err) == 1 and "--replay" in err[0]


# ---------------------------------------------------------------------- the fixed numerics
def test_advance_bar_takes_no_biased_rounding_on_short_steps():
    """The root search's refinement steps are 1e-13 .. 1e-9: ``cos`` rounded to the doubles
    near 1 scaled the bar's energy by up to half an ulp per step, always one way."""
    @numba.njit
    def energies(Y, V, k, dt):
        out = np.empty(Y.shape[0] * 2)
        for i in range(Y.shape[0]):
            out[2 * i], out[2 * i + 1] = tk.advance_bar(Y[i], V[i], k, dt[i])
        return out

    rng = np.random.default_rng(0)
    n = 200_000
    k = 101.67414400468768
    phi = rng.uniform(0, 2 * np.pi, n)
    Y, V = np.sqrt(2 * 0.6 / k) * np.cos(phi), -np.sqrt(2 * 0.6) * np.sin(phi)
    L = np.longdouble
    for x2lo, x2hi in ((1.0e-16, 2.0e-16), (1e-17, 1e-8), (1e-30, 1e-17)):
        dt = np.sqrt(np.exp(rng.uniform(np.log(x2lo), np.log(x2hi), n)) / k)
        out = energies(Y, V, k, dt)
        Yo, Vo = out[0::2], out[1::2]
        e = ((L(Vo) ** 2 + k * L(Yo) ** 2) / (L(V) ** 2 + k * L(Y) ** 2) - 1).astype(float) / EPS
        assert abs(e.mean()) < 5 * e.std() / math.sqrt(n) + 1e-3, (x2lo, e.mean())


def test_wall_reflections_are_unbiased(registry):
    """A normalised slanted normal has ``n.n`` a fraction of an ulp from 1, and ``2/(n.n)``
    rounds the same way at every hit: |v| grew or shrank by ~0.3 ulp per reflection."""
    @numba.njit
    def reflect(segs, i, vx, vy):
        ox, oy = np.empty_like(vx), np.empty_like(vy)
        for j in range(vx.shape[0]):
            ox[j], oy[j] = tk.reflect_seg(segs, i, vx[j], vy[j])
        return ox, oy

    rng = np.random.default_rng(1)
    stadium = registry.get("stadium")
    tables = [stadium.table(stadium.resolve({})),
              # a table whose normal makes 2/(n.n) round to 2 + 1 ulp
              stadium.table(json.loads((REPRODUCERS / "stadium-two-nn-rounding-bias.json")
                                       .read_text())["params"])]
    L = np.longdouble
    for table in tables:
        segs = table.pack().segs
        for i in (0, 1):
            n = 200_000
            ang = rng.uniform(0, 2 * np.pi, n)
            sp = np.exp(rng.uniform(0, 10, n))
            vx, vy = sp * np.cos(ang), sp * np.sin(ang)
            keep = segs[i]["nx"] * vx + segs[i]["ny"] * vy < 0
            vx, vy = vx[keep], vy[keep]
            ox, oy = reflect(segs, i, vx, vy)
            e = ((L(ox) ** 2 + L(oy) ** 2) / (L(vx) ** 2 + L(vy) ** 2) - 1).astype(float) / EPS
            assert abs(e.mean()) < 5 * e.std() / math.sqrt(len(e)) + 1e-3, e.mean()


def test_long_bar_steps_take_no_fixed_energy_defect():
    """Trend 2 of commit 3733cb3. For ``k dt^2 >= 5e-3`` the rounded ``(cos, sin/omega)``
    of one ``dt`` (polynomial or libm) has a fixed energy defect
    ``(1 + cm)^2 + k s^2 - 1`` of up to ~1.5 ulp, and the ROB kernel repeats one ``dt``
    (its free legs all last ``(L - lam)/u_p``): +0.13 ulp per leg at m = 1e-2. So for
    each single ``dt`` the mean energy change over bar phases must be zero (on the old
    code it was that ``dt``'s defect)."""
    @numba.njit
    def energies(Y, V, k, dt):
        out = np.empty(Y.shape[0] * 2)
        for i in range(Y.shape[0]):
            out[2 * i], out[2 * i + 1] = tk.advance_bar(Y[i], V[i], k, dt)
        return out

    rng = np.random.default_rng(4)
    L = np.longdouble
    n = 4000
    for k in (81.0, 101.67414400468768, 1.0):
        for x2 in np.exp(rng.uniform(np.log(5e-3), np.log(4.0), 12)):
            dt = float(np.sqrt(x2 / k))
            phi = rng.uniform(0, 2 * np.pi, n)
            Y, V = np.sqrt(2 * 0.6 / k) * np.cos(phi), -np.sqrt(2 * 0.6) * np.sin(phi)
            out = energies(Y, V, k, dt)
            Yo, Vo = out[0::2], out[1::2]
            e = ((L(Vo) ** 2 + k * L(Yo) ** 2) / (L(V) ** 2 + k * L(Y) ** 2) - 1
                 ).astype(float) / EPS
            assert abs(e.mean()) < 6 * e.std() / math.sqrt(n) + 0.01, (k, x2, e.mean())


def test_circle_reflections_are_unbiased(registry):
    """Trend 4 of commit 3733cb3: at hit points found by ``disk_time`` the denominator
    ``q.q`` of ``2 (q.v)/(q.q)`` rounds to the same few doubles next to ``r^2`` with a
    fixed sign of error, and ``|v|`` grew by ~0.04 ulp per hit on the Sinai disk."""
    @numba.njit
    def hits(disks, x, y, vx, vy):
        n = x.shape[0]
        ox, oy = np.full(n, np.nan), np.full(n, np.nan)
        for j in range(n):
            t = tk.disk_time(disks, 0, x[j], y[j], vx[j], vy[j])
            if t < np.inf:
                ox[j], oy[j] = tk.reflect_disk(disks, 0, x[j] + vx[j] * t, y[j] + vy[j] * t,
                                               vx[j], vy[j])
        return ox, oy

    rng = np.random.default_rng(6)
    L = np.longdouble
    sinai = registry.get("sinai")
    for params in ({}, {"r": 0.37, "cy": 0.31}):
        disks = sinai.table(sinai.resolve(params)).pack().disks
        d = disks[0]
        n = 400_000
        ang = rng.uniform(0, 2 * np.pi, n)
        rad = d["r"] * (1.0 + np.exp(rng.uniform(np.log(1e-6), np.log(2.0), n)))
        x, y = d["cx"] + rad * np.cos(ang), d["cy"] + rad * np.sin(ang)
        # aimed at the disk, within its apparent angle
        aim = np.arctan2(d["cy"] - y, d["cx"] - x) + rng.uniform(-1, 1, n) * np.arcsin(
            d["r"] / rad)
        sp = np.exp(rng.uniform(-3, 5, n))
        vx, vy = sp * np.cos(aim), sp * np.sin(aim)
        ox, oy = hits(disks, x, y, vx, vy)
        ok = np.isfinite(ox)
        assert ok.mean() > 0.9
        e = ((L(ox[ok]) ** 2 + L(oy[ok]) ** 2) / (L(vx[ok]) ** 2 + L(vy[ok]) ** 2) - 1
             ).astype(float) / EPS
        assert abs(e.mean()) < 5 * e.std() / math.sqrt(len(e)) + 1e-3, (params, e.mean())


def test_small_impulses_on_the_bar_round_without_bias():
    """The seed-13 finding: a particle of m = 1e-9 chattering on an accelerating bar kicks
    it by nearly the same few ulps of ``v_b`` at every bounce, and round-to-nearest
    rounded those the same way: ~0.5 ulp of energy per collision, one sign. Over a run
    of such kicks (``d`` slowly changing, as in the chatter) the bar's energy error must
    now average to zero; on the old code (``fl(V + d)``) it is the fixed rounding."""
    @numba.njit
    def kicks(V, d, salt):
        out = np.empty(V.shape[0])
        for i in range(V.shape[0]):
            out[i] = tk.impulse(V[i], d[i], salt[i])
        return out

    rng = np.random.default_rng(7)
    n = 100_000
    L = np.longdouble
    for V0, d0 in ((-1.1265202393102616, 3.4e-15), (0.3, -1.7e-16), (2.0, 5.5e-15)):
        V = V0 + rng.uniform(-1e-3, 1e-3, n)
        d = d0 * (1.0 + 1e-6 * np.arange(n) / n)  # persistent sub-ulp fraction
        salt = rng.uniform(-0.5, 0.5, n)
        out = kicks(V, d, salt)
        e = ((L(out) - (L(V) + L(d))) * L(V)).astype(float) / EPS  # energy error, ulp
        assert np.all(np.abs(out - (V + d)) <= np.spacing(np.abs(V + d)) * 1.01)
        assert abs(e.mean()) < 5 * e.std() / math.sqrt(n) + 1e-3, (V0, d0, e.mean())
        old = ((L(V + d) - (L(V) + L(d))) * L(V)).astype(float) / EPS
        assert abs(old.mean()) > 20 * e.std() / math.sqrt(n)  # the test could fail


def test_a_path_through_the_joint_of_two_walls_hits_one(registry):
    """The seed-14 finding: a mushroom member aimed at the joint of the stem's wall and
    the cap's arc (at (h, 0)) missed both by round-off (the segment's parameter just
    above 1, the arc's angle just below 0) and left the table."""
    rep = load_reproducer(str(REPRODUCERS / "mushroom-joint-miss-generic.json"))
    s = registry.get("mushroom")
    packed = s.table(s.resolve(rep["params"])).pack()
    _, _, x, y, vx, vy = rep["state"]
    ts = min(tk.seg_time(packed.segs, i, x, y, vx, vy) for i in range(len(packed.segs)))
    ta = min(tk.arc_time(packed.arcs, j, x, y, vx, vy) for j in range(len(packed.arcs)))
    t = min(ts, ta)
    assert math.isfinite(t)
    assert abs(x + vx * t - packed.arcs[0]["cx"] - packed.arcs[0]["r"]) < 1e-12
    assert abs(y + vy * t) < 1e-12
