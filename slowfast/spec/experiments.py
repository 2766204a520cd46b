"""Published experiments a plugin can declare, so ``slowfast reproduce`` can rerun them.

An :class:`Experiment` says what to run for one system (ensembles, whether to run
the model, which mass ratios for the direct simulation, ensemble sizes for a
quick and a full reproduction, the level-set portrait) and which published
numbers (:class:`Reference`) to put beside ours. References are only ever
printed next to a measurement; nothing is computed from them.

:class:`Drive` declares a driven experiment of the same system (driven walls: the slow
variable follows a prescribed ``y(t)``); an :class:`Experiment` lists them in
``driven`` and ``slowfast reproduce`` runs them (:mod:`slowfast.api.drive_report`).
"""

from __future__ import annotations

from dataclasses import dataclass, field


@dataclass(frozen=True)
class Reference:
    """A published rate: ``method`` is ``"model"``, ``"direct"`` (at ``m``) or ``"limit"``
    (the direct simulation's m -> 0 extrapolation)."""

    method: str
    ensemble: float
    rate: float
    err: float | None = None
    m: float | None = None
    source: str = ""

    def __post_init__(self) -> None:
        if self.method not in ("model", "direct", "limit"):
            raise ValueError(f"Reference.method {self.method!r} must be model, direct or limit")


@dataclass(frozen=True)
class Sizes:
    members: int
    runs: int
    model_members: int
    model_runs: int


@dataclass(frozen=True)
class Drive:
    """A driven experiment: the system with its slow variable moved as ``motion`` (an
    expression in ``t``). ``methods`` among ``"theory"``, ``"model"``, ``"direct"``;
    ``members``/``runs`` per size; ``reference`` a published or closed-form
    ``log_energy_rate`` printed beside ours (never used). The direct simulation runs at
    ``epsilon`` (largest wall speed / initial particle speed) with ``stop_ratio``
    (``None``: the direct simulation's default) and its own sizes, ``direct`` and
    ``quick_direct`` = ``(members, runs, t_max)`` (``t_max`` ``None``: the model's)."""

    motion: str
    t_max: float
    members: int = 2000
    runs: int = 10
    quick_members: int = 300
    quick_runs: int = 2
    quick_t_max: float | None = None
    methods: tuple[str, ...] = ("theory", "model")
    period: float | None = None
    reference: float | None = None
    reference_source: str = ""
    note: str = ""
    epsilon: float = 1e-2
    stop_ratio: float | None = None
    direct: tuple[int, int, float | None] = (200, 4, None)
    quick_direct: tuple[int, int, float | None] = (20, 2, None)

    def __post_init__(self) -> None:
        bad = set(self.methods) - {"theory", "model", "direct"}
        if bad:
            raise ValueError(f"Drive.methods {sorted(bad)}: must be theory, model or direct")
        if not 0.0 < self.epsilon < 1.0:
            raise ValueError(f"Drive.epsilon {self.epsilon} must lie in (0, 1)")

    def sizes(self, quick: bool) -> tuple[int, int, float]:
        """``(members, runs, t_max)``."""
        if quick:
            return self.quick_members, self.quick_runs, self.quick_t_max or self.t_max
        return self.members, self.runs, self.t_max

    def direct_sizes(self, quick: bool) -> tuple[int, int, float]:
        """``(members, runs, t_max)`` of the direct simulation."""
        members, runs, t_max = self.quick_direct if quick else self.direct
        return members, runs, t_max or self.sizes(quick)[2]


@dataclass(frozen=True)
class Experiment:
    system: str
    t_max: float
    full: Sizes
    quick: Sizes
    ensembles: tuple[float, ...] = (0.9, 0.1)
    model: bool = True
    masses: tuple[float, ...] = ()
    quick_masses: tuple[float, ...] = ()
    quick_t_max: float | None = None
    model_t_max: float | None = None
    extrapolate: bool = False
    portrait_m: float | None = None
    portrait_t: float = 10.0
    references: tuple[Reference, ...] = field(default=())
    note: str = ""
    driven: tuple[Drive, ...] = ()

    def sizes(self, quick: bool) -> Sizes:
        return self.quick if quick else self.full

    def mass_list(self, quick: bool) -> tuple[float, ...]:
        return self.quick_masses if quick else self.masses
