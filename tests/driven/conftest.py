import pytest
import sympy as sp

from slowfast.spec import Ergodic, Schedule, Stage, System, y


@pytest.fixture(scope="session")
def toy_schedule():
    """A made-up scheduled system (d = 2, three stages, a component in two stages): the
    theory and the model must come out of any description, not only the ROB's."""
    return System(
        name="toy_schedule", summary="three-stage toy", d=2, parameters=(),
        potential=y**2 / 2, energy=sp.Integer(1),
        components=(Ergodic("a", 2 + y), Ergodic("b", 3 - 2 * y), Ergodic("c", sp.Integer(5))),
        rules=(Schedule(period=sp.Rational(13, 10),
                        stages=(Stage(sp.Rational(3, 10), ("a", "b")),
                                Stage(sp.Rational(1, 2), ("c",)),
                                Stage(sp.Rational(1, 5), ("a", "c")))),),
    )
