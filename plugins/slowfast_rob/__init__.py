"""Rectangle with Oscillating Bar (ROB) of the paper, as a slowfast plugin."""

import sympy as sp

from slowfast.direct.kernels import Kernel
from slowfast.hookspecs import provides
from slowfast.spec import Ergodic, Parameter, Schedule, Stage, System, lazy_table, y

from .experiments import EXPERIMENT

L, h, lam, k, u_p, E = sp.symbols("L h lam k u_p E", real=True)


SYSTEM = System(
    name="rob",
    summary="rectangle split by a spring-mounted bar beside one end (vertical motion, d=1)",
    d=1,
    parameters=(
        Parameter("L", 2.0, 0.0, float("inf"), "length of the rectangle", low_open=True),
        Parameter("h", 2.0, 0.0, float("inf"), "height; fixed walls at y = -h/2, h/2",
                  low_open=True),
        Parameter("lam", 1.0, 0.0, float("inf"), "bar length (attached to the end wall x=0)",
                  low_open=True),
        Parameter("k", 81.0, 0.0, float("inf"), "spring constant", low_open=True),
        Parameter("u_p", float(18 / sp.sqrt(5)), 0.0, float("inf"),
                  "particle's horizontal speed (never changes)", low_open=True),
        Parameter("E", 1.0, 0.0, float("inf"), "total vertical energy", low_open=True),
    ),
    potential=k * y**2 / 2,
    energy=E,
    components=(
        Ergodic("free", h, "away from the bar: the vertical motion spans the whole height"),
        Ergodic("up", h / 2 - y, "in the chamber above the bar"),
        Ergodic("down", h / 2 + y, "in the chamber below the bar"),
    ),
    rules=(
        Schedule(
            period=2 * L / u_p,
            stages=(Stage(lam / L, ("up", "down")), Stage(1 - lam / L, ("free",))),
        ),
    ),
    table=lazy_table(f"{__name__}.table"),
)


#: the ROB's specialised direct kernel (springy, driven and lanes); its code is imported
#: when it first runs, so loading the plugin does not import numba
KERNEL = Kernel(
    name="rob",
    hooks="slowfast_rob.kernel",
    table_record="slowfast_rob.kernel:rob_record",
    frame="slowfast_rob.kernel:rob_frame",
    driven_hooks="slowfast_rob.driven_hooks",
    driven_harmonic_hooks="slowfast_rob.driven_harmonic",
    lane_hooks="slowfast_rob.lanes",
)

slowfast_systems = provides(SYSTEM)
slowfast_direct_kernels = provides(KERNEL)
slowfast_experiments = provides(EXPERIMENT)
