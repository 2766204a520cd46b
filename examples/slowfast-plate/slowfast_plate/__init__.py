"""A three-dimensional chaotic box split by a spring-mounted plate (d = 3).

A window in the plate is shut for the fraction ``tau`` of every period ``T``, trapping
the particle above or below (``V_up = h/2 - y``, ``V_down = h/2 + y``), and open
otherwise (``V_open = h``: no force). Not in the paper: the worked example of
``docs/tutorials/first-system.md``.
"""

import sympy as sp

from slowfast.hookspecs import provides
from slowfast.spec import Ergodic, Parameter, Schedule, Stage, System, y

h, k, tau, T, E = sp.symbols("h k tau T E", real=True)

SYSTEM = System(
    name="plate",
    summary="3D chaotic box split by a springy plate whose window opens and shuts (d=3)",
    d=3,
    parameters=(
        Parameter("h", 2.0, 0.0, float("inf"), "box height", low_open=True),
        Parameter("k", 25.0, 0.0, float("inf"), "spring constant", low_open=True),
        Parameter("tau", 0.5, 0.0, 1.0, "fraction of the period with the window shut"),
        Parameter("T", 1.0, 0.0, float("inf"), "window period", low_open=True),
        Parameter("E", 1.0, 0.0, float("inf"), "total energy", low_open=True),
    ),
    potential=k * y**2 / 2,
    energy=E,
    components=(
        Ergodic("up", h / 2 - y, "window shut, particle above the plate"),
        Ergodic("down", h / 2 + y, "window shut, particle below the plate"),
        Ergodic("open", h, "window open: the whole box"),
    ),
    rules=(Schedule(T, (Stage(tau, ("up", "down")), Stage(1 - tau, ("open",)))),),
)

slowfast_systems = provides(SYSTEM)
