"""The Markov-switching (random) model: an ensemble of piecewise-deterministic members.

Each member carries its bar state ``(y, v)``, its component and that component's
invariant ``J``; between events it follows the averaged law of its component (the
integrator and event location: :mod:`.slow_springy`). Everything comes from
:func:`slowfast.symbolic.numeric.compile_laws`; no billiard is named here.

The initial state draws, in order, from the run's Generator: the bar
(:func:`slowfast.analysis.ensembles.bar_states`, ``E_p = E - E_b``), the schedule phase
(``phase``), the component (``initial``), the release labels of members that start
trapped, and an Exp(1) capture threshold and a 64-bit seed per member for the in-kernel
splitmix64 stream; each step is described in docs/explanation/random-model.md ("How an
initial ensemble is drawn"). Everything is drawn in bulk before the kernel runs and the
kernel's randomness is per member, so a seed gives the same numbers whatever
``numba.get_num_threads()`` is.
"""

from __future__ import annotations

import math
import time
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from typing import ClassVar

import numpy as np

from ..analysis.ensembles import bar_states, check_fraction
from ..analysis.samples import Samples
from ..errors import ParameterError
from ..spec import Leaky, System
from ..symbolic.numeric import NumericLaws, compile_laws
from ..threads import run_members
from . import _kernels as K  # noqa: N812 - column constants

PHASES = ("synchronised", "random")
INITIALS = ("volume", "equal", "chaotic")
#: the springy model's counters and per-member diagnostics, by name -> column
COUNTERS = {"splits": K.N_SPLIT, "captures": K.N_CAPTURE, "releases": K.N_RELEASE,
            "steps": K.N_STEP, "unbracketed_events": K.N_EVENT_FAIL,
            "quick_returns": K.N_QUICK_RETURN, "turning_returns": K.N_TURNING_RETURN}
DIAGNOSTICS = {"J_drift": K.D_JDRIFT, "energy_drift": K.D_EDRIFT,
               "release_mismatch": K.D_RELEASE_MISMATCH,
               "capture_mismatch": K.D_CAPTURE_MISMATCH, "first_capture_t": K.D_FIRST_CAPTURE}


def bar_frequency(laws: NumericLaws) -> float:
    """``2 pi / T``, ``T`` the bar's shortest period alone on ``U`` at energies up to ``E``
    (``sqrt(k)`` for a quadratic ``U``; :meth:`slowfast.spec.System.bar_period`)."""
    return float(laws.module.META["bar_frequency"])


@dataclass(frozen=True)
class Conventions:
    """The choices the paper leaves open, as options (docs/explanation/random-model.md).

    ``dt`` is the RK4 step (``None``: the bar period :attr:`Model.bar_period` over
    :attr:`steps_per_period`, 24 by default: the step study on that page; a multiple of
    8 keeps the default sample times, every eighth of a period, on step ends);
    ``project`` keeps the projection onto the invariant level on (switch it off only to
    measure the bare integrator).
    """

    phase: str | float = "synchronised"
    initial: str = "volume"
    dt: float | None = None
    project: bool = True
    steps_per_period: int = 24
    bar_phase: str | float = "uniform"

    def __post_init__(self) -> None:
        object.__setattr__(self, "phase", check_phase(self.phase, PHASES))
        if self.initial not in INITIALS:
            raise ParameterError(f"initial = {self.initial!r} must be one of {', '.join(INITIALS)}")
        if self.dt is not None and not self.dt > 0:
            raise ParameterError(f"dt = {self.dt} must be > 0")
        if self.steps_per_period < 4:
            raise ParameterError("steps_per_period must be >= 4")

    def as_dict(self) -> dict[str, object]:
        return {"phase": str(self.phase), "initial": self.initial,
                "dt": -1.0 if self.dt is None else float(self.dt), "project": int(self.project),
                "steps_per_period": self.steps_per_period, "bar_phase": str(self.bar_phase)}


def check_phase(phase: str | float, phases: tuple[str, ...]) -> str | float:
    """A schedule phase as both models take it: one of ``phases``, or a fraction of the
    schedule's period in ``[0, 1)``."""
    if isinstance(phase, str) and phase not in phases:
        try:
            phase = float(phase)
        except ValueError:
            raise ParameterError(f"phase {phase!r} must be one of {', '.join(phases)} or a "
                                 "number in [0, 1)") from None
    if not isinstance(phase, str) and not 0.0 <= float(phase) < 1.0:
        raise ParameterError(f"phase = {phase} must lie in [0, 1) (fraction of the schedule "
                             "period)")
    return phase


@dataclass
class ModelState:
    """Every member's state at time ``t`` (column layout in :mod:`._kernels`)."""

    #: the slow law's counter and diagnostic widths: the kernel writes that many columns
    n_count: ClassVar[int] = K.N_COUNT
    n_diag: ClassVar[int] = K.N_DIAG

    t: float
    floats: np.ndarray  # (members, N_FLOAT)
    ints: np.ndarray  # (members, N_INT)
    rng: np.ndarray  # (members,) uint64
    counts: np.ndarray = field(default=None)  # (members, n_count) int64
    diag: np.ndarray = field(default=None)  # (members, n_diag)

    def __post_init__(self) -> None:
        n = self.floats.shape[0]
        if self.counts is None:
            self.counts = np.zeros((n, self.n_count), dtype=np.int64)
        if self.diag is None:
            self.diag = np.zeros((n, self.n_diag))
            self.diag[:, K.D_FIRST_CAPTURE] = -1.0
            self.diag[:, K.D_FIRST_RELEASE] = -1.0

    @property
    def members(self) -> int:
        return self.floats.shape[0]

    @property
    def components(self) -> np.ndarray:
        return self.ints[:, K.COMP]


def schedule_start(laws: NumericLaws, phase: str | float, members: int,
                   rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``(offset, stage)`` of every member at ``t = 0`` on the schedule: its offset into
    the period (drawn for ``phase="random"``) and the stage active there."""
    P = laws.period
    if phase == "synchronised":
        off = np.zeros(members)
    elif phase == "random":
        off = rng.uniform(0.0, P, members)
    else:
        off = np.full(members, float(phase) * P)
    cum = np.concatenate([[0.0], np.cumsum(laws.stage_fractions)])
    cum[-1] = 1.0
    stage = np.clip(np.searchsorted(cum, off / P, side="right") - 1, 0,
                    len(laws.stage_fractions) - 1)
    return off, stage


def start_labels(laws: NumericLaws, leaky: Mapping[int, dict], comp: np.ndarray,
                 y: float | np.ndarray, u: np.ndarray, floats: np.ndarray) -> None:
    """The release labels of the members that start trapped, into ``floats``: ``u``
    (uniform, one per member) inverts the label CDF above the control at each member's
    ``y`` (one ``y`` for all members on a prescribed path)."""
    for tc, e in leaky.items():
        idx = np.nonzero(comp == tc)[0]
        if len(idx) == 0:
            continue
        if "cdf" not in e:
            raise ParameterError("a member starts trapped but the release rule has no labels")
        w0 = (laws.control(e["rule"], y) if np.ndim(y) == 0
              else np.array([laws.control(e["rule"], y[i]) for i in idx]))
        F0 = np.interp(w0, e["w_grid"], e["cdf"])
        F = F0 + u[idx] * (e["cdf"][-1] - F0)
        floats[idx, K.LABEL] = np.interp(F, e["cdf"], e["w_grid"])


def check_sample_times(t_out: Sequence[float] | np.ndarray, t: float) -> np.ndarray:
    """``t_out`` as the kernels take it, checked: increasing, none before the state's
    time ``t``."""
    t_out = np.ascontiguousarray(t_out, dtype=np.float64)
    if t_out.ndim != 1 or len(t_out) == 0 or np.any(np.diff(t_out) <= 0):
        raise ParameterError("sample times must be a non-empty increasing sequence")
    if t_out[0] < t:
        raise ParameterError(f"sample times start at {t_out[0]}, before the state's t = {t}")
    return t_out


def pick(cands: list[int], weights: list[float], u: np.ndarray | float) -> np.ndarray:
    """The candidate each uniform ``u`` picks, with probability proportional to its weight."""
    w = np.array(weights, dtype=float)
    return np.array(cands)[np.minimum(np.searchsorted(np.cumsum(w) / w.sum(), u, side="right"),
                                      len(cands) - 1)]


def run_chunk(kernel: K.Kernel, state: ModelState, t_out: np.ndarray, args: tuple, n_out: int,
              counters: Mapping[str, int]) -> tuple:
    """Run ``kernel`` over every member from ``state.t`` to ``t_out[-1]`` (``state`` in
    place): ``(samples, components, wall_s, counters)``, ``samples`` its ``n_out`` float
    outputs and ``counters`` the members' counts summed, by name."""
    shape = (state.members, len(t_out))
    outs = tuple(np.empty(shape) for _ in range(n_out))
    oc = np.empty(shape, dtype=np.int8)
    t0 = time.perf_counter()
    run_members(kernel.advance, shape[0], state.floats, state.ints, state.rng, float(state.t),
                t_out, args, outs, oc, state.counts, state.diag)
    wall = time.perf_counter() - t0
    state.t = float(t_out[-1])
    counts = state.counts.sum(axis=0)
    return outs, oc, wall, {name: int(counts[k]) for name, k in counters.items()}


@dataclass(frozen=True)
class Chunk:
    """Samples at the requested times plus each member's component there."""

    samples: Samples
    components: np.ndarray  # (members, n_t) int8


class Model:
    """The compiled model of one system at fixed parameters."""

    def __init__(self, system: System, params: Mapping[str, float] | None = None,
                 laws: NumericLaws | None = None):
        self.system = system
        self.laws = laws or compile_laws(system, params)
        self.params = dict(self.laws.params)
        self.kernel = K.build_kernel(self.laws)
        self._omega = bar_frequency(self.laws)
        self.bar = system.bar_potential(self.params)
        assert all(isinstance(system.components[s], Leaky) for s in self.laws.capture_source)
        self._leaky = leaky_tables(self.laws)

    # ------------------------------------------------------------------ numbers
    @property
    def bar_period(self) -> float:
        """The bar's shortest period alone on ``U`` at energies up to ``E`` (by quadrature;
        ``2 pi / sqrt(k)`` for a quadratic ``U``)."""
        return 2 * math.pi / self._omega

    def default_dt(self, conventions: Conventions | None = None) -> float:
        c = conventions or Conventions()
        return float(c.dt) if c.dt is not None else self.bar_period / c.steps_per_period

    # ------------------------------------------------------------------ initial state
    def initial_state(self, rng: np.random.Generator, fraction: float, members: int,
                      conventions: Conventions | None = None) -> ModelState:
        """Members at ``t = 0`` drawn as the module docstring says."""
        conv = conventions or Conventions()
        check_fraction(fraction)
        if members < 1:
            raise ParameterError(f"members = {members} must be >= 1")
        laws = self.laws
        E = laws.E
        y, v = bar_states(rng, E, self.bar, fraction, members, conv.bar_phase)
        Ep = E - 0.5 * v**2 - np.array([laws.U(s) for s in y])
        n_comp = len(laws.names)
        fs = np.zeros((members, K.N_FLOAT))
        ist = np.zeros((members, K.N_INT), dtype=np.int64)
        fs[:, K.Y], fs[:, K.V], fs[:, K.EP] = y, v, Ep
        comp = np.zeros(members, dtype=np.int64)
        u = rng.uniform(size=members)
        vol = conv.initial == "volume"
        if laws.period > 0 and len(laws.stage_fractions):
            off, stage = schedule_start(laws, conv.phase, members, rng)
            fs[:, K.OFFSET] = off
            ist[:, K.STAGE] = stage
            for i in range(members):
                cands = [c for c in laws.stage_components[stage[i]] if c >= 0]
                comp[i] = pick(cands, [laws.volume(c, y[i]) if vol else 1.0 for c in cands], u[i])
        else:
            free = [c for c in range(n_comp) if c not in self._leaky]
            held = {} if conv.initial == "chaotic" else self._leaky
            for i in range(members):
                comp[i] = pick(free + list(held),
                               [laws.volume(c, y[i]) if vol else 1.0 for c in free]
                               + [e["V_ell"](y[i]) if vol else 1.0 for e in held.values()], u[i])
        start_labels(laws, self._leaky, comp, y, rng.uniform(size=members), fs)
        ist[:, K.COMP] = comp
        for i in range(members):
            c = comp[i]
            if laws.kinds[c] != 2:
                fs[i, K.LOGJ] = 0.5 * laws.d * math.log(Ep[i]) + laws.logG(c, y[i])
        fs[:, K.THETA] = rng.exponential(1.0, members)
        seeds = rng.integers(0, np.iinfo(np.uint64).max, size=members, dtype=np.uint64,
                             endpoint=True)
        return ModelState(0.0, fs, ist, seeds)

    # ------------------------------------------------------------------ running
    def advance(self, state: ModelState, t_out: Sequence[float] | np.ndarray,
                conventions: Conventions | None = None) -> Chunk:
        """Move ``state`` (in place) to ``t_out[-1]``, sampling at every ``t_out >= state.t``."""
        conv = conventions or Conventions()
        t_out = check_sample_times(t_out, state.t)
        dt = self.default_dt(conv)
        (oy, ov, oep), oc, wall, counters = run_chunk(self.kernel, state, t_out,
                                                      (dt, bool(conv.project)), 3, COUNTERS)
        diagnostics = {name: state.diag[:, k].copy() for name, k in DIAGNOSTICS.items()}
        diagnostics.update(wall_s=np.array([wall]), dt=np.array([dt]))
        s = Samples(t_out, oy, ov, oep, self.laws.d, self.laws.E, counters, diagnostics)
        return Chunk(s, oc)

    def ensure_compiled(self) -> None:
        """Compile (or load from the cache) the kernel now, with a status line if it is cold.

        Called before any timed or progress-tracked work, so that a progress bar's
        rate and ETA measure simulation and not the compiler.
        """
        from ..cache import compiling

        with compiling(f"the {self.system.name} model", [self.kernel.advance]):
            state = self.initial_state(np.random.default_rng(0), 0.5, 1)
            self.advance(state, [state.t])

    def simulate(self, rng: np.random.Generator, fraction: float, members: int,
                 t_out: Sequence[float] | np.ndarray,
                 conventions: Conventions | None = None) -> Chunk:
        """A fresh ensemble from :meth:`initial_state`, sampled at ``t_out``."""
        state = self.initial_state(rng, fraction, members, conventions)
        return self.advance(state, t_out, conventions)


def leaky_tables(laws) -> dict[int, dict[str, object]]:
    """Per trapped component (by index): the rule that fills it, its leaky source's
    volumes ``V``/``V_ell``, the largest control value ``w_max`` over the reachable range,
    and the CDF of the release label on a fine grid (both models draw labels from it)."""
    out: dict[int, dict[str, object]] = {}
    lo, hi = laws.y_range
    ys = np.linspace(lo, hi, 20001)
    for r, (src, tgt) in enumerate(zip(laws.capture_source, laws.capture_target, strict=True)):
        w_of_y = np.array([laws.control(r, s) for s in ys])
        w_lo, w_max = float(w_of_y.min()), float(w_of_y.max())
        entry: dict[str, object] = {"source": int(src), "rule": r, "V": laws.source_volume[r],
                                    "V_ell": laws.lost_volume[r], "w_max": w_max}
        if r < len(laws.label_density) and w_max > w_lo:
            dens = laws.label_density[r]
            wg = np.linspace(w_lo, w_max, 20001)
            fg = np.array([max(0.0, float(dens(x))) for x in wg])
            cdf = np.concatenate([[0.0], np.cumsum(0.5 * (fg[1:] + fg[:-1]) * np.diff(wg))])
            entry["w_grid"], entry["cdf"] = wg, cdf
        out[int(tgt)] = entry
    return out


_CACHE: dict[tuple, Model] = {}


def compile_model(system: System, params: Mapping[str, float] | None = None) -> Model:
    """A :class:`Model` for ``system`` at ``params`` (compiled once per process)."""
    resolved = system.resolve(params)
    key = (system.name, id(system), tuple(sorted(resolved.items())))
    if key not in _CACHE:
        from ..cache import compiling
        from ..symbolic.numeric import laws_cached

        # the derivation and tables come before the kernel: one line for both
        with compiling(f"the {system.name} model", cold=not laws_cached(system, resolved)):
            model = Model(system, resolved)
            model.ensure_compiled()
        _CACHE[key] = model
    return _CACHE[key]
