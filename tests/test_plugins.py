"""Plugins come through entry points; broken ones are reported and skipped."""

import json
import os
import subprocess
import sys
import textwrap

import pytest

from slowfast.plugins import load

GOOD = '''
import sympy as sp
from slowfast import hookimpl
from slowfast.spec import Ergodic, Parameter, Schedule, Stage, System, y

a, E = sp.symbols("a E", real=True)

@hookimpl
def slowfast_systems(register):
    register(System(
        name="piston", summary="a box split by a piston into two chambers", d=1,
        parameters=(Parameter("a", 1.0, 0.5, 2.0), Parameter("E", 1.0, 0.1, 5.0)),
        potential=4 * y**2, energy=E,
        components=(Ergodic("left", a + y), Ergodic("right", a - y)),
        rules=(Schedule(1, (Stage(1, ("left", "right")),)),),
    ))
'''
BROKEN_IMPORT = "raise RuntimeError('this plugin is broken on purpose')\n"
# written the short way: what provides() registers is checked as a hook's own registrations
BROKEN_SYSTEM = '''
from slowfast.hookspecs import provides

slowfast_systems = provides("not a system")
'''


def make_dist(root, name, source):
    """A package plus a .dist-info with an entry point: what `pip install` would leave."""
    (root / f"{name}.py").write_text(textwrap.dedent(source))
    info = root / f"{name}-1.0.dist-info"
    info.mkdir()
    (info / "METADATA").write_text(f"Metadata-Version: 2.1\nName: {name}\nVersion: 1.0\n")
    (info / "entry_points.txt").write_text(f"[slowfast.plugins]\n{name} = {name}\n")


@pytest.fixture
def outside(tmp_path, monkeypatch):
    make_dist(tmp_path, "sf_piston", GOOD)
    make_dist(tmp_path, "sf_broken_import", BROKEN_IMPORT)
    make_dist(tmp_path, "sf_broken_system", BROKEN_SYSTEM)
    monkeypatch.syspath_prepend(str(tmp_path))
    return tmp_path


def test_outside_plugin_loads_and_broken_ones_are_skipped(outside):
    reg = load()
    assert {"rob", "stadium", "mushroom", "piston"} <= set(reg.systems)
    assert reg.origin["piston"] == "sf_piston"
    assert "broken on purpose" in reg.failures["sf_broken_import"]
    assert "not a slowfast System" in reg.failures["sf_broken_system"]


def test_provides_registers_its_items_in_order():
    from slowfast.hookspecs import provides

    got = []
    provides("first", "second")(register=got.append)
    assert got == ["first", "second"]


def test_builtins_come_through_entry_points():
    reg = load()
    for name in ("mushroom", "rob", "stadium"):
        assert reg.origin[name] == name
    assert not reg.failures


def test_plugin_filter(outside, monkeypatch):
    monkeypatch.setenv("SLOWFAST_PLUGINS", "sf_piston")
    assert set(load().systems) == {"piston"}


def cli(args, path):
    path_var = os.pathsep.join([str(path), os.environ.get("PYTHONPATH", "")])
    env = dict(os.environ, PYTHONPATH=path_var)
    return subprocess.run([sys.executable, "-m", "slowfast", *args], capture_output=True,
                          text=True, env=env, timeout=300)


def test_outside_plugin_in_cli(outside):
    out = cli(["list"], outside)
    assert out.returncode == 0, out.stderr
    assert "piston" in out.stdout and "sf_piston" in out.stdout
    assert "sf_broken_import" in out.stderr
    der = cli(["derive", "piston", "--json"], outside)
    assert der.returncode == 0, der.stderr
    rep = json.loads(der.stdout)
    import sympy as sp

    J = sp.sympify(rep["components"]["left"]["J"])
    assert sp.simplify(J - sp.sympify("sqrt(E_p)*(a + y)")) == 0
    assert rep["y_f"] == pytest.approx(-rep["components"]["right"]["y_f"])


def test_a_run_loads_the_plugins_once(monkeypatch):
    # the API, the direct-kernel lookup and the run task share one registry per process
    import slowfast
    import slowfast.plugins as plugins
    from slowfast.direct import kernels
    from slowfast.report import runs

    calls = []
    real = plugins.load

    def counting(*args, **kwargs):
        calls.append(1)
        return real(*args, **kwargs)

    monkeypatch.setattr(plugins, "load", counting)
    plugins.registry.cache_clear()
    runs._system.cache_clear()
    monkeypatch.setattr(kernels, "_PLUGINS_LOADED", False)
    monkeypatch.setattr(kernels, "KERNELS", {k: v for k, v in kernels.KERNELS.items()
                                             if k == "generic"})
    try:
        slowfast.direct_runs(slowfast.system("rob"), m=1e-3, members=2, runs=1, t_max=0.1)
    finally:
        plugins.registry.cache_clear()
        runs._system.cache_clear()
    assert len(calls) == 1


def test_a_kernel_is_registered_as_one_record(monkeypatch):
    """``register(kernel)`` takes a Kernel; anything else fails that plugin alone, and the
    same kernel registered by two plugins (the mushroom names the stadium's) is one."""
    from slowfast import hookimpl
    from slowfast.direct import kernels
    from slowfast.errors import ParameterError

    class Callables:
        @hookimpl
        def slowfast_direct_kernels(self, register):
            register("old-style", lambda *args: None)

    mine = kernels.Kernel("mine", "slowfast.direct.toolkit.generic",
                          "slowfast.direct.toolkit:generic_table")

    class Twice:
        @hookimpl
        def slowfast_direct_kernels(self, register):
            register(mine)
            register(mine)

    reg = load({"callables": Callables(), "twice": Twice()})
    assert "callables" in reg.failures and "not a direct kernel" in reg.failures["callables"]
    assert "twice" not in reg.failures and reg.direct_kernels["mine"] is mine
    assert reg.direct_kernels["stem-cap"].lane_hooks == "slowfast_stadium.lanes"
    monkeypatch.setattr(kernels, "KERNELS", dict(kernels.KERNELS))
    kernels.register(mine)
    with pytest.raises(ParameterError, match="already registered"):
        kernels.register(kernels.Kernel("mine", "elsewhere.hooks", mine.table_record))
    for bad in ({"name": "a:driven"}, {"name": ""}, {"walls": "harmonic"}):
        with pytest.raises(ParameterError):
            kernels.Kernel(**{"name": "x", "hooks": "h", "table_record": "m:f", **bad})
    assert not mine.supports("smooth") and kernels.GENERIC.supports("smooth")


def test_loading_the_kernel_records_imports_no_numba():
    """Plugins import ``slowfast.direct.kernels.Kernel`` when they load; a command that only
    reads the registry (``slowfast list``, ``derive``) must not pay numba's import for it."""
    code = ("import sys, slowfast.plugins as p; r = p.load(); "
            "print(sorted(r.direct_kernels), 'numba' in sys.modules)")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                         check=True, env={**os.environ, "SLOWFAST_PLUGINS": "rob,stadium"})
    assert out.stdout.split() == ["['rob',", "'stem-cap']", "False"], out.stdout
