"""``slowfast stress`` on the general wall: its independent propagation of the bar, the
states it draws, a wrong wall caught, and ``--potential`` on the command line.

The cheap tests compile only the checks' own numerics (once for every potential: the
coefficients are run-time arrays); those marked slow compile the generic kernel's checking
build on the general wall.
"""

from __future__ import annotations

import dataclasses
import json
import math
from pathlib import Path

import numpy as np
import pytest
import sympy as sp

from slowfast.cli import main
from slowfast.direct import system_table
from slowfast.direct.stress import numerics as cn
from slowfast.direct.stress.campaign import kernels_for, with_potential
from slowfast.direct.stress.states import KINDS, Setting, draw_state
from slowfast.direct.walls import Smooth
from slowfast.errors import ParameterError
from slowfast.plugins import load
from slowfast.spec import y

QUARTIC = "k**2*y**4/4"
MIXED = "k*y**2/2 + 100*y**4"
#: what the first campaigns on the general wall found (kept out of the directory every
#: harmonic reproducer is replayed from: their members now take other paths)
FOUND = Path(__file__).parent / "reproducers" / "general-wall"


@pytest.fixture(scope="module")
def registry():
    return load()


def _setting(registry, potential, m=1e-5):
    s = with_potential(registry.get("rob"), potential)
    p = s.resolve({})
    return Setting(s, p, system_table(s, p), s.total_energy(p), m)


@pytest.mark.parametrize("coef", [(0.0, 0.0, 0.0, 0.0, 1.0), (0.0, 0.0, 2.0, 0.0, 1.0),
                                  (0.0, 0.0, 40.5, 0.0, 100.0)], ids=["y4", "2y2+y4", "rob-mixed"])
def test_the_checks_bar_follows_an_independent_integration(coef):
    """The checks' series (another degree, step rule and evaluation than the wall's) against
    DOP853 to 1e-13, from the rest too (where the quartic's series has every fourth term
    only), over several periods: far inside the checks' tolerances (1e-10)."""
    from scipy.integrate import solve_ivp

    w = Smooth(coef)
    uc = np.array(w.dU)
    d1 = np.polynomial.polynomial.polyder(np.array(coef))
    worst = 0.0
    hi = w.reach(1.0)[1]
    for Y in (0.0, 1e-8, 1e-3, 0.5 * hi, 0.99 * hi):
        V = math.sqrt(2.0 * (1.0 - w.U(Y)))
        sol = solve_ivp(lambda t, s: [s[1], -np.polynomial.polynomial.polyval(s[0], d1)],
                        (0.0, 8.0), [Y, V], method="DOP853", rtol=1e-13, atol=1e-16,
                        dense_output=True)
        for dt in (1e-9, 1e-3, 0.37, 3.0, 8.0):
            Ya, Va = cn.series_advance(Y, V, 1.0, uc, dt)
            Yr, Vr = sol.sol(dt)
            worst = max(worst, abs(Ya - Yr), abs(Va - Vr) / max(1.0, abs(V)))
    assert worst < 1e-11
    # and the harmonic spring, integrated, is its exact rotation
    Yh, Vh = cn.series_advance(0.1, 0.3, 1.0, np.array([0.0, 81.0]), 2.5)
    Ye, Ve = cn.bar_at(0.1, 0.3, 81.0, np.zeros(0), 2.5)
    assert abs(Yh - Ye) < 1e-13 and abs(Vh - Ve) < 1e-12


@pytest.mark.parametrize("potential", [QUARTIC, MIXED])
def test_states_are_drawn_on_the_general_walls_levels(registry, potential):
    st = _setting(registry, potential)
    assert kernels_for(st.table) == ["generic"]  # the ROB kernel runs the harmonic wall only
    assert st.period == pytest.approx(st.system.bar_period(st.params))
    rng = np.random.default_rng(3)
    lo, hi = st.table.y_range
    for kind in KINDS:
        _, (Y, V, x, yy, vx, vy) = draw_state(st, kind, rng)
        assert lo < Y < hi
        Eb = 0.5 * V * V + float(st.table.wall.U(Y))
        assert Eb <= st.E * (1 + 1e-12)
        assert 0.5 * st.m * (vy * vy + (vx * vx if st.table.d == 2 else 0.0)) <= \
            st.E - Eb + 1e-9


@pytest.mark.parametrize("args, match", [
    (["--potential", "k*y**2/2 + c*y**4"], "names c, not a parameter of rob"),
    (["--potential", "2*y"], "linear in y: the bar has no well"),
    (["--potential", "__import__('os')"], "not allowed|unknown function"),
    (["--potential", QUARTIC, "--driven"], "--potential fuzzes the springy kernels"),
])
def test_a_potential_stress_cannot_fuzz_is_refused_in_one_line(args, match, capsys, tmp_path):
    out = tmp_path / "out"
    assert main(["stress", "rob", "--collisions", "10", "--out-dir", str(out), *args]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "Traceback" not in err
    import re

    assert re.search(match, err), err
    assert not out.exists()  # nothing written


def test_a_reproducer_names_its_potential(registry):
    with pytest.raises(ParameterError, match="'potential'"):
        from slowfast.direct.stress.replay import _check_system

        _check_system({"system": "rob", "params": {}, "kernel": "generic",
                       "potential": "y**3"}, "--replay x.json")
    s = with_potential(registry.get("rob"), QUARTIC)
    k = s.symbols["k"]
    assert sp.simplify(s.potential - k**2 * y**4 / 4) == 0


# ---------------------------------------------------------------------- compiled
@pytest.mark.slow  # compiles the generic kernel's checking build on the general wall
def test_a_general_wall_that_moves_wrongly_is_caught(registry, monkeypatch):
    """The checks integrate U themselves: where their U' differs from the wall's by 1e-9
    relative (a wall integrating another potential), the bar at the events is off by more
    than tol_pos, a violation; with the same U the two agree to ~1e-12."""
    from slowfast.direct.stress.runner import checked_member

    st = _setting(registry, MIXED, m=1e-4)
    packed = st.table.pack()
    _, state = draw_state(st, "ensemble", np.random.default_rng(1))
    ok = checked_member(packed, "generic", st.m, state, 5.0, 1e8)
    assert ok.n_violations == 0 and ok.counters["bar_collisions"] > 100
    assert ok.checks["worst_pos"] < 1e-10
    # the checks' U' (Smooth.dU) off by 1e-9; the kernel's (Smooth.consts) stays the true U'
    true_dU = Smooth.dU.fget
    monkeypatch.setattr(Smooth, "dU", property(lambda w: tuple(c * (1 + 1e-9)
                                                              for c in true_dU(w))))
    bad = checked_member(packed, "generic", st.m, state, 5.0, 1e8)
    assert bad.violations["shadow"] > 0 and bad.checks["first_kind"] == "shadow"


@pytest.mark.slow  # a short campaign through the general wall's checking build
def test_stress_fuzzes_a_quartic_rob_from_the_command_line(capsys, tmp_path):
    out = tmp_path / "out"
    args = ["stress", "rob", "--potential", QUARTIC, "--collisions", "2e4", "--tables", "1",
            "--members", "3", "--out-dir", str(out), "--json"]
    assert main(args) == 0
    s = json.loads(capsys.readouterr().out)
    assert s["config"]["potential"] == QUARTIC and s["violations"] == 0
    assert list(s["pairs"]) == ["rob/generic"] and s["bar_collisions"] >= 2e4
    # the checkpoint is the quartic campaign's: the harmonic one is another campaign
    assert main(["stress", "rob", "--collisions", "2e4", "--out-dir", str(out)]) == 2
    assert "holds a campaign with other settings" in capsys.readouterr().err


def test_the_sticking_threshold_follows_the_well_at_the_bars_reach(registry):
    """``STICK_DT`` of the well's period at the bar's reach, as ``sqrt(k)`` sets it on the
    spring: over the ROB's whole scale the quartic's frequency was 40 times too high."""
    w = _setting(registry, QUARTIC).table.wall
    hi = w.reach(w.energy)[1]
    k2 = w.coef[4] * 4.0  # U = k^2 y^4/4
    assert w.omega() == pytest.approx(math.sqrt(3.0 * k2) * hi, rel=1e-3)
    assert dataclasses.replace(w, energy=None).omega() > 5.0 * w.omega()


@pytest.mark.slow  # replays through the general wall's checking build (a compile per table)
@pytest.mark.parametrize("name", ["rob-quartic-chatter-without-sticking-generic",
                                  "rob-quartic-riding-shadow-generic"])
def test_what_the_general_walls_first_campaign_found_replays_clean(registry, name):
    """Seed 0 of ``slowfast stress rob --potential k**2*y**4/4``: a particle 5e-14 above a
    rising bar bounced 1e6 times without sticking (the threshold's frequency was the
    table scale's), its energy trending 0.01 ulp per bounce; and a rider whose bar left the
    independent integration by 4e-9. With the threshold from the bar's reach the first
    sticks at once; the second's path changed with it (not proven fixed: see
    docs/reliability.md)."""
    from slowfast.direct.stress.replay import load_reproducer, replay

    rep = load_reproducer(str(FOUND / f"{name}.json"))
    assert rep["potential"] == QUARTIC
    res, again = replay(rep, registry)
    assert not again and res.n_violations == 0, res.violations
    if "chatter" in name:
        assert res.counters["sticking_episodes"] >= 1


@pytest.mark.slow  # the checking build, and two members of 2e5 and 2.7e5 collisions
@pytest.mark.parametrize("name", ["rob-quartic-turning-energy-trend-generic",
                                  "rob-quartic-turning-energy-trend-2-generic"])
def test_a_particle_chattering_at_the_bars_turning_point_keeps_the_energy(registry, name):
    """Seed 1 of the quartic campaign: a particle chattering on the bar from its turning
    point (2-2.7e5 collisions about 1e-9 apart, then one sticking episode) drifted the
    energy 0.02 ulp per collision to 1.36 times the bound, while the projection took its
    residual from the whole energy's evaluation. Run to the member's end, not only to the
    event of the old violation."""
    from slowfast.direct.stress.campaign import member_check
    from slowfast.direct.stress.replay import load_reproducer
    from slowfast.direct.stress.runner import Tolerances

    rep = load_reproducer(str(FOUND / f"{name}.json"))
    system = with_potential(registry.get(rep["system"]), rep["potential"])
    table = system_table(system, system.resolve(rep["params"]))
    check, kernel = member_check(rep["kernel"], None)
    res = check(table.pack(), kernel, rep["m"], rep["state"], rep["t_end"],
                rep["max_events"], Tolerances(**rep["tolerances"]))
    assert res.counters["bar_collisions"] > 1.5e5 and res.counters["sticking_episodes"] == 1
    assert res.n_violations == 0, res.violations
    assert res.checks["worst_ratio"] < 0.5  # of the bound: 1.36 before


def test_with_potential_keeps_the_description_otherwise(registry):
    rob = registry.get("rob")
    q = with_potential(rob, QUARTIC)
    assert dataclasses.replace(q, potential=rob.potential) == rob
    assert with_potential(rob, None) is rob
