"""Slanted half-stadium with a springy floor: one ergodic component."""

from slowfast.direct.kernels import Kernel
from slowfast.hookspecs import provides
from slowfast.spec import Ergodic, System, lazy_table, y

from .experiments import EXPERIMENT
from .geometry import CONSTRAINTS, PARAMETERS, E, k, volume

SYSTEM = System(
    name="stadium",
    summary="slanted half-stadium whose stem floor is a spring-mounted bar (ergodic, d=2)",
    d=2,
    parameters=PARAMETERS,
    potential=k * y**2 / 2,
    energy=E,
    components=(Ergodic("billiard", volume, "the whole table: one ergodic component"),),
    constraints=CONSTRAINTS,
    table=lazy_table(f"{__name__}.table"),
)


#: the stem-and-cap kernel (the stadium's and the mushroom's), springy and in lanes; its
#: code is imported when it first runs, so loading the plugin does not import numba. No
#: driven hooks: a driven floor runs the generic driven kernel (docs/performance.md).
KERNEL = Kernel(
    name="stem-cap",
    hooks="slowfast_stadium.kernel_hooks",
    table_record="slowfast_stadium.kernel:stem_cap_table",
    check_shape="slowfast_stadium.kernel:stem_cap_shape",
    lane_hooks="slowfast_stadium.lanes",
)

slowfast_systems = provides(SYSTEM)
slowfast_direct_kernels = provides(KERNEL)
slowfast_experiments = provides(EXPERIMENT)
