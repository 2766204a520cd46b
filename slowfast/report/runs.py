"""One independent run of the model or of the direct simulation, as a sweep task.

Run ``run`` of ``runs`` uses the ``run``-th generator of
``SeedSequence(seed).spawn(runs)``, exactly as ``slowfast model`` does, so a run
computed on any worker is the same numbers as the same run computed in-process.
The result is reduced at once to ensemble curves (``delta_ke``, its standard
error, ``mean_Eb``) so a task's output is small whatever the ensemble size; the
direct simulation is advanced in member batches for the same reason.
"""

from __future__ import annotations

import functools
import json
import math
import time
from collections.abc import Mapping
from typing import Any

import numpy as np

from .. import __version__
from ..analysis.ensembles import run_generators
from ..analysis.members import MemberSpool, member_arrays
from ..analysis.results import add_units, param_attrs
from ..analysis.samples import Samples
from ..errors import ParameterError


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
    n_t = int(math.floor(t_max / dts + 1e-9)) + 1
    return np.arange(n_t) * dts


def _key(params: Mapping[str, float] | None) -> str:
    return json.dumps(dict(sorted((params or {}).items())))


class _Accumulator:
    """Running sums over member batches of ``x = v**2/2 - E_p/d`` and ``E_b``."""

    def __init__(self, n_t: int):
        self.n = 0
        self.sx = np.zeros(n_t)
        self.sxx = np.zeros(n_t)
        self.seb = np.zeros(n_t)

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


class _Values:
    __slots__ = ("values",)

    def __init__(self, values: np.ndarray):
        self.values = values


class RunCurves:
    """One run's curves on ``t`` and its attributes: what its Dataset holds, without xarray.

    Why: a command that runs in-process (``slowfast model``, ``direct``) never needs
    xarray (with pandas and dask.array, about a second of start-up) unless it saves.
    Reads like the Dataset (``attrs``, ``sizes["t"]``, ``curves["delta_ke"].values``);
    :meth:`to_dataset` is the stored form (units on everything).
    """

    NAMES = ("delta_ke", "delta_ke_se", "mean_Eb")

    def __init__(self, t: np.ndarray, delta_ke: np.ndarray, delta_ke_se: np.ndarray,
                 mean_Eb: np.ndarray, attrs: dict[str, Any]):
        self.t = np.asarray(t, dtype=float)
        self.data = {"delta_ke": np.asarray(delta_ke), "delta_ke_se": np.asarray(delta_ke_se),
                     "mean_Eb": np.asarray(mean_Eb)}
        self.attrs = dict(attrs)

    @property
    def sizes(self) -> dict[str, int]:
        return {"t": len(self.t)}

    def __getitem__(self, name: str) -> _Values:
        return _Values(self.t if name == "t" else self.data[name])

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
