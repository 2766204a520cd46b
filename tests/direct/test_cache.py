"""Compiled direct kernels are cached across processes, and keyed by what they bind."""

import json
import os
import subprocess
import sys
import textwrap

import numpy as np
import pytest

from slowfast.direct import toolkit

# A tiny mushroom run (its own "stem-cap" kernel with the throat bound in), then the
# persistent-cache statistics of every jitted function of this process.
SCRIPT = textwrap.dedent("""
    import json
    import numpy as np
    from slowfast.cache import cache_stats
    from slowfast.cache.compiled import DISPATCHERS
    from slowfast.direct import run_ensemble, system_table, toolkit
    from slowfast.plugins import registry

    mushroom = registry().get("mushroom")
    table = system_table(mushroom, mushroom.resolve({}))
    s = run_ensemble(table, 1e-5, 1.0, 0.9, 8, 0.1, 3, np.random.default_rng(0))
    assert s.counters["bar_collisions"] + s.counters["arc_events"] > 0
    loop = toolkit.compile_kernel("slowfast_stadium.kernel_hooks",
                                  toolkit.table_module(table.pack()))
    stats = {f"{d.py_func.__module__}.{d.__name__}": cache_stats(d) for d in DISPATCHERS}
    print(json.dumps({"entry": cache_stats(loop.run_members), "all": stats}))
""")


def _run(env):
    out = subprocess.run([sys.executable, "-c", SCRIPT], env=env, capture_output=True,
                         text=True, timeout=600, check=False)
    assert out.returncode == 0, out.stderr[-3000:]
    return json.loads(out.stdout.strip().splitlines()[-1])


@pytest.mark.slow  # two processes that load (or, in a cold cache, one that compiles) the
# mushroom's kernel; the fast tier has tests/cache/test_cache.py's probe for a second hit
def test_second_process_loads_the_kernel_from_the_cache():
    """What one process stored, another loads: nothing at all compiles in it, no kernel,
    hook or helper. In the test session's own cache, warmed by other processes (or
    filled by a first run here), so every key that is not the same in every process
    (the arc padding once was) shows as a miss."""
    env = dict(os.environ)
    if env.get("SLOWFAST_CACHE") == "0":
        pytest.skip("the compile cache is off")
    run = _run(env)
    if run["entry"][1]:  # a cold cache: this run compiled and stored it
        run = _run(env)
    assert run["entry"][0] >= 1 and run["entry"][1] == 0
    missed = {name: hm for name, hm in run["all"].items() if hm[1] > 0}
    assert not missed


def test_the_table_module_keys_the_compiled_kernel(tables):
    """A changed throat (or wall) is another generated module, hence another cache entry."""
    from slowfast_mushroom.table import build_table

    a = toolkit.table_module(tables["mushroom"].pack())
    b = toolkit.table_module(build_table({"w_min": 0.6}).pack())
    assert a != b and toolkit.table_module(tables["mushroom"].pack()) == a
    assert toolkit.table_module(tables["stadium"].pack()) != a
    ka = toolkit.compile_kernel("slowfast_stadium.kernel_hooks", a)
    kb = toolkit.compile_kernel("slowfast_stadium.kernel_hooks", b)
    assert ka.__name__ != kb.__name__
    # the bound throat is the table's own function, its parameters compiled in
    gap = tables["mushroom"].gaps[0]
    mod = __import__(a, fromlist=["half_width"])
    for yy in np.linspace(-1.0, 1.0, 9):
        assert mod.half_width(yy) == gap.width(yy)


def test_a_packed_arc_has_zero_padding(tables):
    """The arc record's padding is hashed into the table module's name (the compile
    cache's key): left as the allocation's bytes, every process compiled the mushroom's
    and stadium's kernels afresh."""
    for name in ("mushroom", "stadium"):
        for _ in range(20):
            # freed memory full of ones, for the next allocation of that size to reuse
            junk = np.full(len(tables[name].arcs) * 8, -1.0)
            del junk
            arcs = tables[name].pack().arcs
            end = max(off + dt.itemsize for dt, off in arcs.dtype.fields.values())
            raw = arcs.view(np.uint8).reshape(len(arcs), arcs.dtype.itemsize)
            assert len(arcs) > 0 and end < arcs.dtype.itemsize and not raw[:, end:].any()


def test_the_runtime_table_module_is_shared_by_every_parameter_set(tables):
    """The run-time binding depends on the gap's function alone: one module (one compile
    of the generic kernel) for every mushroom, another for every table without a gap."""
    from slowfast_mushroom.table import build_table

    other, mush = build_table({"w_min": 0.6}).pack(), tables["mushroom"].pack()
    a = toolkit.table_module(mush, runtime=True)
    assert toolkit.table_module(other, runtime=True) == a
    assert toolkit.table_module(tables["stadium"].pack(), runtime=True) == toolkit.table_module(
        tables["rob"].pack(), runtime=True) != a
    mod = __import__(a, fromlist=["half_width"])
    for yy in np.linspace(-1.0, 1.0, 9):
        assert mod.half_width(yy, toolkit.generic_table(other)) == other.gap.width(yy)
    y_f = other.gap.args[1]  # where the throat is narrowest: w_min
    assert mod.half_width(y_f, toolkit.generic_table(other)) == 0.6
    assert mod.half_width(y_f, toolkit.generic_table(mush)) == 0.7


def test_split_members_hands_each_kernel_contiguous_arrays():
    """A strided ``out[:, idx]`` would make numba compile the kernel a second time (for
    the "A" layout) whenever some members go to the other kernel."""
    n, nt = 7, 4
    ok = np.array([True, False, True, True, False, False, True])
    state0 = np.arange(n * 6, dtype=float).reshape(n, 6)
    out = np.zeros((3, n, nt))
    tally = toolkit.new_tally(n)
    seen = []

    def fill(tag):
        def fn(st, o, tl):
            seen.append((tag, st.flags.c_contiguous, o.flags.c_contiguous,
                         tl.flags.c_contiguous))
            o[...] = st[:, :1].reshape(1, -1, 1)
            tl["bar"] = tag
        return fn

    toolkit.split_members(ok, fill(1), fill(2), state0, out, tally)
    assert seen == [(1, True, True, True), (2, True, True, True)]
    np.testing.assert_array_equal(out[1, :, 2], state0[:, 0])
    np.testing.assert_array_equal(tally["bar"], np.where(ok, 1, 2))
