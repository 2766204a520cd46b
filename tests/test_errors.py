"""Issue #11's error bugs: each one reproduced, and now a clear one-line message."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest
import sympy as sp

from slowfast.errors import DescriptionError, ParameterError, PluginError
from slowfast.plugins import Registry
from slowfast.spec import Ergodic, Parameter, Schedule, Stage, System, y
from slowfast.testing import one_line
from slowfast.testing import run_cli as run


# ---------------------------------------------------------------- --param k=inf
@pytest.mark.parametrize("value", ["inf", "-inf", "nan"])
def test_infinite_parameter_is_outside_the_open_range(capsys, value):
    # was: accepted, then a ValueError traceback from System.reachable_range
    code, _, err = run(capsys, "derive", "rob", "--param", f"k={value}")
    assert code == 2 and one_line(err)
    assert f"parameter k = {float(value)} is outside its allowed range (0, inf)" in err


def test_infinite_bound_is_open_in_python():
    p = Parameter("k", 1.0, 0.0, float("inf"), low_open=True)
    assert p.check(1e300) == 1e300
    with pytest.raises(ParameterError, match=r"\(0, inf\)"):
        p.check(float("inf"))


# ---------------------------------------------------------------- real=True
def _piston(a, E, yy=y):
    return System(
        name="piston", summary="test", d=1,
        parameters=(Parameter("a", 1.0, 0.5, 2.0), Parameter("E", 1.0, 0.1, 5.0)),
        potential=4 * yy**2, energy=E,
        components=(Ergodic("left", a + yy), Ergodic("right", a - yy)),
        rules=(Schedule(1, (Stage(1, ("left", "right")),)),),
    )


def test_symbol_without_real_true_is_refused_at_construction():
    # was: validated, then "TypeError: Cannot convert expression to float" much later
    a, E = sp.symbols("a E")  # no assumptions
    with pytest.raises(DescriptionError, match=r"symbol 'E' without the system's assumptions; "
                                               r"write sympy.Symbol\('E', real=True\)"):
        _piston(a, E)


def test_own_y_symbol_is_refused():
    a, E = sp.symbols("a E", real=True)
    with pytest.raises(DescriptionError, match=r"'y'.*from slowfast.spec import y"):
        _piston(a, E, yy=sp.Symbol("y"))


def test_real_symbols_still_validate():
    a, E = sp.symbols("a E", real=True)
    assert _piston(a, E).resolve()["a"] == 1.0


# ---------------------------------------------------------------- --latex rule lines
def test_latex_rules_are_latex_not_dict_reprs(capsys):
    # was: "rule leaky_capture: {'source': ..., 'hazard': '\\\\max...'}" (a dict repr)
    code, out, err = run(capsys, "derive", "mushroom", "--latex")
    assert code == 0, err
    rules = out[out.index("rule leaky_capture"):]
    assert "{'" not in rules and "': '" not in rules
    from slowfast.api import registry
    from slowfast.symbolic.derive import Derivation

    hazard = Derivation(registry().get("mushroom")).captures[0].hazard
    assert f"  hazard       = {sp.latex(hazard)}\n" in rules  # single backslashes, one line


# ---------------------------------------------------------------- flag names
def test_python_errors_name_python_arguments_and_cli_errors_name_flags(capsys):
    import slowfast

    rob = slowfast.system("rob")
    with pytest.raises(ParameterError, match=r"^members = 0 must be an integer >= 1") as info:
        slowfast.model_runs(rob, members=0)
    assert "--" not in str(info.value)
    with pytest.raises(ParameterError, match=r"^t_max = -1"):
        slowfast.direct_runs(rob, m=1e-4, t_max=-1)
    with pytest.raises(ParameterError, match=r"^m = 2"):
        slowfast.direct_runs(rob, m=2)
    code, _, err = run(capsys, "model", "rob", "--members", "0")
    assert code == 2 and one_line(err) and "--members = 0 must be an integer >= 1" in err
    code, _, err = run(capsys, "direct", "rob", "--t-max", "-1")
    assert code == 2 and one_line(err) and "--t-max = -1.0 must be > 0" in err


# ---------------------------------------------------------------- Registry.get
def test_unknown_system_reports_a_recorded_load_failure():
    reg = Registry(failures={"rob": "failed to import slowfast_rob: ImportError: no numpy"})
    with pytest.raises(PluginError, match=r"system 'rob' is unavailable: plugin 'rob' failed "
                                          r"to load: failed to import slowfast_rob"):
        reg.get("rob")
    other = Registry(failures={"sf_piston": "RuntimeError: boom"})
    with pytest.raises(PluginError, match=r"unknown system 'piston'.*sf_piston: RuntimeError"):
        other.get("piston")


# ---------------------------------------------------------------- shadowed plugin
@pytest.mark.parametrize("with_init", [False, True])
def test_plugin_shadowed_by_a_folder_in_the_cwd_is_reported_by_name(tmp_path, with_init):
    folder = tmp_path / "slowfast_rob"
    folder.mkdir()
    if with_init:
        (folder / "__init__.py").write_text("")
    env = {k: v for k, v in os.environ.items() if k != "SLOWFAST_PLUGINS"}
    out = subprocess.run([sys.executable, "-m", "slowfast", "list"], cwd=tmp_path, env=env,
                         capture_output=True, text=True, timeout=120)
    assert out.returncode == 0, out.stderr
    assert "rob " not in out.stdout.split("(plugin")[0]  # really shadowed
    assert "plugin 'rob'" in out.stdout and "shadows the installed plugin" in out.stdout
    assert str(folder) in out.stdout
    der = subprocess.run([sys.executable, "-m", "slowfast", "derive", "rob"], cwd=tmp_path,
                         env=env, capture_output=True, text=True, timeout=120)
    assert der.returncode == 2
    last = der.stderr.strip().splitlines()[-1]
    assert "system 'rob' is unavailable" in last and "shadows" in last
