"""A three-dimensional chaotic box split by a spring-mounted plate (d = 3).

The box has height ``h`` (fixed walls at ``z = -h/2, h/2``) and dispersing
scatterers that make the motion in any chamber ergodic. A horizontal plate of
mass 1 on a spring (``U = k y**2/2``) spans the box; a window in the plate is
open for a fraction ``1 - tau`` of every period ``T`` (the particle then roams
the whole box, whose volume does not depend on ``y``: no force) and shut for the
fraction ``tau``, trapping the particle above or below. Phase volumes on
``E_p = 1`` are proportional to the chambers' heights, so ``V_up = h/2 - y``,
``V_down = h/2 + y``, ``V_open = h`` (common factors cancel in every law).
The paper does not treat this system; it shows what a plugin needs to provide.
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
