"""The paper's ROB experiments and its published rates (SPEC section 7)."""

from slowfast.spec.experiments import Experiment, Reference, Sizes

SOURCE = "Shah, Turaev, Gelfreich, Rom-Kedar, Equilibration of energy in slow-fast systems"

EXPERIMENT = Experiment(
    system="rob",
    t_max=60.0,
    full=Sizes(members=6000, runs=10, model_members=6000, model_runs=10),
    quick=Sizes(members=600, runs=3, model_members=3000, model_runs=6),
    masses=(1e-5, 1e-7),
    quick_masses=(1e-5, 1e-6),
    portrait_m=1e-8,
    portrait_t=3.0,
    references=(
        Reference("model", 0.9, 0.0296, 0.0026, source=SOURCE),
        Reference("model", 0.1, 0.0960, 0.0069, source=SOURCE),
        Reference("direct", 0.9, 0.0307, 0.0039, m=1e-7, source=SOURCE),
        Reference("direct", 0.1, 0.0961, 0.0057, m=1e-7, source=SOURCE),
        Reference("direct", 0.9, 0.0281, 0.0025, m=1e-5, source=SOURCE),
        Reference("direct", 0.1, 0.0862, 0.0076, m=1e-5, source=SOURCE),
    ),
    note="rates should not depend on m",
)
