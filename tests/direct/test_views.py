"""The two bindings of a table (``toolkit.table_module``): walls and gap parameters as
compile-time constants, or read from the record at run time. Same hooks, same events."""

import numpy as np
import pytest

from slowfast.direct import initial_states, toolkit
from slowfast.direct.toolkit import views


def _run(table, state, t_grid, runtime):
    packed = table.pack()
    n = state[0].size
    out = np.empty((3, n, t_grid.size))
    tally = toolkit.new_tally(n)
    toolkit.run_kernel(toolkit.GENERIC, toolkit.generic_table(packed),
                       toolkit.Options(1e-4, False, 1e9), np.ascontiguousarray(
                           np.stack(state, axis=1)), t_grid, out, tally,
                       toolkit.table_module(packed, runtime=runtime), name="generic")
    return out, tally


@pytest.mark.slow  # a generic kernel for the table with constant and run-time walls (8 s cold)
@pytest.mark.parametrize("name", ["rob", "mushroom"])
def test_run_time_walls_make_the_constant_builds_events(tables, name):
    """The same events, and the same state to round-off. Not bit for bit in general:
    with constants LLVM folds products of two table numbers (an arc's ``r*r``) that the
    run-time build fuses into an FMA instead; on the ROB (no arc) the runs are equal."""
    table = tables[name]
    st = initial_states(table, 1e-4, 1.0, 0.5, 16, np.random.default_rng(5))
    t_grid = np.linspace(0.0, 0.2, 5)
    a, ta = _run(table, st, t_grid, False)
    b, tb = _run(table, st, t_grid, True)
    assert ta["bar"].sum() > 0 and ta["wall"].sum() > 0
    if name == "mushroom":
        assert ta["gap"].sum() > 0 and ta["arc"].sum() > 0
    else:
        np.testing.assert_array_equal(a, b)
    np.testing.assert_allclose(b, a, rtol=0, atol=1e-9)
    for f in ("bar", "wall", "arc", "gap", "stick"):
        np.testing.assert_array_equal(ta[f], tb[f])


def test_fields_refuse_an_array_of_another_layout(tables):
    packed = tables["stadium"].pack()
    with pytest.raises(ValueError, match="C-contiguous 1-d array"):
        views._address(packed.segs[::2], packed.segs.dtype)
    with pytest.raises(ValueError, match="C-contiguous 1-d array"):
        views._address(np.zeros(3, [("ax", "f8")]), packed.segs.dtype)
    f = toolkit.fields(packed)
    assert f[1] == packed.segs.shape[0] and f[3] == packed.arcs.shape[0]
