"""The model for a bar on any confining potential, as a plugin author would write one:
the ROB's description with another spring."""

from __future__ import annotations

import json

import numpy as np
import pytest
import sympy as sp

from slowfast import hookimpl
from slowfast.errors import PluginError
from slowfast.model import _kernels as K  # noqa: N812 - column constants
from slowfast.model.engine import Model
from slowfast.spec import Ergodic, Parameter, Schedule, Stage, System, y
from slowfast.testing import one_line, run_cli

L, h, lam, k, u_p, E, a = sp.symbols("L h lam k u_p E a", real=True)


def rob_with(name: str, potential, extra=()) -> System:
    """The ROB's description (slowfast_rob) with ``potential`` for its spring."""
    return System(
        name=name,
        summary="rectangle split by a bar beside one end, on an anharmonic spring",
        d=1,
        parameters=(
            Parameter("L", 2.0, 0.0, float("inf"), "length of the rectangle", low_open=True),
            Parameter("h", 2.0, 0.0, float("inf"), "height", low_open=True),
            Parameter("lam", 1.0, 0.0, float("inf"), "bar length", low_open=True),
            Parameter("k", 81.0, 0.0, float("inf"), "spring constant", low_open=True),
            Parameter("u_p", float(18 / sp.sqrt(5)), 0.0, float("inf"),
                      "particle's horizontal speed", low_open=True),
            Parameter("E", 1.0, 0.0, float("inf"), "total vertical energy", low_open=True),
            *extra,
        ),
        potential=potential,
        energy=E,
        components=(
            Ergodic("free", h, "away from the bar"),
            Ergodic("up", h / 2 - y, "above the bar"),
            Ergodic("down", h / 2 + y, "below the bar"),
        ),
        rules=(Schedule(period=2 * L / u_p,
                        stages=(Stage(lam / L, ("up", "down")), Stage(1 - lam / L, ("free",)))),),
    )


QUARTIC = rob_with("rob_quartic", k * y**4 / 4)
MIXED = rob_with("rob_mixed", 2 * y**2 + y**4)
SHIFTED = rob_with("rob_shifted", k * (y - sp.Rational(1, 2)) ** 2 / 2)
#: a spring that softens to nothing at a = 0: U = a y^2, and a free gas
SOFT = System(name="soft", summary="a spring that can be switched off", d=1,
              parameters=(Parameter("a", 1.0, -1.0, 1.0, "stiffness"),
                          Parameter("E", 1.0, 0.0, 10.0, low_open=True)),
              potential=a * y**2, energy=E, components=(Ergodic("gas", sp.Integer(1)),))
LOOSE = System(name="loose", summary="nothing holds the bar", d=1,
               parameters=(Parameter("E", 1.0, 0.0, 10.0, low_open=True),),
               potential=-y**2, energy=E, components=(Ergodic("gas", sp.Integer(1)),))


class Plugin:
    @hookimpl
    def slowfast_systems(self, register):
        for s in (QUARTIC, MIXED, SHIFTED, SOFT):
            register(s)


class LoosePlugin:
    @hookimpl
    def slowfast_systems(self, register):
        for s in (LOOSE, SOFT):
            register(s)


def _install(monkeypatch, plugin):
    from slowfast import plugins

    reg = plugins.load(extra={"sf_any_potential": plugin})
    monkeypatch.setattr(plugins, "registry", lambda: reg)
    return reg


@pytest.fixture
def installed(monkeypatch):
    return _install(monkeypatch, Plugin())


def test_the_model_starts_on_the_asked_level():
    # was: a math domain error (U''(0) = 0); the mixed spring, which started at 0.523 E
    # asked 0.5 E, is run below (slow) and its draws checked in tests/spec
    system = QUARTIC
    model = Model(system)
    st = model.initial_state(np.random.default_rng(4), 0.5, 500)
    yy, vv = st.floats[:, K.Y], st.floats[:, K.V]
    E_b = 0.5 * vv**2 + np.array([model.laws.U(q) for q in yy])
    assert np.max(np.abs(E_b / model.laws.E - 0.5)) < 1e-12
    assert np.max(np.abs(E_b + st.floats[:, K.EP] - model.laws.E)) < 1e-15
    bar = system.bar_potential(model.params)
    assert model.bar_period == pytest.approx(bar.period(model.laws.E), rel=1e-14)


def test_every_system_after_one_that_does_not_confine_loads(monkeypatch):
    reg = _install(monkeypatch, LoosePlugin())
    assert {"soft", "rob"} <= set(reg.systems) and "loose" not in reg.systems
    assert "system 'loose': DescriptionError" in reg.failures["sf_any_potential"]
    with pytest.raises(PluginError, match=r"^system 'loose' of plugin 'sf_any_potential' failed "
                                          r"to load: .*does not confine"):
        reg.get("loose")


COMMANDS = [("model", "--members", "4", "--runs", "1", "--t-max", "0.5"), ("derive",),
            ("direct", "--members", "4", "--runs", "1", "--t-max", "0.5")]


def _one_line_and_nothing_written(capsys, tmp_path, command, system):
    out = tmp_path / "runs.nc"
    argv = [command[0], *system, *command[1:]]
    if command[0] != "derive":
        argv += ["--out", str(out)]
    code, stdout, err = run_cli(capsys, *argv)
    assert code == 2 and one_line(err), err
    assert "does not confine the slow variable" in err and stdout == ""
    assert list(tmp_path.iterdir()) == []


@pytest.mark.parametrize("command", COMMANDS)
def test_a_parameter_that_unconfines_the_bar_is_one_line(capsys, installed, tmp_path, command):
    _one_line_and_nothing_written(capsys, tmp_path, command, ("soft", "--param", "a=0"))
    _one_line_and_nothing_written(capsys, tmp_path, command, ("soft", "--param", "a=-0.5"))


@pytest.mark.parametrize("command", COMMANDS)
def test_a_system_that_does_not_confine_is_one_line(capsys, monkeypatch, tmp_path, command):
    _install(monkeypatch, LoosePlugin())
    # -q: without it a line before the error warns that the plugin's system was skipped
    _one_line_and_nothing_written(capsys, tmp_path, (*command, "-q"), ("loose",))


@pytest.mark.slow  # compiles the model kernel of two new systems (a mixed spring takes the
# quartic's path: not compiled a third time)
@pytest.mark.parametrize("name", ["rob_quartic", "rob_shifted"])
def test_the_model_runs_on_any_confining_spring(capsys, installed, name):
    code, out, err = run_cli(capsys, "model", name, "--members", "6", "--runs", "1",
                             "--t-max", "1.0", "--ensemble", "0.5", "--json")
    assert code == 0, err
    assert json.loads(out)["method"] == "model"
    from slowfast.model.engine import compile_model

    model = compile_model(installed.get(name))
    chunk = model.simulate(np.random.default_rng(0), 0.5, 50, [0.0, 0.5])
    E_b0 = chunk.samples.E - chunk.samples.E_p[:, 0]
    assert np.max(np.abs(E_b0 / model.laws.E - 0.5)) < 1e-12
