"""Checks for a specialised direct kernel against the generic one (for kernel authors' tests).

A kernel written on the toolkit must make the same events as the generic kernel
from the same initial states, and agree with it to round-off until chaos
amplifies the difference (short runs). These helpers run both and compare; they
raise ``AssertionError``. ``slowfast``'s own kernel tests and the example plugin
``examples/slowfast-sinai`` use them.
"""

from __future__ import annotations

import numpy as np

from ..engine import initial_states, simulate

#: the counters that must agree exactly
EVENTS = ("bar_collisions", "wall_events", "arc_events", "disk_events", "gap_events",
          "sticking_episodes", "aborted_members")


def both(table, m: float, state, t_grid: np.ndarray, **kw):
    """``(generic, table's own kernel)`` runs from the same states (``E = 1``)."""
    return (simulate(table, m, 1.0, *state, t_grid, kernel="generic", **kw),
            simulate(table, m, 1.0, *state, t_grid, **kw))


def assert_same_run(a, b, keys=EVENTS, fields=("y", "v", "E_p"), atol: float = 1e-8) -> None:
    """The same number of events of each kind and the same samples to ``atol``."""
    for key in keys:
        assert a.counters[key] == b.counters[key], key
    for f in fields:
        np.testing.assert_allclose(getattr(b, f), getattr(a, f), atol=atol, err_msg=f)


def slow_states(table, rng: np.random.Generator, n: int, y_scale: float = 1.0,
                speeds: tuple[float, float] = (0.05, 3.0)):
    """Random states whose particle speeds are comparable to the bar's (catch-ups, slow hits)."""
    y0 = rng.uniform(-0.5, 0.5, n) * y_scale
    v0 = rng.uniform(-0.5, 0.5, n)
    px, py = table.sample_positions(rng, y0)
    speed = rng.uniform(*speeds, n)
    ang = rng.uniform(0, 2 * np.pi, n)
    return y0, v0, px, py, speed * np.cos(ang), speed * np.sin(ang)


def resting_states(table, y0, v0, px, pvx):
    """Particles resting on a one-sided bar (a hair above it, approaching it by a hair):
    the bar accelerates into them, so they start sticking episodes."""
    y0, v0 = np.asarray(y0, float), np.asarray(v0, float)
    return (y0, v0, np.asarray(px, float), table.bar.rest_height + y0 + 1e-15,
            np.asarray(pvx, float), v0 - 1e-14)


def assert_ensembles_agree(table, m: float, n: int, t_grid: np.ndarray, observable) -> None:
    """Independent ensembles, one per kernel: the mean of ``observable(samples)`` agrees
    within 4.5 standard errors at every time after 0, and it moves (else the test is empty).

    (With shared initial states the kernels agree member by member, which would make the
    comparison trivial.)
    """
    runs = []
    for seed, kernel in ((12, "generic"), (13, None)):
        st = initial_states(table, m, 1.0, 0.9, n, np.random.default_rng(seed))
        s = simulate(table, m, 1.0, *st, t_grid, kernel=kernel)
        assert s.counters["aborted_members"] == 0
        runs.append(observable(s))
    a, b = runs
    diff = a.mean(axis=0) - b.mean(axis=0)
    se = np.sqrt(a.var(axis=0) / n + b.var(axis=0) / n)
    assert np.all(np.abs(diff[1:]) < 4.5 * se[1:])
    assert abs(b.mean(axis=0)[-1] - b.mean(axis=0)[0]) > 5 * se[-1]


__all__ = ["EVENTS", "assert_ensembles_agree", "assert_same_run", "both", "resting_states",
           "slow_states"]
