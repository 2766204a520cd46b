"""Every bug the fuzzer found stays fixed (``tests/direct/reproducers``), the replay
command, and the unbiased numerics that fixed them."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numba
import numpy as np
import pytest

from slowfast.cli import main
from slowfast.direct import toolkit as tk
from slowfast.direct.stress.records import KINDS
from slowfast.direct.stress.replay import load_reproducer, replay
from slowfast.direct.stress.runner import (
    EPS,
)
from slowfast.direct.toolkit import obstacles as ob
from slowfast.driven.motion import free_bar_motion
from slowfast.errors import ParameterError
from slowfast.plugins import load

REPRODUCERS = Path(__file__).parent / "reproducers"


@pytest.fixture(scope="module")
def registry():
    return load()


# each replay compiles a checking build of its kernel (7-17 s cold)
@pytest.mark.slow
@pytest.mark.parametrize("path", sorted(REPRODUCERS.glob("*.json")), ids=lambda p: p.stem)
def test_found_bugs_stay_fixed(path, registry):
    """Each file made a kernel fail (energy trends: see docs/reliability.md); not any more,
    to the member's end."""
    rep = load_reproducer(str(path))
    assert rep["violation"]["kind"] in KINDS
    res, again = replay(rep, registry, motion_of=free_bar_motion)
    assert not again and res.n_violations == 0, res.violations
    assert res.checks["events"] >= rep["event_index"] - 1


@pytest.mark.slow  # the ROB's checking build (shared with the replays above)
def test_a_member_clean_to_its_recorded_event_is_replayed_to_its_end(registry):
    """A violation that now comes after the recorded event (a trend made slower) is
    found, not taken for a fix."""
    rep = json.loads(sorted(REPRODUCERS.glob("rob-*.json"))[0].read_text())
    rep["tolerances"].update(e0=8.0, e1=0.0)  # a bound the member crosses some way on
    res, again = replay(rep, registry)
    later = int(res.checks["first_event"])
    assert res.checks["first_kind"] == "energy" and later > 1
    rep["event_index"] = later - 1
    res, again = replay(rep, registry, whole=False)
    assert res.checks["first_kind"] is None and res.checks["events"] == later - 1
    res, again = replay(rep, registry)
    assert not again and res.checks["first_kind"] == "energy"
    assert res.checks["first_event"] == later


@pytest.mark.slow  # the ROB's checking build (9 s cold)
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
            ox[j], oy[j] = ob.segment.reflect(segs, i, 0.0, 0.0, vx[j], vy[j])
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


def test_a_fast_particles_bar_search_takes_no_biased_rounding():
    """The fuzzer's seed-15 finding (case 550, ``sinai-search-anchor-bias-*``): a fast
    particle's search makes one long step, then one of ~2e-16 whose increments are a few
    ulps of ``y_b``, ``v_b``; carried from an anchor moved after the long step, that last
    step rounded with a bias, -0.03 ulp of energy per search (a member drifted linearly,
    1.8e-12 after 1e6 events). Now the bar at the root is one rotation from the search's
    start: over random bar phases the mean energy change of the search is zero."""
    @numba.njit
    def searches(Y, V, k, h, vy, M2, M3):
        out = np.empty(Y.shape[0] * 2)
        for i in range(Y.shape[0]):
            _, out[2 * i], out[2 * i + 1], _ = tk.first_root_b(h, vy, -1.0, Y[i], V[i], k,
                                                               M2, M3, 0.0, 1e300)
        return out

    rng = np.random.default_rng(6)
    L = np.longdouble
    n = 40000
    # on the code before: -0.058 +- 0.003 and +0.016 +- 0.0025 ulp per search
    for k, h in ((3.45, 1.9), (5.0, 2.4)):
        A = np.sqrt(2 * 0.9 / k)
        phi = rng.uniform(0, 2 * np.pi, n)
        Y, V = 0.8 * A * np.cos(phi), -0.8 * np.sqrt(2 * 0.9) * np.sin(phi)
        out = searches(Y, V, k, h, -2e4, k * A, k ** 1.5 * A)
        Yo, Vo = out[0::2], out[1::2]
        e = ((L(Vo) ** 2 + k * L(Yo) ** 2) / (L(V) ** 2 + k * L(Y) ** 2) - 1).astype(float) / EPS
        assert abs(e.mean()) < 4 * e.std() / math.sqrt(n) + 0.003, (k, h, e.mean())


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
    """Trend 4 of commit 3733cb3: at hit points found by ``disk.time`` the denominator
    ``q.q`` of ``2 (q.v)/(q.q)`` rounds to the same few doubles next to ``r^2`` with a
    fixed sign of error, and ``|v|`` grew by ~0.04 ulp per hit on the Sinai disk."""
    @numba.njit
    def hits(disks, x, y, vx, vy):
        n = x.shape[0]
        ox, oy = np.full(n, np.nan), np.full(n, np.nan)
        for j in range(n):
            t = ob.disk.time(disks, 0, x[j], y[j], vx[j], vy[j])
            if t < np.inf:
                ox[j], oy[j] = ob.disk.reflect(disks, 0, x[j] + vx[j] * t, y[j] + vy[j] * t,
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
    ts = min(ob.segment.time(packed.segs, i, x, y, vx, vy) for i in range(len(packed.segs)))
    ta = min(ob.arc.time(packed.arcs, j, x, y, vx, vy) for j in range(len(packed.arcs)))
    t = min(ts, ta)
    assert math.isfinite(t)
    assert abs(x + vx * t - packed.arcs[0]["cx"] - packed.arcs[0]["r"]) < 1e-12
    assert abs(y + vy * t) < 1e-12


def test_relocate_claims_a_particle_a_hair_past_a_joint(registry):
    """The fuzzer's seed-16 finding (case 692, ``mushroom-throat-corner-relocate-*``): with
    the throat open to the cap's full width, a particle reached the joint of the stem wall,
    the diameter and the arc, one ulp past all three ends, and moving out of the stem; the
    repair skipped the wall (its projection fell 1e-16 before the wall's start) and the arc
    (just below its end), so nothing turned it. Within ``END`` of an end they count now."""
    table = registry.get("mushroom").table({})
    pk = table.pack()
    segs, arcs, disks = pk.segs, pk.arcs, pk.disks
    left = int(np.argmin(np.minimum(segs["ax"], segs["bx"])))
    s = segs[left]
    top = (s["ax"], s["ay"]) if s["ay"] > s["by"] else (s["bx"], s["by"])
    x, y = np.nextafter(top[0], -np.inf), top[1]
    vx, vy = -429.0, -405.0  # out through the wall's line, down and to the left
    assert s["nx"] * vx + s["ny"] * vy < 0.0
    tally = np.zeros(1, tk.TALLY)
    x2, y2, vx2, vy2 = ob.relocate((segs, arcs, disks), x, y, vx, vy, tally[0])
    assert tally["wall"][0] == 1
    assert s["nx"] * vx2 + s["ny"] * vy2 > 0.0  # turned back into the stem
    assert math.hypot(vx2, vy2) == pytest.approx(math.hypot(vx, vy), rel=1e-15)
