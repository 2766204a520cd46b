"""Descriptions validate themselves and behave as data."""

import pytest
import sympy as sp

from slowfast.errors import DescriptionError, ParameterError
from slowfast.spec import (
    Ergodic,
    Leaky,
    LeakyCapture,
    Parameter,
    ReturnRelease,
    Schedule,
    Stage,
    System,
    Trapped,
    w,
    y,
)

k, E, a = sp.symbols("k E a", real=True)


def box(**kw):
    base = dict(
        name="box", summary="test box", d=1,
        parameters=(Parameter("k", 1.0, 0, 100, low_open=True), Parameter("E", 1.0, 0, 10,
                    low_open=True), Parameter("a", 2.0, 0, 10)),
        potential=k * y**2 / 2, energy=E,
        components=(Ergodic("left", a + y), Ergodic("right", a - y)),
        rules=(Schedule(1, (Stage(1, ("left", "right")),)),),
    )
    base.update(kw)
    return System(**base)


def test_data_semantics():
    assert box() == box()
    assert hash(box()) == hash(box())
    assert box() != box(d=2)
    assert "box (d=1)" in str(box())
    with pytest.raises(AttributeError):
        box().d = 3


def test_volume_must_be_positive_over_reachable_range():
    s = box()
    assert s.resolve({"a": 2.0})["a"] == 2.0
    with pytest.raises(ParameterError, match="volume V_left"):
        s.resolve({"a": 0.5, "k": 1.0, "E": 1.0})  # reach sqrt(2) > a


def test_unknown_parameter_and_range_named():
    with pytest.raises(ParameterError, match="unknown parameter.*zeta"):
        box().resolve({"zeta": 1})
    with pytest.raises(ParameterError, match=r"parameter k = -1 .*\(0, 100\]"):
        box().resolve({"k": -1})


def test_probability_outside_unit_interval():
    s = box(rules=(Schedule(1, (Stage(a - 1, ("left", "right")), Stage(2 - a, ("left",)))),))
    with pytest.raises(ParameterError, match="outside \\[0, 1\\]"):
        s.resolve({"a": 2.5})


def test_structural_errors():
    with pytest.raises(DescriptionError, match="unknown symbol"):
        box(components=(Ergodic("left", sp.Symbol("zz") + y),), rules=())
    with pytest.raises(DescriptionError, match="unknown component"):
        box(rules=(Schedule(1, (Stage(1, ("left", "nope")),)),))
    with pytest.raises(DescriptionError, match="no rule"):
        box(rules=())
    with pytest.raises(DescriptionError, match="to be Trapped"):
        box(components=(Leaky("s", a, w, 1 + 0 * y), Ergodic("c", a)),
            rules=(LeakyCapture("s", "c"),))
    with pytest.raises(DescriptionError, match="identifier other than"):
        Parameter("y", 1.0)
    with pytest.raises(DescriptionError, match="sum to"):
        Schedule(1, (Stage(sp.Rational(1, 2), ("left",)),))


def test_leaky_lost_volume_written_in_w():
    with pytest.raises(DescriptionError, match="control symbol w"):
        Leaky("s", 1 + y, y, w)
    s = box(components=(Leaky("s", 4 + y, w**2, sp.Rational(1, 2) + 0 * y), Trapped("c")),
            rules=(LeakyCapture("s", "c"), ReturnRelease("c", "s")))
    assert s.component("s").chaotic_volume == 4 + y - sp.Rational(1, 4)


def test_builtin_constraint_stem_closes(registry):
    with pytest.raises(ParameterError, match="stem closes"):
        registry.get("stadium").resolve({"tan_theta": 0.5})


#: mushroom parameters (drawn by the fuzzing campaign, seed 13) where the stem's lost
#: volume substitutes to a complex number: it used to escape as a TypeError
COMPLEX_LOST_VOLUME = {"h": 0.8451784061305583, "tan_theta": 0.15353161598817003,
                       "l0": 2.3696531180942486, "k": 1.1919686967972107,
                       "E": 1.2640916529348263, "y_f": -0.23744789734387567,
                       "w_min": 0.8595272257864528, "a_left": 0.4271131846643478,
                       "a_right": 6.796441429931634}


def test_a_description_that_is_complex_somewhere_is_refused_by_name(registry):
    with pytest.raises(ParameterError, match="lost volume of stem is negative or undefined"):
        registry.get("mushroom").resolve(COMPLEX_LOST_VOLUME)


def test_complex_description_values_are_one_line_on_the_command_line(capsys):
    from slowfast.testing import one_line, run_cli

    params = [a for k, v in COMPLEX_LOST_VOLUME.items() for a in ("--param", f"{k}={v!r}")]
    code, _, err = run_cli(capsys, "derive", "mushroom", *params)
    assert code == 2 and one_line(err) and "lost volume of stem" in err
