"""The paper's ROB experiments and its published rates."""

from slowfast.spec.experiments import Drive, Experiment, Reference, Sizes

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
    # driven: y = A sin(9 t), the springy frequency; epsilon = 1e-3 as the springy runs at
    # m = 1e-7, over windows the fastest members keep affordable (docs/explanation/driven.md)
    driven=(
        Drive("0.05*sin(9*t)", t_max=400.0, quick_t_max=100.0,
              methods=("theory", "model", "direct"), epsilon=1e-3,
              direct=(100, 10, 400.0), quick_direct=(20, 2, 50.0)),
        Drive("0.1*sin(9*t)", t_max=200.0, quick_t_max=60.0, reference=0.03263,
              reference_source="closed-form theory", methods=("theory", "model", "direct"),
              epsilon=1e-3, direct=(240, 10, 100.0), quick_direct=(40, 2, 30.0)),
        Drive("0.149*sin(9*t)", t_max=100.0, quick_t_max=40.0,
              note="rob, A = 0.149: the springy ROB's bar amplitude for E_b(0) = 0.9 E",
              methods=("theory", "model", "direct"), epsilon=1e-3,
              direct=(100, 10, 40.0), quick_direct=(20, 2, 20.0)),
    ),
)
