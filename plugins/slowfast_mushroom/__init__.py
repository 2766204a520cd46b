"""Slanted mushroom of the paper: a leaky chaotic stem and an integrable cap.

The throat's half-width ``w(y)`` follows the bar (see :mod:`.throat`); cap orbits
with caustic radius above ``w`` cannot leave, so the cap holds the volume
``V_ell(w) = 2 pi h**2 (acos(w/h) - (w/h) sqrt(1 - (w/h)**2))``.
"""

import sympy as sp

# The stadium plugin's own hook, which registers its "stem-cap" direct kernel: named here
# too, so the mushroom runs fast when only this plugin is enabled (SLOWFAST_PLUGINS).
from slowfast_stadium import slowfast_direct_kernels  # noqa: F401
from slowfast_stadium.geometry import CONSTRAINTS, PARAMETERS, E, h, k, volume

from slowfast.hookspecs import provides
from slowfast.spec import (
    Leaky,
    LeakyCapture,
    Parameter,
    ReturnRelease,
    System,
    Trapped,
    lazy_table,
    w,
    y,
)

from .experiments import EXPERIMENT
from .throat import half_width

lost_volume = 2 * sp.pi * h**2 * (sp.acos(w / h) - (w / h) * sp.sqrt(1 - (w / h) ** 2))

SYSTEM = System(
    name="mushroom",
    summary="slanted mushroom: stem with springy floor, cap behind a throat that follows "
    "the bar (leaky, d=2)",
    d=2,
    parameters=PARAMETERS
    + (
        Parameter("y_f", -0.2436, -10.0, 10.0, "bar position of the narrowest throat "
                  "(the paper's pressure equilibrium, kept constant)"),
        Parameter("w_min", 0.7, 0.0, float("inf"), "narrowest throat half-width",
                  low_open=True),
        Parameter("a_left", 0.6, 0.0, float("inf"), "throat opening rate below y_f"),
        Parameter("a_right", 6.0, 0.0, float("inf"), "throat opening rate above y_f"),
    ),
    potential=k * y**2 / 2,
    energy=E,
    components=(
        Leaky("stem", volume, lost_volume, half_width,
              "the chaotic zone: stem and the cap orbits that reach the throat"),
        Trapped("cap", "cap orbits whose caustic lies outside the throat"),
    ),
    rules=(LeakyCapture("stem", "cap"), ReturnRelease("cap", "stem")),
    constraints=CONSTRAINTS,
    table=lazy_table(f"{__name__}.table"),
)

slowfast_systems = provides(SYSTEM)
slowfast_experiments = provides(EXPERIMENT)
