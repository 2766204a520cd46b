"""The CI slice of the fuzzer: 4e6 checked bar collisions over every installed table,
each with its own kernel and the generic one, seed 0 (its own file, so that the test runner
can give its checking builds' compiles a worker of their own)."""

from __future__ import annotations

import numba
import pytest

from slowfast.direct.stress.campaign import Campaign, fuzzable, kernels_for, run_campaign
from slowfast.plugins import load

#: a smoke check of every pair's checking build and checks; the evidence is the campaign
#: of record (docs/reliability.md)
SLICE = 4e6


@pytest.fixture(scope="module")
def registry():
    return load()


def _assert_clean(s, registry, systems):
    assert s["bar_collisions"] >= SLICE
    assert s["violations"] == 0, {k: v["violations"] for k, v in s["pairs"].items()}
    assert s["reproducers"] == []
    # every table with its own kernel and with the generic one
    want = {f"{n}/{k}" for n in systems
            for k in kernels_for(registry.get(n).table(registry.get(n).resolve({})))}
    assert want == set(s["pairs"]), want ^ set(s["pairs"])
    for key, p in s["pairs"].items():
        assert p["bar_collisions"] > 0, key
        assert p["worst_bar_depth"] < 1e-13 and p["worst_outside"] < 1e-13, key
        assert p["unresolved_scans"] == 0, key
        # the energy error per event is round-off: a fraction of an ulp, no trend
        assert p["drift_sigma_per_event_ulps"] < 1.5, key
        assert p["worst_energy_ratio"] < 1.0, key
        # the kernels ran their own hooks (not only the generic fallback)
        assert key.split("/")[1] in p["kernels_ran"], (key, p["kernels_ran"])


@pytest.mark.slow
def test_slice_over_every_table_is_clean(registry, tmp_path):
    """8 (system, kernel) pairs, ~17 s of CPU besides compiling their checking builds."""
    systems = fuzzable(registry)
    assert {"rob", "stadium", "mushroom"} <= set(systems)
    numba.set_num_threads(1)
    s = run_campaign(Campaign(tuple(systems), SLICE, seed=0, tables=1, members=8), tmp_path,
                     registry)
    _assert_clean(s, registry, systems)
