"""The lock-step lanes driver (``simulate(..., lanes=K)``) against the scalar kernels.

Three kinds of evidence that the lanes make the scalar kernel's events:

* every event the vectorised step does, along the scalar kernel's own path, is the
  scalar hooks' event with the same state to round-off (``lanes.checks.walk``);
* whole runs from the same states: the same events and samples (the ROB over
  thousands of events per member; the mushroom and stadium, which are chaotic, over
  the first tens of events per member, before round-off is amplified);
* independent ensembles agree statistically over long runs.
"""

import math
import os
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from slowfast.direct import initial_states, simulate
from slowfast.direct import lanes as ln
from slowfast.direct.lanes.checks import walk
from slowfast.errors import ParameterError

from .kernel_checks import assert_same_run, slow_states

# the full tier: the lanes kernels take ~35 s CPU each to compile, and only
# simulate(..., lanes=K) uses them
pytestmark = pytest.mark.slow

KERNEL = {"rob": "rob", "mushroom": "stem-cap", "stadium": "stem-cap"}


def lanes_and_scalar(table, m, state, t_grid, **kw):
    """``(scalar kernel, lanes)`` runs from the same states, and the lanes' statistics."""
    a = simulate(table, m, 1.0, *state, t_grid, **kw)
    b = simulate(table, m, 1.0, *state, t_grid, lanes=8, **kw)
    return a, b, ln.LAST_STATS.copy()


def step_share(stats):
    return stats[1] / stats[1:].sum()


@pytest.mark.parametrize("name", ["rob", "mushroom"])
@pytest.mark.parametrize("m", [1e-7, 1e-5])
def test_every_lane_event_is_the_scalar_hooks_event(tables, name, m):
    """Along the scalar path, each event the step does: same event, same state to 1e-12."""
    table = tables[name]
    st = np.stack(initial_states(table, m, 1.0, 0.1, 32, np.random.default_rng(3)), axis=1)
    n_lane, n, n_exact, bad = walk(KERNEL[name], table, m, st, 60)
    assert not bad, bad[:5]
    assert n_lane > 0.85 * n  # the step did most of the events
    assert n_exact > 0.2 * n_lane  # round-off differences only, most of them none


def test_rob_same_run_over_thousands_of_events(tables):
    """The ROB (not chaotic enough to amplify round-off): same events, samples to 1e-12."""
    table = tables["rob"]
    st = initial_states(table, 1e-7, 1.0, 0.1, 64, np.random.default_rng(4))
    a, b, stats = lanes_and_scalar(table, 1e-7, st, np.linspace(0.0, 1.0, 6))
    assert a.counters["bar_collisions"] > 60 * 1000
    assert_same_run(a, b, atol=1e-12)
    assert step_share(stats) > 0.9


#: short windows: the ROB's stay event for event equal for long, the mushroom's only for
#: its first tens of events per member (chaos amplifies the round-off)
WINDOW = {("rob", 1e-7): 0.05, ("rob", 1e-3): 5.0, ("mushroom", 1e-7): 0.005,
          ("mushroom", 1e-3): 1.0}


@pytest.mark.parametrize("name", ["rob", "mushroom"])
@pytest.mark.parametrize("m", [1e-7, 1e-3])
@pytest.mark.parametrize("fraction", [0.9, 0.1])
def test_same_run_on_short_windows(tables, name, m, fraction):
    """Same events and samples (15 to 150 events per member)."""
    table = tables[name]
    st = initial_states(table, m, 1.0, fraction, 64, np.random.default_rng(4))
    a, b, stats = lanes_and_scalar(table, m, st, np.linspace(0.0, WINDOW[name, m], 5))
    assert_same_run(a, b)
    if m == 1e-7 and fraction == 0.1:
        assert step_share(stats) > 0.5


def test_large_mass_runs_both_ways_with_the_same_events(tables):
    """At m = 1e-3 the ROB's searches are long and many events leave the lanes, so the
    driver's timing runs part of the members in its scalar loop. Which share goes which way
    is measured on the machine (it was 49 % in the loop on one CI machine, most of it on
    ours, 3 % on ours with three test workers on two cores), so the test asserts that both
    ways ran and that the events are the scalar kernel's; the speed of the choice is
    ``benchmarks/bench_lanes.py``'s business."""
    table = tables["rob"]
    st = initial_states(table, 1e-3, 1.0, 0.9, 64, np.random.default_rng(5))
    a, b, stats = lanes_and_scalar(table, 1e-3, st, np.linspace(0.0, 200.0, 5))
    assert_same_run(a, b, atol=1e-12)
    assert stats[1] > 0 and stats[3] > 0


@pytest.mark.parametrize("m", [1e-2, 0.3])
def test_slow_particles(tables, m):
    table = tables["mushroom"]
    st = slow_states(table, np.random.default_rng(9), 40, y_scale=1.6)
    a, b, _ = lanes_and_scalar(table, m, st, np.array([0.0, 1.0, 2.0]))
    assert b.counters["bar_collisions"] > 5
    assert_same_run(a, b, fields=("y", "v"))


def test_sticking(tables):
    """Particles resting on the bar, which accelerates into them: sticking episodes."""
    table = tables["mushroom"]
    y0 = np.array([-0.4, 0.3, -0.1])
    v0 = np.array([0.3, -0.5, 0.4])
    px = np.array([-0.2, 0.0, 0.25])
    py = table.bar.rest_height + y0 + 1e-15
    pvx = np.array([0.05, -0.03, 0.0])
    st = (y0, v0, px, py, pvx, v0 - 1e-14)
    a, b, _ = lanes_and_scalar(table, 1e-3, st, np.linspace(0.0, 10.0, 21), check_inside=False)
    assert b.counters["sticking_episodes"] > 0
    assert_same_run(a, b)


def test_frozen_bar(tables):
    table = tables["mushroom"]
    st = list(initial_states(table, 1e-5, 1.0, 0.5, 40, np.random.default_rng(2)))
    a, b, stats = lanes_and_scalar(table, 1e-5, st, np.array([0.0, 0.05, 0.1]), frozen=True)
    assert_same_run(a, b)
    assert step_share(stats) > 0.5


def test_members_the_shape_cannot_hold_still_run_generic(tables):
    table = tables["mushroom"]
    st = [np.asarray(a, float).copy() for a in
          initial_states(table, 1e-3, 1.0, 0.9, 3, np.random.default_rng(3))]
    st[1][1] += 3.0  # member 1: bar amplitude above l0
    a, b, _ = lanes_and_scalar(table, 1e-3, st, np.array([0.0, 0.05, 0.1]))
    assert_same_run(a, b, fields=("y", "E_p"))


def test_ensembles_agree_over_long_runs(tables):
    """Independent ensembles (scalar and lanes): the bar energy's mean within 4.5 s.e."""
    table = tables["mushroom"]
    n, m = 800, 1e-6
    runs = []
    for seed, lanes in ((12, None), (13, 8)):
        st = initial_states(table, m, 1.0, 0.9, n, np.random.default_rng(seed))
        s = simulate(table, m, 1.0, *st, np.linspace(0.0, 100.0, 5), lanes=lanes)
        assert s.counters["aborted_members"] == 0
        runs.append(0.5 * s.v**2 + 0.5 * table.k * s.y**2)
    a, b = runs
    diff = a.mean(axis=0) - b.mean(axis=0)
    se = np.sqrt(a.var(axis=0) / n + b.var(axis=0) / n)
    assert np.all(np.abs(diff[1:]) < 4.5 * se[1:])
    assert abs(b.mean(axis=0)[-1] - b.mean(axis=0)[0]) > 5 * se[-1]


def test_options_are_checked(tables):
    table = tables["mushroom"]
    st = initial_states(table, 1e-3, 1.0, 0.9, 2, np.random.default_rng(0))
    t = np.array([0.0, 1e-3])
    with pytest.raises(ParameterError, match="lane width"):
        simulate(table, 1e-3, 1.0, *st, t, lanes=3)
    with pytest.raises(ParameterError, match="no lanes version"):
        simulate(table, 1e-3, 1.0, *st, t, kernel="generic", lanes=8)
    assert math.isfinite(simulate(table, 1e-3, 1.0, *st, t).E_p[0, -1])


@pytest.mark.slow
def test_stadium_lanes(tables):
    """The stem-cap lanes on a table without a throat (one more compile: slow)."""
    table = tables["stadium"]
    st = np.stack(initial_states(table, 1e-7, 1.0, 0.1, 32, np.random.default_rng(3)), axis=1)
    n_lane, n, _, bad = walk("stem-cap", table, 1e-7, st, 60)
    assert not bad, bad[:5]
    assert n_lane > 0.85 * n
    st = initial_states(table, 1e-7, 1.0, 0.9, 64, np.random.default_rng(4))
    a, b, _ = lanes_and_scalar(table, 1e-7, st, np.linspace(0.0, 0.005, 5))
    assert_same_run(a, b)


@pytest.mark.slow
def test_the_step_is_vectorised():
    """The compiled lane steps are packed vector arithmetic (compiled afresh: slow).

    The stem-cap step only where the host has AVX-512: on an AVX2-only host (AMD znver3,
    2026-12-22) LLVM leaves it scalar (0 of 350 packed), a known limit of the lanes there
    (docs/performance.md), so it is not compiled there only to be reported.
    """
    names = ("rob", "mushroom") if _avx512() else ("rob",)
    bench = Path(__file__).resolve().parents[2] / "benchmarks"
    code = (f"import sys; sys.path.insert(0, {str(bench)!r}); import bench_lanes as b\n"
            f"for name in {names!r}:\n"
            "    n, ops = b.instruction_mix(b.step_asm(name, 8, 512)[0])\n"
            "    fp = {k: v for k, v in ops.items() if b._FP.match(k[0])}\n"
            "    packed = sum(v for k, v in fp.items() if k[0].endswith('pd') and k[1] != 'xmm')\n"
            "    print(name, packed, sum(fp.values()))\n")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**os.environ, "SLOWFAST_CACHE": "0"})
    found = dict(line.split(maxsplit=1) for line in out.stdout.split("\n") if line)
    assert set(found) == set(names), out.stdout
    for name, counts in found.items():
        packed, total = map(int, counts.split())
        assert packed > 0.8 * total, (name, counts)


def _avx512() -> bool:
    try:
        return " avx512f" in Path("/proc/cpuinfo").read_text()
    except OSError:
        return True  # not Linux: assert as on the machines the lanes were written for


def test_direct_runs_and_the_command_with_lanes_make_the_scalar_kernels_runs(capsys):
    """``direct_runs(..., lanes=8)`` and ``slowfast direct --lanes 8``: the ROB's events
    and curves as the scalar kernel makes them, and the width in the saved attributes."""
    import json

    import slowfast
    from slowfast.testing import run_cli

    kw = dict(m=1e-7, members=40, runs=2, t_max=1.0, progress=False)
    a = slowfast.direct_runs("rob", **kw)
    ln.LAST_STATS[:] = 0.0
    b = slowfast.direct_runs("rob", lanes=8, **kw)
    assert ln.LAST_STATS[1] > 0  # the lanes' step made events: the lanes ran
    assert (a.attrs["lanes"], b.attrs["lanes"]) == (0, 8)
    assert "lanes=8" in b.attrs["call"]
    assert b.attrs["count_bar_collisions"] == a.attrs["count_bar_collisions"] > 20_000
    np.testing.assert_allclose(b.delta_ke, a.delta_ke, rtol=1e-9, atol=1e-12)
    code, out, _ = run_cli(capsys, "direct", "rob", "--m", "1e-7", "--members", "40",
                           "--runs", "2", "--t-max", "1", "--lanes", "8", "--json")
    assert code == 0
    assert json.loads(out)["collisions"] == b.attrs["count_bar_collisions"]


def test_compare_with_lanes_makes_the_plain_comparisons_direct_runs():
    import slowfast

    kw = dict(masses=(1e-7,), ensembles=(0.9,), members=24, runs=1, model_members=8,
              model_runs=1, t_max=1.0, local=True, progress=False)
    a = slowfast.compare("rob", **kw).direct(1e-7, 0.9)
    b = slowfast.compare("rob", lanes=8, **kw).direct(1e-7, 0.9)
    assert (a.attrs["lanes"], b.attrs["lanes"]) == (0, 8)
    assert b.attrs["count_bar_collisions"] == a.attrs["count_bar_collisions"] > 5_000
    np.testing.assert_allclose(b.delta_ke, a.delta_ke, rtol=1e-9, atol=1e-12)


def test_reproduce_with_lanes_says_which_systems_ran_them(tmp_path, capsys, monkeypatch):
    """``reproduce --lanes 8``: lanes where a system's kernel has them (the ROB), one member
    at a time where not (the Sinai example's box-disk kernel), and the report says which."""
    import importlib
    from dataclasses import replace

    from slowfast.plugins import load
    from slowfast.spec.experiments import Experiment, Sizes
    from slowfast.testing import run_cli

    # the module, not the function slowfast.api.reproduce that shadows it
    rp = importlib.import_module("slowfast.api.reproduce")

    reg = load()
    tiny = Sizes(members=16, runs=1, model_members=16, model_runs=1)
    rob = next(e for e in reg.experiments if e.system == "rob")
    reg.experiments = [replace(e, quick=tiny, quick_t_max=1.0, model_t_max=1.0, t_max=1.0,
                               quick_masses=(1e-7,), portrait_m=None, driven=())
                       for e in (rob, Experiment("sinai", 1.0, tiny, tiny, ensembles=(0.9,),
                                                 model=False))]
    monkeypatch.setattr(rp, "registry", lambda: reg)
    ln.LAST_STATS[:] = 0.0
    code, _, err = run_cli(capsys, "reproduce", "--quick", "--local", "--no-progress",
                           "--no-driven", "--lanes", "8", "--out-dir", str(tmp_path))
    assert code == 0, err
    assert ln.LAST_STATS[1] > 0  # the lanes ran (--local: in this process)
    text = (tmp_path / "report.md").read_text()
    assert "--lanes 8" in text
    assert text.count("Direct runs with lanes (K = 8).") == 1
    assert text.count("its kernel has no lanes version") == 1
