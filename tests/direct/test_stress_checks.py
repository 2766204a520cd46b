"""The fuzzer's checks catch what they should, and its states are drawn inside the table."""

from __future__ import annotations

import math

import numpy as np
import pytest

from slowfast.direct import system_table
from slowfast.direct import toolkit as tk
from slowfast.direct.stress import numerics as cn
from slowfast.direct.stress.runner import (
    Tolerances,
    checked_member,
    checked_run_kernel,
    checking,
)
from slowfast.direct.stress.states import KINDS as STATE_KINDS
from slowfast.direct.stress.states import Setting, draw_params, draw_state
from slowfast.plugins import load


@pytest.fixture(scope="module")
def registry():
    return load()


def _setting(registry, name, m=1e-5, seed=0):
    s = registry.get(name)
    p = s.resolve({})
    return Setting(s, p, system_table(s, p), s.total_energy(p), m)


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


@pytest.mark.slow  # the fuzzer's own checks: each compiles checking builds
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
    assert a0 + b0 * 0.0 - Y > 0 and a0 + b0 * 0.2 - Y * math.cos(1.8) > 0
    # the harmonic rotation (no U'), and the same spring integrated as U' = k y (the
    # general wall's independent propagation)
    for kk, uc in ((k, np.zeros(0)), (1.0, np.array([0.0, k]))):
        fmin, it, un = cn.bar_scan(a0, b0, 1.0, Y, V, kk, k * 0.1, 0.0, 0.2, 1e-10, 20000, uc)
        assert fmin < -1e-10 and un == 0
        # the same path 1e-9 higher never touches: certified
        fmin, it, un = cn.bar_scan(a0 + 2e-9, b0, 1.0, Y, V, kk, k * 0.1, 0.0, 0.2, 1e-10,
                                   20000, uc)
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
    st = Setting(s, p, system_table(s, p), s.total_energy(p), 1e-6)
    lo, hi = st.table.y_range
    for kind in STATE_KINDS:
        if kind == "throat" and not st.table.gaps:
            continue
        got = [draw_state(st, kind, rng) for _ in range(10)]
        assert sum(k == kind for k, _ in got) >= 8, kind  # rarely a fallback
        for _, state in got:
            assert lo < state[0] < hi
            assert st.table.inside(np.array([state[2]]), np.array([state[3]]), state[0])[0]
