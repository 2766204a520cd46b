"""The fuzzer on the driven kernels (``slowfast stress --driven``): a slice is clean, and
the driven checks catch a wall in the wrong place and a bookkeeping error."""

from __future__ import annotations

import numba
import numpy as np
import pytest

from slowfast.direct import kernels as kn
from slowfast.direct import system_table
from slowfast.direct import toolkit as tk
from slowfast.direct.stress.campaign import Campaign, kernels_for, run_campaign
from slowfast.direct.stress.replay import load_reproducer, replay
from slowfast.direct.stress.runner import (
    NotCheckableError,
    Tolerances,
    checked_driven_member,
    checked_run_driven,
    checking,
)
from slowfast.direct.stress.states import Setting, draw_state
from slowfast.direct.toolkit import driven as dk
from slowfast.driven.motion import free_bar_motion, motion
from slowfast.errors import ParameterError
from slowfast.plugins import load

#: one mushroom table with the generic driven kernel (the throat following the wall); each
#: checking build costs ~35 CPU-s cold, so the CI slice compiles one (the ROB's driven
#: kernel is fuzzed by `slowfast stress --driven`)
SYSTEMS = ("mushroom",)
SLICE = 1e6


@pytest.fixture(scope="module")
def registry():
    return load()


@pytest.fixture(scope="module")
def driven_slice(registry, tmp_path_factory):
    numba.set_num_threads(1)
    c = Campaign(SYSTEMS, SLICE, seed=0, tables=1, members=6, driven=True)
    return run_campaign(c, tmp_path_factory.mktemp("dstress"), registry,
                        motion_of=free_bar_motion)


def _member(registry, name, kind, seed=1, m=1e-5):
    s = registry.get(name)
    p = s.resolve({})
    table = system_table(s, p)
    st = Setting(s, p, table, s.total_energy(p), m)
    return table, draw_state(st, kind, np.random.default_rng(seed))[1]


def test_bar_motion_is_the_free_springy_bar():
    for yb, vb in [(0.3, -0.2), (-0.1, 0.0), (0.0, 0.5), (0.0, 0.0)]:
        mo = free_bar_motion(2.0, yb, vb)
        if yb or vb:
            assert abs(mo.y(0.0) - yb) < 1e-15 and abs(mo.dy(0.0) - vb) < 1e-15
        t = np.linspace(0.0, 5.0, 11)
        assert np.allclose(mo.d2y(t), -2.0 * np.asarray(mo.y(t)), atol=1e-14)
        # one structure for every state: one compiled checking build
        assert str(mo.structure[0]) == str(free_bar_motion(2.0, 0.7, 0.1).structure[0])


@pytest.mark.slow  # compiles the driven checking builds of two tables
def test_driven_slice_is_clean(driven_slice, registry):
    s = driven_slice
    assert s["bar_collisions"] >= SLICE
    assert s["violations"] == 0, {k: v["violations"] for k, v in s["pairs"].items()}
    want = {f"{n}/{k}" for n in SYSTEMS
            for k in kernels_for(registry.get(n).table(registry.get(n).resolve({})), True)}
    assert want == set(s["pairs"]) == {"mushroom/generic:driven"}
    for key, p in s["pairs"].items():
        assert p["bar_collisions"] > 0, key
        assert p["worst_bar_depth"] < 1e-13 and p["worst_outside"] < 1e-13, key
        assert p["unresolved_scans"] == 0, key
        assert p["worst_energy_ratio"] < 1.0, key
        assert key.split("/")[1] in p["kernels_ran"], (key, p["kernels_ran"])


@pytest.mark.slow  # compiles the mushroom's driven checking build (11 s cold)
def test_a_driven_wall_in_the_wrong_place_is_caught(registry):
    """The kernel's wall rests 1e-8 below the real one: the collisions are across it."""
    table, state = _member(registry, "mushroom", "ensemble")
    packed = table.pack()
    mo = free_bar_motion(packed.k, state[0], state[1])
    run = dk.driven_run(mo, 1.0)
    wrong = dk.driven_table(packed, run)._replace(rest=packed.bar.rest_height - 1e-8)
    out, tally = np.empty((2, 1, 2)), tk.new_tally(1)
    with checking(packed, 1.0, Tolerances()) as ctx:
        checked_run_driven(dk.DRIVEN_GENERIC, wrong, run, np.array([state[2:]]),
                           np.array([0.0, 1.0]), out, tally, wall=dk.wall_module(mo),
                           name="generic")
    from slowfast.direct.stress.records import read_buffer

    r = read_buffer(ctx.runs[-1][1])
    assert tally["bar"][0] > 10
    assert r["violations"]["bar"] > 0 and r["first_kind"] == "bar"
    assert 0.5e-8 < r["worst_bar"] < 2e-8
    assert r["violations"]["energy"] == 0  # the bookkeeping still holds


@pytest.mark.slow  # the mushroom's generic driven checking build (17 s cold)
def test_the_bookkeeping_bound_is_enforced(registry):
    """The driven energy check is live: with a bound of 1e-3 ulp the round-off of the
    work sums crosses it; with the campaign's bound it does not."""
    table, state = _member(registry, "mushroom", "ensemble")
    packed = table.pack()
    ok = checked_driven_member(packed, "generic", 1e-5, state, 2.0, 1e7,
                               motion_of=free_bar_motion)
    assert ok.n_violations == 0 and ok.counters["bar_collisions"] > 10
    assert 0.0 < ok.checks["worst_drift"] < 1e-13
    bad = checked_driven_member(packed, "generic", 1e-5, state, 2.0, 1e7,
                                Tolerances(e0=1e-3, e1=0.0), motion_of=free_bar_motion)
    assert bad.violations["energy"] > 0 and bad.checks["first_kind"] == "energy"


@pytest.mark.slow  # a driven campaign's checking builds (14 s cold)
def test_a_failing_driven_member_replays_to_its_event(registry, tmp_path):
    """A driven reproducer (written with a deliberately tight bound) names its regime and
    replays to the event that failed."""
    tight = Tolerances(e0=4.0, e1=0.0)
    c = Campaign(SYSTEMS, 1.0, seed=0, tables=1, members=2, tol=tight, driven=True)
    s = run_campaign(c, tmp_path / "out", registry, motion_of=free_bar_motion)
    assert s["violations"] > 0 and s["reproducers"]
    for path in s["reproducers"]:
        rep = load_reproducer(path)
        assert rep["regime"] == "driven" and rep["kernel"].endswith(":driven")
        res, again = replay(rep, registry, motion_of=free_bar_motion)
        assert again and res.checks["first_event"] == rep["event_index"]


def test_only_a_harmonic_wall_can_be_checked(registry):
    table, state = _member(registry, "rob", "ensemble")
    packed = table.pack()
    mo = motion("0.1*sin(9*t) + 0.02*sin(18*t)")
    run = dk.driven_run(mo, 1.0)
    with checking(packed, 1.0, Tolerances()), pytest.raises(NotCheckableError, match="harmonic"):
        kn.run_prescribed(kn.GENERIC, packed, run, dk.wall_module(mo), np.array([state[2:]]),
                          np.array([0.0, 1.0]), np.empty((2, 1, 2)), tk.new_tally(1),
                          build=checked_run_driven)


def test_a_driven_campaign_needs_the_walls_motion(registry, tmp_path):
    """The fuzzer's layer holds no motion: a driven campaign without one is refused."""
    c = Campaign(SYSTEMS, 1.0, seed=0, tables=1, members=2, driven=True)
    with pytest.raises(ParameterError, match="motion_of"):
        run_campaign(c, tmp_path / "out", registry)
    assert not (tmp_path / "out").exists()
