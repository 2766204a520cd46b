"""The CI slice of the fuzzer over every installed table (its own file, so that the test
runner can give its checking builds' compiles a worker of their own)."""

from __future__ import annotations

import pytest

from slowfast.direct.stress.campaign import fuzzable
from slowfast.plugins import load

from .test_stress import _assert_clean, _slice


@pytest.fixture(scope="module")
def registry():
    return load()


@pytest.mark.slow
def test_slice_over_every_table_is_clean(registry, tmp_path):
    """The CI slice over every installed table: 8 (system, kernel) pairs, ~2 min of CPU
    in a cold cache, most of it compiling their checking builds."""
    systems = fuzzable(registry)
    assert {"rob", "stadium", "mushroom"} <= set(systems)
    _assert_clean(_slice(registry, systems, tmp_path), registry, systems)
