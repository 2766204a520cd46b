"""Checks shared by the tests of every specialised direct kernel against the generic one."""

from __future__ import annotations

import numpy as np

from slowfast.direct import initial_states, simulate

EVENTS = ("bar_collisions", "wall_events", "arc_events", "gap_events", "sticking_episodes",
          "aborted_members")


def both(table, m, state, t_grid, **kw):
    """``(generic, table's own kernel)`` runs from the same states."""
    a = simulate(table, m, 1.0, *state, t_grid, kernel="generic", **kw)
    b = simulate(table, m, 1.0, *state, t_grid, **kw)
    return a, b


def assert_same_run(a, b, keys=EVENTS, fields=("y", "v", "E_p"), atol=1e-8):
    """The same number of events of each kind and the same samples to ``atol``."""
    for key in keys:
        assert a.counters[key] == b.counters[key], key
    for f in fields:
        np.testing.assert_allclose(getattr(b, f), getattr(a, f), atol=atol, err_msg=f)


def slow_states(table, rng, n, y_scale=1.0, speeds=(0.05, 3.0)):
    """Random states whose particle speeds are comparable to the bar's (catch-ups, slow hits)."""
    y0 = rng.uniform(-0.5, 0.5, n) * y_scale
    v0 = rng.uniform(-0.5, 0.5, n)
    px, py = table.sample_positions(rng, y0)
    speed = rng.uniform(*speeds, n)
    ang = rng.uniform(0, 2 * np.pi, n)
    return y0, v0, px, py, speed * np.cos(ang), speed * np.sin(ang)


def assert_ensembles_agree(table, m, n, t_grid, observable):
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
