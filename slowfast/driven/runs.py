"""One driven run as a dataset, and the sample grid every driven method shares.

Run ``run`` of ``runs`` draws from ``SeedSequence(seed).spawn(runs)[run]``
(:func:`slowfast.analysis.ensembles.run_generators`), as every springy run does, so a
run is the same numbers in-process or on a sweep worker. A run is reduced at once
to ensemble curves (:func:`slowfast.driven.results.reduce_log_energy`) plus the
members' ``ln(E_p/E_p(0))`` at a few snapshot times, so its output is small
whatever the ensemble size; :func:`slowfast.driven.results.drive_set` gathers runs.

A direct driven run should return a dataset with the same variables and
attributes (``method="direct"``, ``epsilon``, ``stop_ratio``), members that
stopped as NaN from then on: :func:`run_dataset` makes one from every member's
``ln(E_p/E_p(0))`` on the sample grid (:func:`default_sample_dt`, :func:`sample_times`),
and :func:`particle_speed` turns ``epsilon`` into the particle's initial speed.
"""

from __future__ import annotations

import functools
import math
import time
from collections.abc import Mapping

import numpy as np

from .. import __version__
from ..analysis.ensembles import run_generators
from ..analysis.members import MemberSpool, invariants
from ..model._kernels import D_CAPTURE_MISMATCH, D_RELEASE_MISMATCH
from .motion import PrescribedMotion
from .motion import motion as make_motion
from .results import CURVES, reduce_log_energy

#: at most this many sample times per run (default spacing)
MAX_SAMPLES = 4000


def default_sample_dt(motion: PrescribedMotion, schedule_period: float, t_max: float
                      ) -> tuple[float, int]:
    """``(sample_dt, fit_stride)``: about an eighth of the shortest period in play (motion,
    schedule), at most :data:`MAX_SAMPLES` samples over ``t_max``; for a periodic motion
    ``sample_dt`` is ``P/k`` or a multiple of ``P``, so every ``fit_stride``-th sample is a
    multiple of the motion's period ``P`` (the fits use those)."""
    periods = [p for p in (motion.period, schedule_period) if p]
    want = min(periods) / 8.0 if periods else t_max / 1000.0
    want = max(want, t_max / MAX_SAMPLES)
    P = motion.period
    if not P:
        return want, 1
    if want < P:
        k = int(math.floor(P / want))
        if (t_max / (P / k)) > MAX_SAMPLES:
            k = max(1, k - 1)
        return P / k, k
    return P * math.ceil(want / P), 1


def sample_times(t_max: float, sample_dt: float) -> np.ndarray:
    n_t = int(math.floor(t_max / sample_dt + 1e-9)) + 1
    return np.arange(n_t) * sample_dt


def snapshot_indices(n_t: int, snapshots: int) -> np.ndarray:
    """``snapshots`` sample indices spread evenly over the run, the last one at its end."""
    if snapshots <= 0:
        return np.zeros(0, dtype=np.int64)
    return np.unique(np.round(np.linspace(0, n_t - 1, snapshots + 1)[1:]).astype(np.int64))


def particle_speed(motion: PrescribedMotion, epsilon: float, t_max: float | None = None) -> float:
    """The particle's initial speed for the direct simulation: ``epsilon`` is the largest
    wall speed over the particle's speed at ``t = 0``, so ``max|y'| / epsilon``
    (the largest speed over one period, or over ``[0, t_max]`` for an aperiodic motion)."""
    return motion.max_speed(t_max) / float(epsilon)


def run_dataset(t: np.ndarray, log_energy: np.ndarray, snapshots: int = 5,
                attrs: Mapping[str, object] | None = None):
    """One run's dataset from every member's ``ln(E_p/E_p(0))`` at the times ``t``
    (members x times; NaN once a member has stopped): the curves of
    :func:`slowfast.driven.results.reduce_log_energy`, the snapshots, and ``attrs`` (which
    must hold ``system``, ``method``, ``run`` and ``members``; a direct run adds
    ``epsilon`` and ``stop_ratio``). What :func:`slowfast.driven.results.drive_set` gathers."""
    import xarray as xr

    t = np.asarray(t, dtype=float)
    x = np.asarray(log_energy, dtype=float)
    if x.ndim != 2 or x.shape[1] != len(t):
        raise ValueError(f"log_energy must be (members, {len(t)}), got {x.shape}")
    red = reduce_log_energy(x)
    snap = snapshot_indices(len(t), snapshots)
    data = {name: ("t", red[name]) for name in (*CURVES, "members_in_average")}
    data["snapshot_log_energy"] = (("snapshot", "member"), x[:, snap].T)
    ds = xr.Dataset(data, coords={"t": t, "snapshot": t[snap]})
    ds.attrs.update(dict(attrs or {}))
    missing = {"system", "method", "run", "members"} - set(ds.attrs)
    if missing:
        raise ValueError(f"run_dataset: attrs lack {sorted(missing)}")
    return ds


@functools.lru_cache(maxsize=16)
def _system(name: str):
    from ..plugins import registry

    return registry().get(name)


def model_run_of(system, mot: PrescribedMotion, members: int, run: int, runs: int, seed: int,
                 t_max: float, params: Mapping[str, float] | None = None,
                 sample_dt: float | None = None, phase: str | float = "random",
                 initial: str = "volume", snapshots: int = 5, E_p0: float | None = None,
                 chunk_samples: int = 200, spool: MemberSpool | None = None):
    """Run ``run`` of the driven model of ``system`` (a :class:`~slowfast.spec.System`);
    ``spool``: every member's ``E_p``, ``J``, component and event counts written there as
    the chunks of samples come (:mod:`slowfast.analysis.members`)."""
    import xarray as xr

    from ..model import _kernels as K  # noqa: N812
    from .engine import DriveConventions, compile_driven_model

    t0 = time.perf_counter()
    conv = DriveConventions(phase=phase, initial=initial, E_p0=E_p0)
    model = compile_driven_model(system, mot, params, t_max)
    if sample_dt:
        dts, stride = float(sample_dt), 1
    else:
        dts, stride = default_sample_dt(mot, model.schedule_period, t_max)
    t = sample_times(t_max, dts)
    n_t = len(t)
    snap = snapshot_indices(n_t, snapshots)
    state = model.initial_state(run_generators(seed, runs)[run], members, conv)
    curves = {k: np.empty(n_t) for k in CURVES}
    curves["members_in_average"] = np.empty(n_t, dtype=np.int64)
    snaps = np.empty((len(snap), members))
    counters: dict[str, int] = {}
    kernel_s = 0.0
    j = 0
    while j < n_t:
        k = min(n_t, j + chunk_samples)
        ch = model.advance(state, t[j:k])
        kernel_s += ch.wall_s
        red = reduce_log_energy(ch.log_energy)
        for name, arr in red.items():
            curves[name][j:k] = arr
        for si, idx in enumerate(snap):
            if j <= idx < k:
                snaps[si] = ch.log_energy[:, idx - j]
        if spool is not None:
            spool.write(run, invariants(np.exp(ch.log_energy + state.lnE0), mot.y(t[j:k]),
                                        model.laws, ch.components), t=t, laws=model.laws,
                        start=j)
        counters = ch.counters
        j = k
    if spool is not None:
        first = state.diag[:, K.D_FIRST_CAPTURE]
        spool.write(run, {"n_captures": state.counts[:, K.N_CAPTURE],
                          "n_releases": state.counts[:, K.N_RELEASE],
                          "n_splits": state.counts[:, K.N_SPLIT],
                          "first_capture_t": np.where(first < 0, np.nan, first)})
    data = {name: ("t", curves[name]) for name in (*CURVES, "members_in_average")}
    data["snapshot_log_energy"] = (("snapshot", "member"), snaps)
    ds = xr.Dataset(data, coords={"t": t, "snapshot": t[snap]})
    ds.attrs.update(
        system=system.name, method="model", **mot.as_dict(), members=int(members),
        run=int(run), runs=int(runs), seed=int(seed), t_max=float(t_max), sample_dt=dts,
        fit_stride=int(stride),
        convention_phase=str(conv.phase), convention_initial=conv.initial,
        E_p0=float(math.exp(state.lnE0)), schedule_period=model.schedule_period,
        **{f"param_{k}": float(v) for k, v in model.params.items()}, version=__version__,
        wall_time_s=time.perf_counter() - t0, kernel_time_s=kernel_s,
        max_capture_mismatch=float(state.diag[:, D_CAPTURE_MISMATCH].max()),
        max_release_mismatch=float(state.diag[:, D_RELEASE_MISMATCH].max()),
        **{f"count_{k}": int(v) for k, v in counters.items()})
    return ds


def model_run(system: str, motion: str, members: int, run: int, runs: int, seed: int,
              t_max: float, params: dict | None = None, period: float | None = None,
              motion_values: dict | None = None, sample_dt: float | None = None,
              phase: str | float = "random", initial: str = "volume", snapshots: int = 5):
    """:func:`model_run_of` for an installed system by name (what sweep workers call)."""
    mot = make_motion(motion, period, **(motion_values or {}))
    return model_run_of(_system(system), mot, members, run, runs, seed, t_max, params,
                        sample_dt, phase, initial, snapshots)


__all__ = ["MAX_SAMPLES", "default_sample_dt", "model_run", "model_run_of", "particle_speed",
           "run_dataset", "sample_times", "snapshot_indices"]
