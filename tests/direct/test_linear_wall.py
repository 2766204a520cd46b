"""A linear potential ``U = -g y``: the bar pushed by a constant force, held back by the gas.

The piston here is a box whose floor is the bar, pushed up into the gas by the force
``g``; the particle's vertical motion exchanges energy with it (``d = 1``), and its
component's volume, the box's height above the floor ``top - y``, vanishes at the
ceiling: the particle always stands between the bar and the end its force pushes it
to, so the direct simulation can run it. The ROB with a linear potential cannot (its
particle is beside the bar half the time) and is refused.
"""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest
import sympy as sp

from slowfast.direct import Bar, Segment, Table, simulate, system_table
from slowfast.direct.engine import initial_states
from slowfast.direct.walls import Smooth
from slowfast.errors import ParameterError
from slowfast.plugins import registry
from slowfast.spec import Ergodic, Parameter, System, y

a, top, g, u, E = sp.symbols("a top g u E", real=True)
DEFAULTS = {"a": 1.0, "top": 1.0, "g": 2.0, "u": 3.0, "E": 1.0}


def build_table(params) -> Table:
    p = {**DEFAULTS, **params}
    low = 1.02 * p["E"] / p["g"] + 0.02  # the bar's lowest reach, U = -g y = E, and more
    w, h = p["a"], p["top"]
    segs = (Segment(w, -low, w, h), Segment(w, h, -w, h), Segment(-w, h, -w, -low),
            Segment(-w, -low, w, -low))
    return Table(segments=segs, arcs=(), bar=Bar(-w, w, 0.0), gaps=(), d=1,
                 area_fn=lambda y_b: 2 * w * (h - y_b),
                 perimeter_fn=lambda y_b: 2 * (h - y_b) + 4 * w,
                 horizontal_speed=p["u"], y_range=(-low, h), name="piston", params=p)


PISTON = System(
    name="piston",
    summary="a box whose floor is pushed up into the gas by a constant force (d=1)",
    d=1,
    parameters=tuple(Parameter(n, v, 0.0, math.inf, n, low_open=True)
                     for n, v in DEFAULTS.items()),
    potential=-g * y,
    energy=E,
    components=(Ergodic("gas", top - y, "the box above the floor"),),
    table=build_table,
)


def _run(table, m, members, t, seed=1, samples=41):
    st = initial_states(table, m, 1.0, 0.5, members, np.random.default_rng(seed))
    return st, simulate(table, m, 1.0, *st, np.linspace(0.0, t, samples))


# ---------------------------------------------------------------------- cheap
def test_the_piston_is_the_general_wall_on_a_parabola_held_at_the_ceiling():
    p = PISTON.resolve({})
    t = system_table(PISTON, p)
    assert isinstance(t.wall, Smooth) and t.wall.linear and t.wall.coef == (0.0, -2.0)
    lo, hi = t.wall.reach(1.0)
    assert lo == pytest.approx(-0.5) and hi == pytest.approx(1.0) and hi < 1.0
    assert t.wall.held == (-math.inf, hi)
    assert t.wall.omega() == pytest.approx(math.sqrt(2.0 / max(abs(t.y_range[0]), 1.0)))
    y0, v0, *_ = initial_states(t, 1e-4, 1.0, 0.5, 400, np.random.default_rng(0))
    assert np.allclose(0.5 * v0**2 + t.wall.U(y0), 0.5, rtol=0, atol=1e-12)
    assert np.all((y0 >= lo) & (y0 < hi))


def test_the_bars_period_against_the_gas_is_the_parabolas_for_random_parameters():
    # the shortest orbits sit against the ceiling, where U is large beside E_b - U_min and
    # E_b - U rounds: the quadrature's refinements stopped converging there (38 of 40
    # parameter draws refused); the time up from the turning point is sqrt(2 (b - a) / g)
    rng = np.random.default_rng(0)
    for _ in range(20):
        p = PISTON.resolve({n: v * rng.uniform(0.7, 1.3) for n, v in DEFAULTS.items()})
        bar = PISTON.bar_potential(p)
        assert PISTON.bar_period(p) > 0.0
        for level in (2.0**-10, 0.5):
            E_b = bar.U_min + level * (bar.E - bar.U_min)
            lo, hi = bar.turning_points(E_b)
            assert hi == bar.y_range[1]  # the ceiling
            assert bar.period(E_b) == pytest.approx(2 * math.sqrt(2 * (hi - lo) / p["g"]),
                                                    rel=1e-9)


def test_a_rob_on_a_linear_potential_is_refused_naming_the_component():
    rob = dataclasses.replace(registry().get("rob"), potential=3 * y)
    with pytest.raises(ParameterError, match=r"linear in y: the bar has no well, and in "
                       r"component 'free' nothing holds it back .* y = -1") as exc:
        system_table(rob, rob.resolve({}))
    assert "\n" not in str(exc.value)


# ---------------------------------------------------------------------- compiled
@pytest.mark.slow  # compiles the generic kernel on the linear wall
def test_the_bar_moves_on_the_exact_parabola_and_energy_is_kept():
    t = system_table(PISTON, PISTON.resolve({}))
    # a particle with no vertical motion, far above: the bar flies freely up to it
    Y, V = -0.3, 0.4
    st = tuple(np.array([q]) for q in (Y, V, 0.2, 0.9, 3.0, 0.0))
    tg = np.linspace(0.0, 0.3, 31)
    r = simulate(t, 1e-3, 1.0, *st, tg, check_inside=False)
    # y_b = Y + V t + t^2 (y'' = g = 2) meets the particle at 0.9 only at t = 0.91
    assert np.max(np.abs(r.y[0] - (Y + V * tg + tg**2))) < 4e-16
    assert r.counters["bar_collisions"] == 0
    _, r = _run(t, 1e-4, 64, 20.0)
    assert r.counters["bar_collisions"] > 5e4 and r.counters["aborted_members"] == 0
    assert np.max(r.diagnostics["max_energy_drift"]) < 1e-12
    assert np.all((r.y > -0.5 - 1e-12) & (r.y < 1.0))  # inside the reach, below the ceiling


@pytest.mark.slow  # the linear wall's kernel, as compiled above
def test_the_adiabatic_invariant_is_kept_better_as_m_falls():
    # J = sqrt(E_p) (top - y): its spread over the ensemble after t = 6 shrinks with m
    t = system_table(PISTON, PISTON.resolve({}))
    change = []
    for m in (1e-3, 1e-4, 1e-5):
        _, r = _run(t, m, 48, 6.0, samples=7)
        J = np.sqrt(r.E_p) * (1.0 - r.y)
        change.append(float(np.mean(np.abs(J[:, -1] / J[:, 0] - 1.0))))
    assert change[0] > change[1] > change[2]
    # about sqrt(m) (measured: 0.021 at 1e-3, 0.0024 at 1e-5, a slope of 0.47)
    assert math.log(change[0] / change[2]) / math.log(100.0) > 0.35


@pytest.mark.slow  # the linear wall's kernel, as compiled above
def test_a_particle_bouncing_on_the_pushed_floor_keeps_the_energy():
    """A rider as the linear wall's fuzzing found one (m = 8e-3): the particle bounces on
    the rising floor every 8e-8, nearly the same flight each time. The projection's share
    for ``V``, below an ulp of ``V``, rounded away the same way at every bounce: -0.14 ulp
    of the energy per collision, a drift of 5.8e-12 over this run. Now 6.3e-15."""
    t = system_table(PISTON, PISTON.resolve({}))
    Y, V = -0.14137453687524773, 1.1827221002221797
    st = tuple(np.array([q]) for q in (Y, V, 0.2, t.bar.rest_height + Y + 1e-14, 3.0, V))
    r = simulate(t, 0.008163650542220482, 1.0, *st, np.linspace(0.0, 0.0744, 5),
                 check_inside=False)
    assert r.counters["bar_collisions"] > 3e5 and r.counters["sticking_episodes"] == 0
    assert np.max(r.diagnostics["max_energy_drift"]) < 1e-13


@pytest.mark.slow  # the linear wall's kernel, as compiled above
def test_a_particle_resting_on_the_pushed_floor_rides_it_and_is_thrown_off_at_the_ceiling():
    from slowfast.direct.toolkit.checks import resting_states

    t = system_table(PISTON, PISTON.resolve({}))
    n = 6
    # at rest on the floor, which the force pushes up into it: a ride that only the ceiling
    # ends (the force never changes sign), sliding along to the side walls and back
    st = resting_states(t, np.linspace(-0.4, -0.1, n), np.linspace(-0.2, 0.3, n),
                        np.linspace(-0.8, 0.8, n), np.full(n, 3.0))
    r = simulate(t, 1e-3, 1.0, *st, np.linspace(0.0, 3.0, 13), check_inside=False)
    assert r.counters["sticking_episodes"] >= n and r.counters["bar_collisions"] > 0
    assert r.counters["aborted_members"] == 0
    assert np.max(r.diagnostics["max_energy_drift"]) < 1e-13
    assert np.max(r.diagnostics["max_violation"]) < 1e-12
    assert np.all(r.y < 1.0)


@pytest.mark.slow  # compiles the piston's model kernel
def test_the_model_and_the_direct_simulation_agree_on_the_piston():
    # independent ensembles on the level E_b = E/2: <y>(t) of the averaged motion and of the
    # mechanics at m = 1e-5 within errors at every sample (measured with 2000 members: |z|
    # <= 0.9), while <y> swings by many errors. Members start up to a hair from the ceiling,
    # where the gas's force has no bound: the model's steps are halved there
    from slowfast.model.engine import compile_model

    n, tg = 1000, np.linspace(0.0, 3.0, 13)
    s = compile_model(PISTON).simulate(np.random.default_rng(0), 0.5, n, tg).samples
    assert np.all(np.isfinite(s.y)) and np.all(s.y < 1.0)
    t = system_table(PISTON, PISTON.resolve({}))
    _, r = _run(t, 1e-5, n, 3.0, seed=1, samples=13)
    se = np.hypot(s.y.std(axis=0), r.y.std(axis=0)) / math.sqrt(n)
    assert np.all(np.abs(r.y.mean(axis=0) - s.y.mean(axis=0)) < 4.0 * se)
    assert np.ptp(s.y.mean(axis=0)) > 10 * se.max()
