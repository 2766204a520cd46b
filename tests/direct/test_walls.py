"""The slow wall comes from the description: harmonic, the general smooth wall, refusals.

The cheap tests build walls and tables in Python (no kernel compile). Those marked slow
compile the generic kernel bound to the general wall (a compile of its own, tens of
seconds) and run short ROB ensembles on it.
"""

from __future__ import annotations

import dataclasses

import numpy as np
import pytest
import sympy as sp

from slowfast.direct import simulate, system_table
from slowfast.direct.engine import _own_kernel, initial_states
from slowfast.direct.walls import Harmonic, Smooth, wall_for
from slowfast.errors import ParameterError
from slowfast.plugins import registry
from slowfast.spec import y

k = sp.Symbol("k", real=True)


def rob_with(potential):
    """The installed ROB description with another potential, and its parameters."""
    rob = registry().get("rob")
    return dataclasses.replace(rob, potential=potential), rob.resolve({})


# ---------------------------------------------------------------------- cheap
def test_a_quadratic_potential_is_the_harmonic_wall_with_k_its_curvature():
    w = wall_for(k * y**2 / 2 + 3, {"k": 49.0})
    assert w == Harmonic(49.0)
    s, p = rob_with(k * y**2 / 2)
    t = system_table(s, p)
    assert t.wall == Harmonic(p["k"]) and t.k == p["k"] and t.pack().wall_kind == "harmonic"


def test_any_other_polynomial_well_is_the_general_wall():
    w = wall_for(k**2 * y**4 / 4, {"k": 2.0}, scale=1.0)
    assert isinstance(w, Smooth) and w.coef == (0.0, 0.0, 0.0, 0.0, 1.0)
    lo, hi = w.reach(1.0)
    assert hi == pytest.approx(1.0) and lo == pytest.approx(-1.0)  # y**4 = 1
    w2 = wall_for(2 * y**2 + y**4, {})
    assert w2.coef == (0.0, 0.0, 2.0, 0.0, 1.0)
    t = system_table(*rob_with(2 * y**2 + y**4))
    assert t.pack().wall_kind == "smooth" and np.isnan(t.pack().k)
    with pytest.raises(ParameterError, match="not on a harmonic spring"):
        _ = t.k


@pytest.mark.parametrize("potential, match", [
    (k * (y - sp.Rational(1, 2))**2 / 2, "minimum at y = 0.5, table rob's bar rests at y = 0: "
                                         "a table that disagrees with the description cannot "
                                         "be built"),
    (y**4 + y**3, "minimum at y = -0.75.*cannot be built"),
    (3 * y, r"U = 3\*y of table rob is linear in y: the bar has no well, and in component "
            r"'free' nothing holds it back.*needs U, or the particle, to confine"),
    (3 * y + y**3, "does not confine"),
    (-y**4, "does not confine"),
    (y**4 - y**2, "minimum at y = -0.707107.*cannot be built"),
    (y**4 - 2 * y**3 + sp.Rational(11, 10) * y**2, "second stationary point at y = 0.63"),
    (sp.cosh(y), "not a polynomial"),
    (y**4, r"bar reaches y = -1 .. 1 .*beyond table rob's bar range \(-1, 1\)"),
])
def test_a_wall_the_table_cannot_hold_is_refused_in_one_line(potential, match):
    s, p = rob_with(potential)
    with pytest.raises(ParameterError, match=match) as exc:
        system_table(s, p)
    assert "\n" not in str(exc.value)


def test_a_plugin_table_has_no_spring_of_its_own():
    from slowfast_rob.table import build_table

    t = build_table({})
    assert t.wall is None
    with pytest.raises(ParameterError, match="no slow wall"):
        simulate(t, 1e-3, 1.0, [0.0], [0.1], [1.0], [0.5], [1.0], [1.0], [0.0, 0.1])


def test_a_specialised_kernel_refuses_the_general_wall_and_the_default_falls_back(capsys,
                                                                              monkeypatch):
    t = system_table(*rob_with(k**2 * y**4 / 4))
    with pytest.raises(ParameterError, match="'rob' direct kernel runs the harmonic wall only"):
        simulate(t, 1e-3, 1.0, [0.0], [0.1], [1.0], [0.5], [1.0], [1.0], [0.0, 0.1],
                 kernel="rob")
    with pytest.raises(ParameterError, match="lanes version runs the harmonic wall only"):
        simulate(t, 1e-3, 1.0, [0.0], [0.1], [1.0], [0.5], [1.0], [1.0], [0.0, 0.1], lanes=8)
    monkeypatch.setattr("slowfast.direct.engine._NOTED", set())
    assert _own_kernel(t, None).name == "generic"
    assert _own_kernel(t, None).name == "generic"
    err = capsys.readouterr().err
    assert err.count("note: the 'rob' direct kernel runs the harmonic wall only") == 1
    harm = system_table(*rob_with(k * y**2 / 2))
    assert _own_kernel(harm, None).name == "rob"


def test_initial_bar_states_lie_on_the_general_walls_level():
    t = system_table(*rob_with(2 * y**2 + y**4))
    y0, v0, *_ = initial_states(t, 1e-3, 1.0, 0.5, 200, np.random.default_rng(1))
    assert np.allclose(0.5 * v0**2 + t.wall.U(y0), 0.5, rtol=0, atol=1e-12)


# ---------------------------------------------------------------------- compiled
def _rob_states(table, m, n, seed):
    return initial_states(table, m, 1.0, 0.5, n, np.random.default_rng(seed))


@pytest.mark.slow  # compiles the generic kernel on the general wall (tens of seconds)
def test_the_general_wall_on_the_harmonic_potential_is_the_harmonic_wall():
    harm = system_table(*rob_with(k * y**2 / 2))
    gen = harm.with_wall(Smooth((0.0, 0.0, 0.5 * harm.k), 1.0, "k y**2/2 (general wall)"))
    tg = np.linspace(0.0, 1.5, 31)
    for m in (1e-3, 1e-5):
        st = _rob_states(harm, m, 16, 3)
        a = simulate(harm, m, 1.0, *st, tg, kernel="generic")
        b = simulate(gen, m, 1.0, *st, tg, kernel="generic")
        assert a.counters["bar_collisions"] > 100
        for key in ("bar_collisions", "wall_events", "sticking_episodes"):
            assert a.counters[key] == b.counters[key], key
        assert np.array_equal(a.diagnostics["events_per_member"],
                              b.diagnostics["events_per_member"])
        assert np.max(np.abs(a.y - b.y)) < 1e-10
        assert np.max(np.abs(a.v - b.v)) < 1e-10
        assert np.max(np.abs(a.E_p - b.E_p)) < 1e-10


@pytest.mark.slow  # compiles the generic kernel on the quartic wall
def test_a_quartic_rob_conserves_energy_and_is_not_the_harmonic_one():
    quartic = system_table(*rob_with(k**2 * y**4 / 4))
    harm = system_table(*rob_with(k * y**2 / 2))
    m = 1e-3
    st_q = _rob_states(quartic, m, 16, 7)
    tg = np.linspace(0.0, 30.0, 61)
    q = simulate(quartic, m, 1.0, *st_q, tg)  # the table's 'rob' kernel falls back
    assert q.counters["bar_collisions"] > 2000
    assert np.max(q.diagnostics["max_energy_drift"]) < 1e-12
    h = simulate(harm, m, 1.0, *_rob_states(harm, m, 16, 7), tg)
    assert q.counters != h.counters
    assert not np.allclose(q.E_p, h.E_p)


@pytest.mark.slow  # compiles the generic kernel on the quartic wall
def test_slowfast_direct_on_a_quartic_rob_runs_the_general_wall(capsys, monkeypatch):
    import json

    from slowfast.cli import main

    quartic = dataclasses.replace(registry().get("rob"), name="rob_quartic",
                                  potential=k**2 * y**4 / 4)
    monkeypatch.setitem(registry().systems, "rob_quartic", quartic)
    monkeypatch.setattr("slowfast.direct.engine._NOTED", set())  # (noted once per process)
    args = ["--m", "1e-3", "--members", "8", "--runs", "2", "--t-max", "2", "--sample-dt",
            "0.5", "--json", "--no-progress"]
    assert main(["direct", "rob_quartic", *args]) == 0
    out, err = capsys.readouterr()
    assert "runs the generic kernel" in err
    q = json.loads(out)
    assert main(["direct", "rob", *args]) == 0
    h = json.loads(capsys.readouterr().out)
    assert q["count_bar_collisions"] > 50 and q["max_energy_drift"] < 1e-12
    assert (q["count_bar_collisions"], q["rates_logfit"]) != (h["count_bar_collisions"],
                                                            h["rates_logfit"])


@pytest.mark.slow  # the ROB's generic kernel on the general wall, as compiled above
def test_the_general_wall_sticks_and_catches_slow_particles_as_the_harmonic_one():
    from slowfast.direct.toolkit.checks import resting_states, slow_states

    harm = system_table(*rob_with(k * y**2 / 2))
    gen = harm.with_wall(Smooth((0.0, 0.0, 0.5 * harm.k), 1.0, "k y**2/2 (general wall)"))
    n = 6
    u = harm.horizontal_speed
    # on top of the bar while it accelerates upwards (y_b < 0), moving along it slowly
    rest = resting_states(harm, np.linspace(-0.15, -0.02, n), np.linspace(-0.2, 0.2, n),
                          np.linspace(0.2, 0.8, n), np.full(n, 0.05 * u))
    slow = slow_states(harm, np.random.default_rng(2), 12, y_scale=0.2)
    tg = np.linspace(0.0, 3.0, 13)
    for st in (rest, slow):
        a = simulate(harm, 1e-3, 1.0, *st, tg, kernel="generic", check_inside=False)
        b = simulate(gen, 1e-3, 1.0, *st, tg, kernel="generic", check_inside=False)
        assert a.counters == {**b.counters, "root_iterations": a.counters["root_iterations"]}
        for f in ("y", "v", "E_p"):
            assert np.max(np.abs(getattr(a, f) - getattr(b, f))) < 1e-10, f
        assert np.max(b.diagnostics["max_energy_drift"]) < 1e-13
        assert np.max(b.diagnostics["max_violation"]) < 1e-12
    assert a.counters["bar_collisions"] > 0
    rest_run = simulate(gen, 1e-3, 1.0, *rest, tg, kernel="generic", check_inside=False)
    assert rest_run.counters["sticking_episodes"] >= n


QUARTIC = Smooth((0.0, 0.0, 0.0, 0.0, 1.0), 1.0, "y**4")
MIXED = Smooth((0.0, 0.0, 2.0, 0.0, 1.0), 1.0, "2 y**2 + y**4")


def _reference(w, Y, V, T):
    """The bar by DOP853 to 1e-13: an integration independent of the wall's series."""
    from scipy.integrate import solve_ivp

    d1 = np.polynomial.polynomial.polyder(np.array(w.coef))
    return solve_ivp(lambda t, s: [s[1], -np.polynomial.polynomial.polyval(s[0], d1)],
                     (0.0, T), [Y, V], method="DOP853", rtol=1e-13, atol=1e-16,
                     dense_output=True)


@pytest.mark.slow  # compiles the general wall's functions (a few seconds) and integrates
@pytest.mark.parametrize("w", [QUARTIC, MIXED], ids=["y4", "2y2+y4"])
def test_the_general_wall_advances_as_an_independent_integration(w):
    # from the rest too, where the quartic's series has only every fourth term: a test of
    # its last two terms alone took a zero pair there for convergence
    import importlib
    import math

    mod = importlib.import_module(w.module())
    p = mod.unpack(w.consts(), 1.0)
    worst = 0.0
    hi = w.reach(1.0)[1]
    for Y in (0.0, 1e-8, 1e-5, 1e-3, 0.3 * hi, 0.9 * hi):
        V = math.sqrt(2.0 * (1.0 - w.U(Y)))
        sol = _reference(w, Y, V, 2.0)
        for dt in (1e-3, 0.05, 0.3, 2.0):
            Ya, Va = mod.advance(Y, V, p, dt)
            Yr, Vr = sol.sol(dt)
            worst = max(worst, abs(Ya - Yr), abs(Va - Vr))
    assert worst < 1e-11


@pytest.mark.slow  # compiles the general wall's root search (a few seconds) and integrates
@pytest.mark.parametrize("w", [QUARTIC, MIXED], ids=["y4", "2y2+y4"])
def test_the_general_walls_root_search_never_steps_over_a_root(w):
    # against an independent reference: the bar by DOP853 to 1e-13, f scanned on a fine grid;
    # paths built to cross the bar at a chosen time with relative speeds down to 1e-7
    # (grazing), some of which cross it earlier, or touch it within TOL first
    import importlib
    import math

    from scipy.optimize import brentq

    from slowfast.direct.toolkit.numerics import TOL

    mod = importlib.import_module(w.module())
    p = mod.unpack(w.consts(), 1.0)
    rng = np.random.default_rng(0)
    exact = touched = 0
    for i in range(150):
        Eb = rng.uniform(0.05, 1.0)
        lo, hi = w.reach(Eb)
        Y = 0.0 if i % 5 == 0 else rng.uniform(lo, hi) * 0.999  # (the rest: a fifth)
        V = math.copysign(math.sqrt(max(2.0 * (Eb - w.U(Y)), 0.0)), rng.uniform(-1, 1))
        T = 6.0
        sol = _reference(w, Y, V, T)
        ts = rng.uniform(0.05, 0.9 * T)
        yb, vb = sol.sol(ts)
        beta = vb - 10.0 ** rng.uniform(-7, 0)
        alpha = yb - beta * ts

        def f(t, alpha=alpha, beta=beta, sol=sol):
            return alpha + beta * t - sol.sol(t)[0]

        if f(0.0) <= 0.0:
            continue
        grid = np.linspace(0.0, T, 200001)
        below = np.flatnonzero(alpha + beta * grid - sol.sol(grid)[0] <= 0.0)
        want = brentq(f, grid[below[0] - 1], grid[below[0]]) if below.size else math.inf
        R = max(-lo, hi) * 1.001
        M2 = mod.poly_abs(p.c, R) * 1.01
        M3 = mod.poly_abs(p.c2, R) * math.sqrt(2.0 * Eb) * 1.01
        t, _, _, _ = mod.first_root(alpha, beta, -1.0, Y, V, p, M2, M3, 0.0, T)
        if abs(t - want) < 1e-7 or (math.isinf(t) and math.isinf(want)):
            exact += 1
        else:  # never later than the first root: a touch within TOL before it
            assert t < want and abs(f(t)) <= 1.5 * TOL, (t, want)
            touched += 1
    assert exact > 50 and touched > 0


@pytest.mark.slow  # the Sinai table's kernels
@pytest.mark.parametrize("kernel", ["generic", None])
def test_a_rider_reaching_the_wall_at_the_bar_end_rides_on(kernel):
    # the Sinai floor spans its box: a particle riding it meets a side wall just where it
    # would leave the bar's span; the wall flips v_x and the ride goes on (it had left the
    # bar there, free on a bar pressing into it: 6e5 chattering hits in 0.05, then the
    # event limit)
    from slowfast.direct.toolkit.checks import resting_states

    t = system_table(registry().get("sinai"), registry().get("sinai").resolve({}))
    st = resting_states(t, np.array([-0.3]), np.array([-0.05]), np.array([0.8]),
                        np.array([3.0]))
    r = simulate(t, 1e-3, 1.0, *st, np.linspace(0.0, 0.8, 5), kernel=kernel,
                 check_inside=False, max_events=1e5)
    assert r.counters["aborted_members"] == 0 and r.counters["wall_events"] == 2
    assert r.counters["bar_collisions"] == 1 and r.counters["sticking_episodes"] == 1
    assert np.max(r.diagnostics["max_energy_drift"]) < 1e-15
