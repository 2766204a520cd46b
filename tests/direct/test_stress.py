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
#: the CI slice: 1e7 bar collisions over every installed table (its own kernel and the
#: generic one), one random table each, seed 0
SLICE = 1e7


@pytest.fixture(scope="module")
def registry():
    return load()


@pytest.fixture(scope="module")
def slice_summary(registry, tmp_path_factory):
    numba.set_num_threads(1)
    c = Campaign(tuple(fuzzable(registry)), SLICE, seed=0, tables=1, members=8)
    return run_campaign(c, tmp_path_factory.mktemp("stress"), registry)


def test_slice_of_the_campaign_is_clean(slice_summary, registry):
    s = slice_summary
    assert s["bar_collisions"] >= SLICE
    assert s["violations"] == 0, {k: v["violations"] for k, v in s["pairs"].items()}
    assert s["reproducers"] == []
    # every table with its own kernel and with the generic one
    want = {f"{n}/{k}" for n in fuzzable(registry)
            for k in kernels_for(registry.get(n).table(registry.get(n).resolve({})))}
    assert want <= set(s["pairs"]), want - set(s["pairs"])
    for key, p in s["pairs"].items():
        assert p["bar_collisions"] > 0, key
        assert p["worst_bar_depth"] < 1e-13 and p["worst_outside"] < 1e-13, key
        assert p["unresolved_scans"] == 0, key
        # the energy error per event is round-off: a fraction of an ulp, no trend
        assert p["drift_sigma_per_event_ulps"] < 1.5, key
        assert p["worst_energy_ratio"] < 1.0, key


def test_the_kernels_ran_their_own_hooks(slice_summary):
    for key, p in slice_summary["pairs"].items():
        kernel = key.split("/")[1]
        assert kernel in p["kernels_ran"], (key, p["kernels_ran"])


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
