"""One independent run of the model or of the direct simulation, on either wall, as a
sweep task.

Springy wall: :func:`model_run`, :func:`direct_run`, :func:`model_curves`,
:func:`direct_curves`; prescribed: :func:`drive_model_run`, :func:`drive_direct_run`.
Run ``run`` of ``runs`` uses the ``run``-th generator of ``SeedSequence(seed).spawn(runs)``,
so it gives the same numbers on any worker. A run is reduced at once to ensemble curves
(springy: ``delta_ke``, its standard error, ``mean_Eb``; prescribed: the moments of
``ln(E_p/E_p(0))`` and snapshots), so its output is small whatever the ensemble size;
members' arrays go, on request, to a :class:`~slowfast.analysis.members.MemberSpool` as
they are made.
"""

from __future__ import annotations

import functools
import json
import math
import time
from collections.abc import Mapping
from types import SimpleNamespace
from typing import TYPE_CHECKING, Any

import numpy as np

from .. import __version__
from ..analysis.ensembles import run_generators
from ..analysis.growth import CURVES
from ..analysis.members import MemberSpool, invariants, member_arrays
from ..analysis.results import add_units, param_attrs
from ..analysis.samples import Samples
from ..errors import ParameterError

if TYPE_CHECKING:  # the driven modules bring sympy: imported where a drive runs
    import xarray as xr

    from ..driven.motion import PrescribedMotion


@functools.lru_cache(maxsize=16)
def _system(name: str):
    from ..plugins import registry

    return registry().get(name)


@functools.lru_cache(maxsize=16)
def _model(name: str, params_json: str):
    from ..model import compile_model

    return compile_model(_system(name), json.loads(params_json))


@functools.lru_cache(maxsize=16)
def _laws(name: str, params_json: str):
    # the laws alone (no model kernel): what the sample grid of a direct run needs
    from ..symbolic.numeric import compile_laws

    return compile_laws(_system(name), json.loads(params_json))


@functools.lru_cache(maxsize=16)
def _table(name: str, params_json: str):
    system = _system(name)
    if system.table is None:
        raise ParameterError(f"system {name!r} has no billiard table: no direct simulation")
    params = system.resolve(json.loads(params_json))
    from ..direct.engine import system_table

    return system_table(system, params), params


def sample_times(name: str, params: Mapping[str, float], t_max: float,
                 sample_dt: float | None) -> np.ndarray:
    """The common grid of both methods: ``sample_dt`` or the model's default spacing."""
    from .. import arguments as A  # noqa: N812
    from ..model.ensemble import default_sample_dt

    dts = float(sample_dt) if sample_dt else default_sample_dt(_laws(name, _key(params)))
    if t_max / dts > A.MAX_SAMPLES:  # before np.arange tries to allocate them
        raise ParameterError(f"{A.arg('t_max')} = {t_max:g} is {t_max / dts:.3g} samples of "
                             f"{dts:.3g}, more than {A.MAX_SAMPLES:g}: use a larger "
                             f"{A.arg('sample_dt')}")
    return grid(t_max, dts)


def grid(t_max: float, dt: float) -> np.ndarray:
    """Every multiple of ``dt`` up to ``t_max`` (the sample grid of every run)."""
    return np.arange(int(math.floor(t_max / dt + 1e-9)) + 1) * dt


def _key(params: Mapping[str, float] | None) -> str:
    return json.dumps(dict(sorted((params or {}).items())))


class _Accumulator:
    """Running sums over member batches of ``x = v**2/2 - E_p/d`` and ``E_b``."""

    def __init__(self, n_t: int):
        self.n = 0
        self.sx, self.sxx, self.seb = (np.zeros(n_t) for _ in range(3))

    def add(self, s: Samples) -> None:
        x = 0.5 * s.v**2 - s.E_p / s.d
        self.n += x.shape[0]
        self.sx += x.sum(axis=0)
        self.sxx += (x * x).sum(axis=0)
        self.seb += (s.E - s.E_p).sum(axis=0)

    def curves(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        mean = self.sx / self.n
        var = np.maximum(self.sxx / self.n - mean**2, 0.0) * self.n / max(self.n - 1, 1)
        return mean, np.sqrt(var / self.n), self.seb / self.n


class RunCurves:
    """One run's curves on ``t`` and its attributes: what its Dataset holds, without xarray.

    Why: a command that runs in-process (``slowfast model``, ``direct``) never needs
    xarray (with pandas and dask.array, about a second of start-up) unless it saves.
    Reads like the Dataset (``attrs``, ``sizes["t"]``, ``curves["delta_ke"].values``);
    :meth:`to_dataset` is the stored form (units on everything).
    """

    def __init__(self, t: np.ndarray, delta_ke: np.ndarray, delta_ke_se: np.ndarray,
                 mean_Eb: np.ndarray, attrs: dict[str, Any]):
        self.t = np.asarray(t, dtype=float)
        self.data = {"delta_ke": np.asarray(delta_ke), "delta_ke_se": np.asarray(delta_ke_se),
                     "mean_Eb": np.asarray(mean_Eb)}
        self.attrs = dict(attrs)

    @property
    def sizes(self) -> dict[str, int]:
        return {"t": len(self.t)}

    def __getitem__(self, name: str) -> SimpleNamespace:
        return SimpleNamespace(values=self.t if name == "t" else self.data[name])

    def to_dataset(self):
        """The run as an :class:`xarray.Dataset` (the sweep store's task file)."""
        import xarray as xr

        return add_units(xr.Dataset({k: ("t", v) for k, v in self.data.items()},
                                    coords={"t": self.t}, attrs=dict(self.attrs)))


def model_run(system: str, ensemble: float, members: int, run: int, runs: int, seed: int,
              t_max: float, params: dict | None = None, sample_dt: float | None = None,
              phase: str = "synchronised", initial: str = "volume", dt: float | None = None,
              until_fit: bool = False, bar_phase: str | float = "uniform"):
    """Run ``run`` of the Markov-switching model as an ``xarray.Dataset`` (a sweep task)."""
    return model_curves(system, ensemble, members, run, runs, seed, t_max, params, sample_dt,
                        phase, initial, dt, until_fit, bar_phase).to_dataset()


def direct_run(system: str, m: float, ensemble: float, members: int, run: int, runs: int,
               seed: int, t_max: float, params: dict | None = None,
               sample_dt: float | None = None, batch: int = 2000, lanes: int | None = None):
    """Run ``run`` of the direct simulation at mass ratio ``m`` as an ``xarray.Dataset``."""
    return direct_curves(system, m, ensemble, members, run, runs, seed, t_max, params,
                         sample_dt, batch, lanes=lanes).to_dataset()


def _resolved_params(kwargs: dict[str, Any]) -> dict[str, Any]:
    """A sweep task's arguments with the system's default parameter values filled in
    (:func:`slowfast.sweeps.tasks.resolved_kwargs`): its key then changes when a default
    does, so a run under other defaults is never reused as this one."""
    return {**kwargs, "params": _system(kwargs["system"]).resolve(kwargs.get("params") or {})}


model_run.resolve_defaults = _resolved_params  # type: ignore[attr-defined]
direct_run.resolve_defaults = _resolved_params  # type: ignore[attr-defined]


def model_curves(system: str, ensemble: float, members: int, run: int, runs: int, seed: int,
                 t_max: float, params: dict | None = None, sample_dt: float | None = None,
                 phase: str = "synchronised", initial: str = "volume",
                 dt: float | None = None, until_fit: bool = False,
                 bar_phase: str | float = "uniform", spool: MemberSpool | None = None
                 ) -> RunCurves:
    """Run ``run`` of the Markov-switching model, exactly as ``slowfast model`` runs it
    (``spool``: every member's arrays written there, :mod:`slowfast.analysis.members`)."""
    from ..model import Conventions
    from ..model.ensemble import single_run

    t0 = time.perf_counter()
    model = _model(system, _key(params))
    conv = Conventions(phase=phase, initial=initial, dt=dt, bar_phase=bar_phase)
    t = sample_times(system, params or {}, t_max, sample_dt)
    one = single_run(model, run_generators(seed, runs)[run], ensemble, members, t, conv,
                     until_fit, keep_members=spool is not None)
    if spool is not None:
        spool.write(run, one.members, t=t, laws=model.laws)
    t = t[:one.samples]
    return RunCurves(t, one.delta_ke, one.delta_ke_se, one.mean_Eb, _attrs(
        "model", system, model.params, ensemble, members, run, runs, seed, t_max, None, t0,
        convention_phase=str(phase), convention_initial=initial, dt=model.default_dt(conv),
        max_J_drift=one.max_J_drift))


def direct_curves(system: str, m: float, ensemble: float, members: int, run: int, runs: int,
                  seed: int, t_max: float, params: dict | None = None,
                  sample_dt: float | None = None, batch: int = 2000,
                  lanes: int | None = None, spool: MemberSpool | None = None) -> RunCurves:
    """Run ``run`` of the direct simulation at mass ratio ``m`` (``lanes``: the kernel's
    lanes version of that width, :func:`slowfast.direct.engine.simulate`;
    ``spool``: every member's arrays written there, :mod:`slowfast.analysis.members`)."""
    from ..direct.engine import initial_states, simulate

    t0 = time.perf_counter()
    table, p = _table(system, _key(params))
    E = _system(system).total_energy(p)
    t = sample_times(system, params or {}, t_max, sample_dt)
    rng = run_generators(seed, runs)[run]
    state = initial_states(table, m, E, ensemble, members, rng)
    acc = _Accumulator(len(t))
    counters: dict[str, int] = {}
    drift = 0.0
    for j in range(0, members, batch):
        s = simulate(table, m, E, *(a[j:j + batch] for a in state), t, lanes=lanes)
        acc.add(s)
        if spool is not None:  # the direct simulation does not classify members
            laws = _laws(system, _key(params))
            spool.write(run, member_arrays(s, laws, None), t=t, laws=laws,
                        members=slice(j, j + batch))
        for k, val in s.counters.items():
            counters[k] = counters.get(k, 0) + int(val)
        drift = max(drift, float(np.max(np.abs(s.diagnostics["max_energy_drift"]))))
    dke, se, eb = acc.curves()
    return RunCurves(t, dke, se, eb, _attrs("direct", system, p, ensemble, members, run, runs,
                                            seed, t_max, m, t0, max_energy_drift=drift,
                                            lanes=int(lanes or 0),
                                            **{f"count_{k}": v for k, v in counters.items()}))


def _attrs(method, system, params, ensemble, members, run, runs, seed, t_max, m, t0,
           **extra):
    return {"wall_time_s": time.perf_counter() - t0, "method": method, "system": system,
            "ensemble": float(ensemble),
            "members": int(members), "run": int(run), "runs": int(runs), "seed": int(seed),
            "t_max": float(t_max), **({} if m is None else {"m": float(m)}),
            **param_attrs(params), "version": __version__, **extra}


# ---------------------------------------------------------------------- prescribed wall
#: at most this many sample times per driven run (default spacing)
DRIVE_MAX_SAMPLES = 4000


def drive_sample_dt(motion: PrescribedMotion, schedule_period: float, t_max: float
                    ) -> tuple[float, int]:
    """``(sample_dt, fit_stride)``: about an eighth of the shortest period in play (motion,
    schedule), at most :data:`DRIVE_MAX_SAMPLES` samples over ``t_max``; for a periodic
    motion ``sample_dt`` is ``P/k`` or a multiple of ``P``, so every ``fit_stride``-th
    sample is a multiple of the motion's period ``P`` (the fits use those)."""
    periods = [p for p in (motion.period, schedule_period) if p]
    want = min(periods) / 8.0 if periods else t_max / 1000.0
    want = max(want, t_max / DRIVE_MAX_SAMPLES)
    P = motion.period
    if not P:
        return want, 1
    if want < P:
        k = int(math.floor(P / want))
        if (t_max / (P / k)) > DRIVE_MAX_SAMPLES:
            k = max(1, k - 1)
        return P / k, k
    return P * math.ceil(want / P), 1


def snapshot_indices(n_t: int, snapshots: int) -> np.ndarray:
    """``snapshots`` sample indices spread evenly over the run, the last one at its end."""
    if snapshots <= 0:
        return np.zeros(0, dtype=np.int64)
    return np.unique(np.round(np.linspace(0, n_t - 1, snapshots + 1)[1:]).astype(np.int64))


class _DriveCurves:
    """One driven run's curves and snapshots on ``t``, filled a chunk of samples at a time."""

    def __init__(self, t: np.ndarray, members: int, snapshots: int):
        self.t = np.asarray(t, dtype=float)
        self.snap = snapshot_indices(len(t), snapshots)
        self.curves = {k: np.empty(len(t)) for k in CURVES}
        self.curves["members_in_average"] = np.empty(len(t), dtype=np.int64)
        self.snaps = np.empty((len(self.snap), members))

    def add(self, j: int, log_energy: np.ndarray) -> None:
        """Members' ``ln(E_p/E_p(0))`` at samples ``j, j + 1, ...``."""
        from ..driven.results import reduce_log_energy

        k = j + log_energy.shape[1]
        for name, arr in reduce_log_energy(log_energy).items():
            self.curves[name][j:k] = arr
        for si, idx in enumerate(self.snap):
            if j <= idx < k:
                self.snaps[si] = log_energy[:, idx - j]

    def dataset(self, attrs: Mapping[str, object]) -> xr.Dataset:
        import xarray as xr

        data = {name: ("t", self.curves[name]) for name in (*CURVES, "members_in_average")}
        data["snapshot_log_energy"] = (("snapshot", "member"), self.snaps)
        return xr.Dataset(data, coords={"t": self.t, "snapshot": self.t[self.snap]},
                          attrs=dict(attrs))


def _drive_grid(mot: PrescribedMotion, sched_period: float, t_max: float,
                sample_dt: float | None) -> tuple[np.ndarray, dict[str, float]]:
    """The sample grid of a driven run, and its spacing and fit stride as attributes."""
    dts, stride = (float(sample_dt), 1) if sample_dt else drive_sample_dt(mot, sched_period,
                                                                          t_max)
    return grid(t_max, dts), {"sample_dt": dts, "fit_stride": int(stride)}


def _drive_attrs(system, method: str, mot: PrescribedMotion, members: int, run: int,
                 runs: int, seed: int, t_max: float, spacing: dict, own: dict,
                 sched_period: float, params: Mapping[str, float], t0: float,
                 kernel_s: float, tail: dict, counters: Mapping[str, int]) -> dict:
    """A driven run's attributes, in the order its files have always had them."""
    return dict(system=system.name, method=method, **mot.as_dict(), members=int(members),
                run=int(run), runs=int(runs), seed=int(seed), t_max=float(t_max), **spacing,
                **own, schedule_period=sched_period, **param_attrs(params),
                version=__version__, wall_time_s=time.perf_counter() - t0,
                kernel_time_s=kernel_s, **tail,
                **{f"count_{k}": int(v) for k, v in counters.items()})


def drive_model_run(system, mot: PrescribedMotion, members: int, run: int, runs: int,
                    seed: int, t_max: float, params: Mapping[str, float] | None = None,
                    sample_dt: float | None = None, phase: str | float = "random",
                    initial: str = "volume", snapshots: int = 5, E_p0: float | None = None,
                    chunk_samples: int = 200, spool: MemberSpool | None = None) -> xr.Dataset:
    """Run ``run`` of the driven model of ``system`` (a :class:`~slowfast.spec.System`);
    ``spool``: every member's ``E_p``, ``J``, component and event counts written there as
    the chunks of samples come (:mod:`slowfast.analysis.members`)."""
    from ..driven.engine import DriveConventions, compile_driven_model
    from ..model import _kernels as K  # noqa: N812

    t0 = time.perf_counter()
    conv = DriveConventions(phase=phase, initial=initial, E_p0=E_p0)
    model = compile_driven_model(system, mot, params, t_max)
    t, spacing = _drive_grid(mot, model.schedule_period, t_max, sample_dt)
    state = model.initial_state(run_generators(seed, runs)[run], members, conv)
    curves = _DriveCurves(t, members, snapshots)
    counters: dict[str, int] = {}
    kernel_s = 0.0
    for j in range(0, len(t), chunk_samples):
        ch = model.advance(state, t[j:j + chunk_samples])
        kernel_s += ch.wall_s
        curves.add(j, ch.log_energy)
        if spool is not None:
            spool.write(run, invariants(np.exp(ch.log_energy + state.lnE0), mot.y(ch.t),
                                        model.laws, ch.components), t=t, laws=model.laws,
                        start=j)
        counters = ch.counters
    if spool is not None:
        first = state.diag[:, K.D_FIRST_CAPTURE]
        spool.write(run, {"n_captures": state.counts[:, K.N_CAPTURE],
                          "n_releases": state.counts[:, K.N_RELEASE],
                          "n_splits": state.counts[:, K.N_SPLIT],
                          "first_capture_t": np.where(first < 0, np.nan, first)})
    return curves.dataset(_drive_attrs(
        system, "model", mot, members, run, runs, seed, t_max, spacing,
        dict(convention_phase=str(conv.phase), convention_initial=conv.initial,
             E_p0=float(math.exp(state.lnE0))), model.schedule_period, model.params, t0,
        kernel_s, dict(max_capture_mismatch=float(state.diag[:, K.D_CAPTURE_MISMATCH].max()),
                       max_release_mismatch=float(state.diag[:, K.D_RELEASE_MISMATCH].max())),
        counters))


def drive_direct_run(system, mot: PrescribedMotion, epsilon: float, members: int, run: int,
                     runs: int, seed: int, t_max: float,
                     params: Mapping[str, float] | None = None,
                     sample_dt: float | None = None, stop_ratio: float | None = None,
                     snapshots: int = 5, kernel: str | None = None, max_events: float = 1e15,
                     spool: MemberSpool | None = None) -> xr.Dataset:
    """Run ``run`` of the driven direct simulation of ``system`` (a
    :class:`~slowfast.spec.System`; the draws and the stopping rule of
    :mod:`slowfast.driven.direct`): its curves, snapshots and attributes, as
    :func:`slowfast.driven.results.drive_set` gathers them;
    ``spool``: every member's ``E_p``, ``W`` and stopping time written there
    (:mod:`slowfast.analysis.members`)."""
    from ..direct.kernels import simulate_driven
    from ..driven import direct as D  # noqa: N812

    t0 = time.perf_counter()
    params = system.resolve(params)
    table = system.table(params)
    D.check_table_range(table, mot, t_max)
    stop = D.DEFAULT_STOP_RATIO if stop_ratio is None else float(stop_ratio)
    sp = D.schedule_period(system, params)
    t, spacing = _drive_grid(mot, sp, t_max, sample_dt)
    state0 = D.initial_states(table, mot, epsilon, members, run_generators(seed, runs)[run],
                              t_max)
    c0, k0 = time.process_time(), time.perf_counter()
    E_p, W, counters, diag, name = simulate_driven(table, mot, state0, t, stop_ratio=stop,
                                                   max_events=max_events, kernel=kernel,
                                                   t_max=t_max)
    kernel_s, cpu_s = time.perf_counter() - k0, time.process_time() - c0
    if spool is not None:
        from ..symbolic.numeric import compile_laws

        laws = compile_laws(system, params)  # the direct run knows no components: J where
        spool.write(run, {"W": W, "stop_time": diag["stop_time"], **invariants(  # one is all
            E_p, mot.y(t), laws, None)}, t=t, laws=laws)
    with np.errstate(divide="ignore", invalid="ignore"):
        log_energy = np.log(E_p / E_p[:, :1])
    book = diag["bookkeeping_error"]
    curves = _DriveCurves(t, members, snapshots)
    curves.add(0, log_energy)
    return curves.dataset(_drive_attrs(
        system, "direct", mot, members, run, runs, seed, t_max, spacing,
        dict(epsilon=float(epsilon), stop_ratio=float(stop),
             particle_speed=float(D.particle_speed(mot, epsilon, t_max)),
             wall_speed=float(mot.max_speed(t_max)), kernel=name), sp, params, t0, kernel_s,
        dict(kernel_cpu_s=cpu_s,
             max_bookkeeping_error=float(np.nanmax(book)) if len(book) else 0.0,
             max_violation=float(np.nanmax(diag["max_violation"])) if members else 0.0,
             first_stop_time=float(np.nanmin(diag["stop_time"]))
             if counters["stopped_members"] else float("nan")), counters))
