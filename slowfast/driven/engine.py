"""The Markov-switching model with the slow motion prescribed: ``DrivenModel``.

The springy model's components, rules and laws module, with ``y = y(t)`` given: a member
carries only ``ln E_p``, its component, ``ln J``, its capture hazard and threshold, its
release label and its schedule phase. The model kernel (:mod:`slowfast.model.kernel_template`)
bound to :mod:`slowfast.model.slow_prescribed` locates every event on the path. Nothing
here names a billiard.

The initial state draws, in order, from the run's Generator, as the springy model does
(docs/explanation/random-model.md), except that:

1. the schedule phase defaults to ``phase="random"``, uniform in ``[0, period)``, as a
   direct particle's uniform horizontal position gives;
2. the component (``initial``) is drawn at ``y(0)``;
3. release labels above the motion's largest ``w`` are never released;
4. the Exp(1) thresholds and per-member seeds are as in the springy model.

Every member starts with ``E_p(0) = E_p0`` (default: the system's energy ``E``); the model
is scale-free (``J`` is homogeneous in ``E_p``), so results are ``ln(E_p / E_p(0))``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np
import sympy as sp
from scipy import optimize

from ..errors import ParameterError
from ..model import _kernels as K  # noqa: N812 - column constants
from ..model._kernels import build_kernel
from ..model.engine import (
    ModelState,
    check_phase,
    check_sample_times,
    leaky_tables,
    pick,
    run_chunk,
    schedule_start,
    start_labels,
)
from ..spec import Leaky, System
from ..spec.symbols import y as y_symbol
from ..symbolic.numeric import NumericLaws, compile_laws
from .motion import PrescribedMotion

PHASES = ("random", "synchronised")
INITIALS = ("volume", "chaotic")


#: the prescribed model's counters, by name -> column
COUNTERS = {"splits": K.N_SPLIT, "captures": K.N_CAPTURE, "releases": K.N_RELEASE,
            "pieces": K.N_ADVANCE, "unbracketed_events": K.N_EVENT_FAIL}


@dataclass(frozen=True)
class DriveConventions:
    """The choices the description leaves open (see the module docstring)."""

    phase: str | float = "random"
    initial: str = "volume"
    E_p0: float | None = None

    def __post_init__(self) -> None:
        object.__setattr__(self, "phase", check_phase(self.phase, PHASES))
        if self.initial not in INITIALS:
            raise ParameterError(f"initial = {self.initial!r} must be one of "
                                 f"{', '.join(INITIALS)}")
        if self.E_p0 is not None and not (math.isfinite(self.E_p0) and self.E_p0 > 0):
            raise ParameterError(f"E_p0 = {self.E_p0} must be a finite number > 0")

    def as_dict(self) -> dict[str, object]:
        return {"phase": str(self.phase), "initial": self.initial}


@dataclass
class DriveState(ModelState):
    """Every member's state at time ``t`` (column layout in :mod:`slowfast.model._kernels`)
    and the members' common ``ln E_p(0)``, which the samples are taken relative to."""

    n_count: ClassVar[int] = K.N_COUNT_PRESCRIBED
    n_diag: ClassVar[int] = K.N_DIAG_PRESCRIBED

    lnE0: float = field(kw_only=True)


@dataclass(frozen=True)
class DriveChunk:
    """``ln(E_p/E_p(0))`` and the component of every member at the times ``t``."""

    t: np.ndarray
    log_energy: np.ndarray  # (members, n_t)
    components: np.ndarray  # (members, n_t) int8
    counters: dict[str, int]
    wall_s: float


def control_turns(system: System, laws: NumericLaws) -> list[float]:
    """Values of ``y`` in the reachable range where a control ``w(y)`` changes direction.

    Found on a grid of the jitted control, refined by a bounded minimisation (or
    maximisation), and snapped to a kink of the control's expression (a
    Piecewise or Min switch, from :func:`slowfast.symbolic.quadrature.kinks`)
    when one lies within 1e-7.
    """
    from ..symbolic import codegen
    from ..symbolic.quadrature import kinks

    lo, hi = laws.y_range
    ys = np.linspace(lo, hi, 20001)
    out: list[float] = []
    for r, src in enumerate(laws.capture_source):
        comp = system.components[int(src)]
        assert isinstance(comp, Leaky)
        expr = codegen.substitute(comp.control, laws.params)
        exact = kinks(expr, y_symbol, lo, hi) if isinstance(expr, sp.Expr) else []
        w = np.array([laws.control(r, s) for s in ys])
        dw = np.sign(np.diff(w))
        moving = np.nonzero(dw != 0)[0]
        for i0, i in zip(moving[:-1], moving[1:], strict=True):
            if dw[i0] != dw[i]:
                a, b = ys[i0], ys[min(i + 1, len(ys) - 1)]
                sign = 1.0 if dw[i0] < 0 else -1.0  # a minimum after a fall
                res = optimize.minimize_scalar(lambda s, r=r, sign=sign: sign * laws.control(r, s),
                                               bounds=(a, b), method="bounded",
                                               options={"xatol": 1e-13})
                yc = float(res.x)
                out.append(next((k for k in exact if abs(k - yc) < 1e-7), yc))
    return sorted(set(out))


def path_breaks(system: System, laws: NumericLaws, motion: PrescribedMotion,
                t_max: float | None) -> tuple[np.ndarray, float]:
    """``(breaks, period)``: the times the kernel splits the path at (``y`` turns, or
    crosses a control's turning value), in ``[0, period)`` for a periodic motion, else
    absolute times on ``[0, t_max]`` with ``period = 0``."""
    times = list(motion.turning_times(t_max))
    for yc in control_turns(system, laws):
        times += list(motion.crossing_times(yc, t_max))
    breaks = np.unique(np.asarray(times, dtype=np.float64))
    return np.ascontiguousarray(breaks), float(motion.period or 0.0)


class DrivenModel:
    """The compiled driven model of one system at fixed parameters, for one motion.

    ``t_max`` is needed for an aperiodic motion (the checks and the path's breaks
    cover ``[0, t_max]``); a periodic motion is checked over one period.
    """

    def __init__(self, system: System, motion: PrescribedMotion,
                 params: Mapping[str, float] | None = None, t_max: float | None = None,
                 laws: NumericLaws | None = None):
        self.system = system
        self.laws = laws or compile_laws(system, params)
        self.params = dict(self.laws.params)
        motion.check(*self.laws.y_range, system.name, t_max)
        self.motion = motion
        self.t_max = t_max
        self.breaks, self.mperiod = path_breaks(system, self.laws, motion, t_max)
        self.kernel = build_kernel(self.laws, motion.module().__name__)
        self._leaky = leaky_tables(self.laws)

    @property
    def schedule_period(self) -> float:
        return float(self.laws.period)

    # ------------------------------------------------------------------ initial state
    def initial_state(self, rng: np.random.Generator, members: int,
                      conventions: DriveConventions | None = None) -> DriveState:
        conv = conventions or DriveConventions()
        if members < 1:
            raise ParameterError(f"members = {members} must be >= 1")
        laws = self.laws
        E0 = float(conv.E_p0) if conv.E_p0 is not None else float(laws.E)
        y0 = float(self.motion.y(0.0))
        fs = np.zeros((members, K.N_FLOAT_PRESCRIBED))
        ist = np.zeros((members, K.N_INT), dtype=np.int64)
        fs[:, K.ENERGY] = math.log(E0)
        comp = np.zeros(members, dtype=np.int64)
        u = rng.uniform(size=members)
        n_comp = len(laws.names)
        if laws.period > 0 and len(laws.stage_fractions):
            off, stage = schedule_start(laws, conv.phase, members, rng)
            fs[:, K.OFFSET] = off
            ist[:, K.STAGE] = stage
            for st in np.unique(stage):
                cands = [int(c) for c in laws.stage_components[st] if c >= 0]
                idx = np.nonzero(stage == st)[0]
                comp[idx] = pick(cands, [laws.volume(c, y0) for c in cands], u[idx])
        else:
            cands = [c for c in range(n_comp) if c not in self._leaky]
            wts = [laws.volume(c, y0) for c in cands]
            if conv.initial == "volume":
                cands += list(self._leaky)
                wts += [e["V_ell"](y0) for e in self._leaky.values()]
            comp = pick(cands, wts, u)
        start_labels(laws, self._leaky, comp, y0, rng.uniform(size=members), fs)
        ist[:, K.COMP] = comp
        for c in range(n_comp):
            if laws.kinds[c] != 2:
                fs[comp == c, K.LOGJ] = 0.5 * laws.d * math.log(E0) + laws.logG(c, y0)
        fs[:, K.THETA] = rng.exponential(1.0, members)
        seeds = rng.integers(0, np.iinfo(np.uint64).max, size=members, dtype=np.uint64,
                             endpoint=True)
        return DriveState(0.0, fs, ist, seeds, lnE0=math.log(E0))

    # ------------------------------------------------------------------ running
    def advance(self, state: DriveState, t_out: Sequence[float] | np.ndarray) -> DriveChunk:
        """Move ``state`` (in place) to ``t_out[-1]``, sampling at every ``t_out >= state.t``."""
        t_out = check_sample_times(t_out, state.t)
        if self.mperiod <= 0 and self.t_max is not None and t_out[-1] > self.t_max * (1 + 1e-12):
            raise ParameterError(f"the aperiodic motion was checked up to t = {self.t_max}, "
                                 f"not {t_out[-1]}")
        (oln,), oc, wall, counters = run_chunk(
            self.kernel, state, t_out, (self.breaks, self.mperiod, self.motion.constants), 1,
            COUNTERS)
        return DriveChunk(t_out, oln - state.lnE0, oc, counters, wall)

    def ensure_compiled(self) -> None:
        """Compile (or load from the cache) the kernel now, with a status line if cold."""
        from ..cache import compiling

        with compiling(f"the driven {self.system.name} model", [self.kernel.advance]):
            state = self.initial_state(np.random.default_rng(0), 1)
            self.advance(state, [0.0])


_CACHE: dict[tuple, DrivenModel] = {}


def compile_driven_model(system: System, motion: PrescribedMotion,
                         params: Mapping[str, float] | None = None,
                         t_max: float | None = None) -> DrivenModel:
    """A :class:`DrivenModel` (built once per process per system, parameters and motion)."""
    resolved = system.resolve(params)
    key = (system.name, id(system), tuple(sorted(resolved.items())), sp.srepr(motion.expr),
           motion.period, None if motion.period is not None else t_max)
    if key not in _CACHE:
        from ..cache import compiling
        from ..symbolic.numeric import laws_cached

        with compiling(f"the {system.name} laws", cold=not laws_cached(system, resolved)):
            laws = compile_laws(system, resolved)
        model = DrivenModel(system, motion, resolved, t_max, laws)
        model.ensure_compiled()
        _CACHE[key] = model
    return _CACHE[key]
