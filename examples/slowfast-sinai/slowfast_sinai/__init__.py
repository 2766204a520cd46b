"""A Sinai-type springy billiard: a box with a springy floor and a fixed disk inside (d = 2).

The box ``|x| < a`` below the ceiling ``y = top``; the floor is a bar (mass 1, ``U = k
y**2/2``) at height ``y - l0``; a dispersing disk of radius ``r`` at ``(0, cy)``, above
the bar's reach, makes the table ergodic at every bar position. One component, ``V(y) =
2 pi (2 a (top + l0 - y) - pi r**2)``, so ``J = E_p V(y)`` is adiabatic and the direct
rate should vanish as ``m -> 0`` (``docs/howto/define-a-system.md``).

Written only against slowfast's public interfaces: :mod:`slowfast.spec`,
:mod:`slowfast.direct` and, for its ``"box-disk"`` kernel (:mod:`.kernel`),
:mod:`slowfast.direct.toolkit`.
"""

import sympy as sp

from slowfast.direct.kernels import Kernel
from slowfast.hookspecs import provides
from slowfast.spec import Constraint, Ergodic, Parameter, System, lazy_table, y

a, top, l0, r, cy, k, E = sp.symbols("a top l0 r cy k E", real=True)

#: ``2 pi`` times the free area: the box above the bar minus the disk
volume = 2 * sp.pi * (2 * a * (top + l0 - y) - sp.pi * r**2)

SYSTEM = System(
    name="sinai",
    summary="box with a springy floor and a fixed disk the particle bounces off "
    "(dispersing, ergodic, d=2)",
    d=2,
    parameters=(
        Parameter("a", 1.0, 0.0, float("inf"), "half-width of the box", low_open=True),
        Parameter("top", 1.0, 0.0, float("inf"), "height of the ceiling", low_open=True),
        Parameter("l0", 1.0, 0.0, float("inf"), "depth of the floor at bar rest",
                  low_open=True),
        Parameter("r", 0.5, 0.0, float("inf"), "radius of the disk", low_open=True),
        Parameter("cy", 0.4, -float("inf"), float("inf"), "height of the disk's centre"),
        Parameter("k", 4.0, 0.0, float("inf"), "spring constant", low_open=True),
        Parameter("E", 1.0, 0.0, float("inf"), "total energy", low_open=True),
    ),
    potential=k * y**2 / 2,
    energy=E,
    components=(Ergodic("billiard", volume, "the whole table: one ergodic component"),),
    constraints=(
        Constraint(cy - r - (y - l0), "gap between the bar and the disk (the disk must stay "
                   "out of the bar's reach)"),
        Constraint(top - cy - r, "gap between the disk and the ceiling"),
        Constraint(a - r, "gap between the disk and the side walls"),
    ),
    table=lazy_table(f"{__name__}.table"),
)


#: the ``"box-disk"`` kernel (:mod:`.kernel`); named by module, so that loading the plugin
#: imports none of its kernel code (nor numba)
KERNEL = Kernel(
    name="box-disk",
    hooks="slowfast_sinai.kernel_hooks",
    table_record="slowfast_sinai.kernel:box_disk_table",
    check_shape="slowfast_sinai.kernel:box_disk_shape",
)

slowfast_systems = provides(SYSTEM)
slowfast_direct_kernels = provides(KERNEL)
