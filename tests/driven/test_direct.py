"""The direct simulation of a driven wall (SPEC 9, issue 12 item 4).

* the kernels against a slow, obviously correct twin (plain Python: the wall found by
  scanning ``side (y_p(t) - rest - y(t))`` on a fine grid and bisecting; the motion
  evaluated by sympy's numpy functions; the throat decided at the crossing instant);
* energy bookkeeping: the energy a member gains equals the work ``2 V (V - v)`` of its
  wall collisions, to round-off;
* the ROB's driven kernel makes the same events as the generic one;
* the stopping rule: NaN from the stop on, fit windows end before the first stop;
* the API and the command: the result type, seeds, one-line errors.
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from direct.naive import arc_hit, reflect, seg_hit  # the springy tests' plain-Python geometry

import slowfast
from slowfast.api.systems import system
from slowfast.cli import main
from slowfast.direct.kernels import simulate_driven
from slowfast.driven.direct import check_table_range, initial_states
from slowfast.driven.motion import motion
from slowfast.errors import ParameterError

ROB_MOTION = "0.1*sin(9*t)"
# harmonic and off-centre, at rest at its lowest point y = -0.05 at t = 0; the slow tests
# that need a harmonic wall share it, so they share its builds (each motion structure is
# a build of its own, 7-10 s cold)
OFF_CENTRE = "0.05 - 0.1*cos(9*t)"


# ---------------------------------------------------------------------- the naive twin
def naive_driven(table, mot, state, t_grid, h=2e-4):
    """One member, plain Python: ``E_p`` at ``t_grid`` and the number of wall collisions."""
    x, y, vx, vy = (float(v) for v in state)
    bar, gap = table.bar, (table.gaps[0] if table.gaps else None)
    yb = lambda s: float(mot.y(s))  # noqa: E731
    side = 1.0 if (not bar.two_sided or y >= bar.rest_height + yb(0.0)) else -1.0
    segs = [(s.x0, s.y0, s.x1, s.y1) for s in table.segments]
    arcs = [(a.cx, a.cy, a.r, a.theta0, a.theta1) for a in table.arcs]
    t, out, n_bar, ig = 0.0, [], 0, 0

    def ep():
        return 0.5 * (vy * vy + (vx * vx if table.d == 2 else 0.0))

    while ig < len(t_grid):
        best, what = math.inf, None
        for s in segs:
            ts = seg_hit(s, x, y, vx, vy, t_min=1e-13)
            if ts < best:
                best, what = ts, ("seg", s)
        for a in arcs:
            ta = arc_hit(a, x, y, vx, vy)
            if ta < best:
                best, what = ta, ("arc", a)
        if gap is not None and vy != 0.0:
            tg = (gap.height - y) / vy
            if 1e-13 < tg < best:
                dx = abs(x + vx * tg - gap.center)
                if gap.width(yb(t + tg)) <= dx <= gap.extent:
                    best, what = tg, ("gap", None)
        # the bar, while the particle is over it: scan and bisect
        lo, hi = 0.0, best
        if vx > 0:
            lo, hi = max(0.0, (bar.x_min - x) / vx), min(hi, (bar.x_max - x) / vx)
        elif vx < 0:
            lo, hi = max(0.0, (bar.x_max - x) / vx), min(hi, (bar.x_min - x) / vx)
        if lo < hi:
            s_side = side
            if lo > 0 and bar.two_sided:
                s_side = 1.0 if y + vy * lo >= bar.rest_height + yb(t + lo) else -1.0

            def g(s, s_side=s_side, y=y, vy=vy, t=t):
                return s_side * (y + vy * s - bar.rest_height - yb(t + s))

            s0, tb = lo, math.inf
            while s0 < hi:
                s1 = min(s0 + h, hi)
                if g(s1) <= 0.0 and s_side * (vy - float(mot.dy(t + s1))) < 0:
                    a_, b_ = s0, s1
                    for _ in range(100):
                        c_ = 0.5 * (a_ + b_)
                        if g(c_) > 0:
                            a_ = c_
                        else:
                            b_ = c_
                    tb = a_
                    break
                s0 = s1
            if lo > 0 and lo < best:
                side = s_side
            if tb < best:
                best, what = tb, ("bar", None)
        while ig < len(t_grid) and t_grid[ig] <= t + best:
            out.append(ep())
            ig += 1
        if ig >= len(t_grid):
            break
        t += best
        x += vx * best
        y += vy * best
        kind, obj = what
        if kind == "seg":
            x0, y0, x1, y1 = obj
            vx, vy = reflect(vx, vy, -(y1 - y0), x1 - x0)
        elif kind == "arc":
            vx, vy = reflect(vx, vy, x - obj[0], y - obj[1])
        elif kind == "gap":
            vy = -vy
        else:
            V = float(mot.dy(t))
            vy = 2.0 * V - vy
            n_bar += 1
    return np.array(out), n_bar


def _states(name, mot, eps, n, seed=3):
    table = system(name).table()
    return table, initial_states(table, mot, eps, n, np.random.default_rng(seed))


# ---------------------------------------------------------------------- the kernels
# each motion structure is a build of its own (7-10 s cold): the fast tier keeps one
@pytest.mark.parametrize("motion_text", [
    ROB_MOTION,
    pytest.param(OFF_CENTRE, marks=pytest.mark.slow),
    pytest.param("0.1*sin(9*t) + 0.02*sin(18*t)",  # not harmonic: the Taylor-cache hooks
                 marks=pytest.mark.slow),
])
def test_rob_kernel_matches_the_naive_twin(motion_text):
    """Slow particles (epsilon = 0.1: speed 9 against the wall's 0.9): the ROB's driven
    kernel, with both of its hooks (the springy numerics for a harmonic wall,
    :mod:`slowfast_rob.driven_harmonic`, and the wall cache's for any other), and the
    plain-Python twin make the same collisions and the same energies."""
    mot = motion(motion_text)
    table, st = _states("rob", mot, 0.1, 3)
    t = np.linspace(0.0, 3.0, 7)
    E, W, counts, diag, name = simulate_driven(table, mot, st, t)
    assert name == "rob:driven"
    n_bar = 0
    for i in range(len(st)):
        e_ref, nb = naive_driven(table, mot, st[i], t)
        n_bar += nb
        np.testing.assert_allclose(E[i], e_ref, rtol=1e-7)
    assert counts["bar_collisions"] == n_bar > 20
    assert diag["max_violation"].max() == 0.0


@pytest.mark.slow  # compiles the generic driven kernel for the ROB (11 s cold)
def test_the_harmonic_rob_wall_stays_on_its_motion():
    """The harmonic hooks advance the wall by rotations and set it from the motion every
    ``ANCHOR_EVENTS`` events: after ~90 of those, the energies of fast particles are
    still the generic kernel's (which evaluates the motion at every step) to round-off
    amplified by the dynamics (1.5e-12 measured), and the work balances."""
    from slowfast_rob.driven import ANCHOR_EVENTS

    mot = motion(OFF_CENTRE)
    table, st = _states("rob", mot, 1e-3, 4, seed=5)
    t = np.linspace(0.0, 8.0, 5)
    Eg, _, cg, _, _ = simulate_driven(table, mot, st, t, kernel="generic")
    Er, Wr, cr, dr, _ = simulate_driven(table, mot, st, t)
    assert cr["bar_collisions"] > 90 * ANCHOR_EVENTS
    assert cr["bar_collisions"] == cg["bar_collisions"]
    np.testing.assert_allclose(Er, Eg, rtol=1e-10)
    assert np.max(dr["bookkeeping_error"]) < 1e-13


@pytest.mark.slow  # compiles the generic driven kernel for the mushroom (13 s cold)
def test_the_generic_kernel_matches_the_naive_twin_on_the_mushroom():
    """The throat opens and closes with y(t) = sin t; walls, arc, gap and floor. (The
    mushroom's table has no driven kernel of its own: its stem-cap kernel is springy.)"""
    mot = motion("sin(t)")
    table, st = _states("mushroom", mot, 0.2, 3)
    t = np.linspace(0.0, 6.0, 7)
    E, W, counts, diag, name = simulate_driven(table, mot, st, t)
    assert name == "generic"
    n_bar = 0
    for i in range(len(st)):
        e_ref, nb = naive_driven(table, mot, st[i], t, h=1e-3)
        n_bar += nb
        np.testing.assert_allclose(E[i], e_ref, rtol=1e-7)
    assert counts["bar_collisions"] == n_bar > 5 and counts["gap_events"] > 0


@pytest.mark.parametrize("name, motion_text, eps", [
    ("rob", ROB_MOTION, 1e-2),
    # a generic driven build for its table, 10-20 s cold (the stadium's is the same kernel
    # on another cap: not compiled a second time for this check)
    pytest.param("mushroom", "sin(t)", 1e-2, marks=pytest.mark.slow),
])
def test_energy_gain_is_the_work_of_the_wall(name, motion_text, eps):
    """E_p(t) - E_p(0) = sum of 2 V (V - v) over the member's wall collisions, to round-off
    (the kernels book the work apart from the velocities they update)."""
    mot = motion(motion_text)
    table, st = _states(name, mot, eps, 16)
    t = np.linspace(0.0, 20.0, 41)
    E, W, counts, diag, _ = simulate_driven(table, mot, st, t)
    assert counts["bar_collisions"] > 1000
    gain = E - E[:, :1]
    assert np.all(np.abs(gain - W) <= 1e-11 * np.maximum.accumulate(E, axis=1))
    assert np.max(diag["bookkeeping_error"]) < 1e-11
    assert np.ptp(np.log(E[:, -1] / E[:, 0])) > 0.01  # the energies did change


@pytest.mark.slow
def test_rob_kernel_makes_the_generic_kernels_events():
    mot = motion(OFF_CENTRE)
    table, st = _states("rob", mot, 1e-2, 16)
    t = np.linspace(0.0, 5.0, 11)
    Eg, _, cg, _, ng = simulate_driven(table, mot, st, t, kernel="generic")
    Er, _, cr, _, nr = simulate_driven(table, mot, st, t)
    assert (ng, nr) == ("generic", "rob:driven")
    for key in ("bar_collisions", "wall_events", "sticking_episodes"):
        assert cg[key] == cr[key], key
    np.testing.assert_allclose(Er, Eg, rtol=1e-6)


@pytest.mark.slow
@pytest.mark.parametrize("kernel", ["generic", None])
def test_a_particle_at_rest_on_an_accelerating_wall_rides_it(kernel):
    """y = 0.05 - 0.1 cos 9t accelerates upwards into a particle resting on it at t = 0:
    the particle rides the wall (v_y = y'(t)) until y'' = 0 at t = pi/18 and leaves with
    the wall's top speed 0.9; the ride's work is booked."""
    mot = motion(OFF_CENTRE)
    table = system("rob").table()
    st = np.array([[0.6, -0.05, -table.horizontal_speed, 0.0]])
    t = np.array([0.0, 0.05, 0.15, 0.2])
    E, W, counts, diag, _ = simulate_driven(table, mot, st, t, kernel=kernel)
    assert counts["sticking_episodes"] == 1
    v = 0.9 * np.sin(9 * t[:3])
    np.testing.assert_allclose(E[0, :3], 0.5 * v * v, rtol=1e-12, atol=1e-300)
    np.testing.assert_allclose(E[0, 3], 0.5 * 0.81, rtol=1e-12)
    np.testing.assert_allclose(W[0], E[0], rtol=1e-12)


# ---------------------------------------------------------------------- the stopping rule
def test_stopping_rule_and_the_fit_window():
    """Members that reach E_p/E_p(0) = stop_ratio are NaN from then on; each run's fit
    window ends at the last sample with the whole ensemble, before its first stop."""
    rs = slowfast.drive_runs("rob", motion=ROB_MOTION, method="direct", epsilon=1e-2,
                             members=40, runs=2, t_max=30.0, stop_ratio=3.0, seed=2,
                             progress=False)
    assert rs.method == "direct" and rs.attrs["epsilon"] == 1e-2
    assert rs.attrs["stop_ratio"] == 3.0 and rs.attrs["count_stopped_members"] > 0
    n = rs.curves["members_in_average"]
    assert n[:, 0].tolist() == [40, 40] and np.all(np.diff(n, axis=1) <= 0) and n.min() < 40
    first_stop = float(rs.attrs["first_stop_time"])
    for r in range(2):
        end = rs.windows[r, 1]
        assert np.all(n[r][rs.t <= end] == 40)
        assert end < rs.t[np.argmax(n[r] < 40)]
    assert rs.windows[:, 1].min() <= first_stop + rs.t[1]
    snap = rs.snapshots[:, -1, :]  # at t_max: stopped members are NaN
    assert np.isnan(snap).sum() == 80 - n[:, -1].sum()
    assert np.all(np.nanmax(snap) <= math.log(3.0) + 1.0)


# ---------------------------------------------------------------------- API and command
def test_drive_runs_direct_is_the_same_result_type_and_reproducible(tmp_path):
    kw = dict(motion=ROB_MOTION, method="direct", epsilon=1e-2, members=30, runs=2, t_max=8.0,
              seed=5, progress=False)
    a = slowfast.drive_runs("rob", **kw)
    b = slowfast.drive_runs("rob", **kw)
    np.testing.assert_array_equal(a.curves["mean_log_energy"], b.curves["mean_log_energy"])
    assert a.attrs["kernel"] == "rob:driven" and a.attrs["count_bar_collisions"] > 0
    assert a.attrs["max_bookkeeping_error"] < 1e-11
    assert a.attrs["particle_speed"] == pytest.approx(90.0, rel=1e-5)
    s = a.summary()
    assert {"log_energy_rate", "mean_energy_rate", "log_energy_rate_std", "epsilon"} <= set(s)
    path = a.to_netcdf(tmp_path / "d.nc")
    back = slowfast.driven.results.open_drive_results(path)
    assert back.method == "direct" and back.attrs["epsilon"] == 1e-2
    # the default sample grid is the model's (every multiple of the motion's period)
    m = slowfast.drive_runs("rob", motion=ROB_MOTION, members=20, runs=1, t_max=8.0,
                            progress=False)
    np.testing.assert_allclose(m.t, a.t)
    assert m.fit_stride == a.fit_stride


def _cli(capsys, *args):
    code = main(["drive", *args])
    out = capsys.readouterr()
    return code, out.out, out.err


@pytest.mark.parametrize("args, message", [
    (["rob", "--motion", ROB_MOTION, "--method", "direct"],
     "--method direct needs --epsilon"),
    (["rob", "--motion", ROB_MOTION, "--method", "direct", "--epsilon", "1"],
     "--epsilon = 1.0 must lie in (0, 1)"),
    (["rob", "--motion", ROB_MOTION, "--method", "direct", "--epsilon", "-0.1"],
     "--epsilon = -0.1 must lie in (0, 1)"),
    (["rob", "--motion", "0.2*sin(9*t)", "--method", "direct", "--epsilon", "0.01"],
     "outside the allowed range"),
    (["rob", "--motion", ROB_MOTION, "--method", "direct", "--epsilon", "0.01", "--phase",
      "synchronised"], "the model's conventions"),
])
def test_bad_direct_input_is_one_line_exit_2(capsys, args, message):
    code, _, err = _cli(capsys, *args)
    assert code == 2
    assert err.count("\n") == 1 and err.startswith("slowfast drive: error: "), err
    assert message in err, err


def test_a_motion_that_leaves_the_tables_range_is_refused():
    table = system("rob").table()
    with pytest.raises(ParameterError, match="outside the bar positions"):
        check_table_range(table, motion("1.5*sin(t)"), 10.0)
    check_table_range(table, motion(ROB_MOTION), 10.0)


def test_cli_direct_text_and_json(capsys):
    code, out, err = _cli(capsys, "rob", "--motion", ROB_MOTION, "--method", "direct",
                          "--epsilon", "0.01", "--members", "20", "--runs", "2", "--t-max",
                          "5", "--no-progress")
    assert code == 0, err
    assert "driven direct" in out and "epsilon 0.01 (particle speed 90)" in out
    code, out, err = _cli(capsys, "rob", "--motion", ROB_MOTION, "--method", "direct",
                          "--epsilon", "0.01", "--members", "20", "--runs", "2", "--t-max",
                          "5", "--json", "--no-progress")
    import json

    d = json.loads(out)
    assert d["method"] == "direct" and d["epsilon"] == 0.01 and d["log_energy_rate"] == \
        pytest.approx(d["log_energy_rates"][0] / 2 + d["log_energy_rates"][1] / 2)


def test_drive_runs_direct_goes_through_the_checked_simulation(monkeypatch):
    # one path: the runs of drive_runs(method="direct") are simulate_driven's, whose checks
    # of the states and the sample grid they share (no kernel runs: the call is stopped)
    import slowfast.direct.kernels as kernels

    seen = {}

    class ReachedError(Exception):
        pass

    def stop(table, mot, state0, t_grid, **kw):
        seen.update(kw, members=state0.shape[0], samples=len(t_grid))
        raise ReachedError

    monkeypatch.setattr(kernels, "simulate_driven", stop)
    with pytest.raises(ReachedError):
        slowfast.drive_runs("rob", motion=ROB_MOTION, method="direct", epsilon=0.01,
                            members=3, runs=1, t_max=1.0, stop_ratio=50.0, progress=False)
    assert seen["members"] == 3 and seen["stop_ratio"] == 50.0 and seen["t_max"] == 1.0
