"""The runners: ``model_runs``, ``direct_runs`` (a springy wall), ``drive_runs`` and
``drive_theory`` (a prescribed one).

Run ``r`` of ``runs`` draws from ``SeedSequence(seed).spawn(runs)[r]`` through the per-run
functions the sweeps use (:mod:`slowfast.report.runs`), so a result here has the same
numbers as the same run inside ``slowfast compare`` on any worker, and the model and the
direct simulation of one seed start from the same draws. Results are a
:class:`~slowfast.analysis.results.RunSet` (springy) or a
:class:`~slowfast.analysis.growth.DriveSet` (prescribed).

.. code-block:: python

    import slowfast

    th = slowfast.drive_theory("rob", motion="0.1*sin(9*t)")      # 0.03263 per unit time
    runs = slowfast.drive_runs("rob", motion="0.1*sin(9*t)", members=2000, runs=10)
    runs.log_energy_rate, runs.log_energy_rate_sem, th.log_energy_rate
    runs.plot()                                                   # <ln E_p/E_p(0)>(t)

A prescribed motion is an expression in ``t`` (a string, parsed and never evaluated; a
sympy expression; or :func:`slowfast.driven.motion`), with values for other symbols as
``motion_values`` and an optional ``period`` (else derived by sympy). Each rate of a
DriveSet (``log_energy_rate``, ``mean_energy_rate``, ``variance_rate``) comes with
``_sem`` (standard error of the mean over runs, alias ``_err``) and ``_std`` (spread).
"""

from __future__ import annotations

import contextlib
import inspect
import logging
import sys
import time
from collections.abc import Callable, Iterator, Mapping
from typing import TYPE_CHECKING

from .. import arguments as A  # noqa: N812 - short: used on every line of the checks
from ..errors import ParameterError
from . import budget
from .systems import BoundSystem, as_bound, installed

if TYPE_CHECKING:
    from ..analysis.members import MemberSpool
    from ..analysis.results import RunSet
    from ..driven.motion import PrescribedMotion
    from ..driven.results import DriveSet, DriveTheory
    from ..spec import System

log = logging.getLogger("slowfast.api")

def check_span(members: int, runs: int, t_max: float, seed: int, sample_dt: float | None,
               fit_start: float, members_low: int = 1) -> dict:
    """The arguments every runner shares, checked. ``members_low``: the fewest members a
    run may have."""
    out = {"members": A.integer("members", members, low=members_low),
           "runs": A.integer("runs", runs), "t_max": A.positive("t_max", t_max),
           "seed": A.integer("seed", seed, low=0),
           "sample_dt": None if sample_dt is None else A.positive("sample_dt", sample_dt),
           "fit_start": A.non_negative("fit_start", fit_start)}
    if out["fit_start"] >= out["t_max"]:
        raise ParameterError(f"{A.arg('fit_start')} = {fit_start} must be below "
                             f"{A.arg('t_max')} = {t_max}")
    if out["sample_dt"] is not None:
        if out["sample_dt"] >= out["t_max"]:
            raise ParameterError(f"{A.arg('sample_dt')} = {sample_dt} must be below "
                                 f"{A.arg('t_max')} = {t_max} (at least two samples)")
        if out["t_max"] / out["sample_dt"] > A.MAX_SAMPLES:
            raise ParameterError(f"{A.arg('t_max')} / {A.arg('sample_dt')} = "
                                 f"{out['t_max'] / out['sample_dt']:.3g} samples, more than "
                                 f"{A.MAX_SAMPLES:g}: use a larger {A.arg('sample_dt')}")
    return out


def check_runs(ensemble: float, members: int, runs: int, t_max: float, seed: int,
               sample_dt: float | None, threshold: float, fit_start: float) -> dict:
    """:func:`check_span` plus the ensemble and the fit threshold (springy runners)."""
    ens = A.open_interval("ensemble", ensemble, 0.0, 1.0)
    out = check_span(members, runs, t_max, seed, sample_dt, fit_start)
    return {"ensemble": ens, **out, "threshold": A.positive("threshold", threshold)}


def each_run(runs: int, desc: str, progress: bool | None,
             one_run: Callable[[int], object]) -> list:
    """``one_run(r)`` for every run ``r`` in order, under one progress bar."""
    out = []
    with _progress(runs, desc, progress) as tick:
        for r in range(runs):
            out.append(one_run(r))
            tick()
    return out


def keep_spool(keep: str, wall: str, method: str, runs: int, members: int
               ) -> MemberSpool | None:
    """``keep`` checked; for ``"members"`` the spool the runs write every member's arrays
    to (:mod:`slowfast.analysis.members`)."""
    from ..analysis.members import KEEPS, KEPT, MemberSpool

    if keep not in KEEPS:
        raise ParameterError(f"{A.arg('keep')} = {keep!r} must be one of "
                             f"{', '.join(map(repr, KEEPS))}")
    return MemberSpool(runs, members, KEPT[wall, method]) if keep == "members" else None


def progress_enabled(progress: bool | None) -> bool:
    """``None``: a bar only when stderr is a terminal (never into a log file or a pipe)."""
    return bool(getattr(sys.stderr, "isatty", lambda: False)() if progress is None else progress)


@contextlib.contextmanager
def _progress(total: int, desc: str, progress: bool | None) -> Iterator[Callable[[], None]]:
    if not progress_enabled(progress):
        yield lambda: None
        return
    from tqdm.auto import tqdm

    with tqdm(total=total, desc=desc, unit="run", file=sys.stderr) as bar:
        yield bar.update


def _call(fn: Callable, name: str, **kwargs: object) -> str:
    """``attrs["call"]``: the call that made a result, with its non-default arguments."""
    base = defaults(fn)
    given = "".join(f", {k}={v!r}" for k, v in kwargs.items() if v != base.get(k))
    return f"slowfast.{fn.__name__}({name!r}{given})"


def _gather(datasets: list, checked: dict, call: str, t0: float,
            spool: MemberSpool | None) -> RunSet:
    from ..report.aggregate import runset

    rs = runset(datasets, checked["threshold"], checked["fit_start"])
    rs.members = None if spool is None else spool.dataset()
    for key in {k for d in datasets for k in d.attrs if k.startswith("max_")}:
        # worst over the runs, not the first run's (runset keeps run 0's attributes)
        rs.attrs[key] = float(max(d.attrs.get(key, float("-inf")) for d in datasets))
    rs.attrs.update(call=call, fit_start=checked["fit_start"],
                    sample_dt=float(datasets[0]["t"].values[1] - datasets[0]["t"].values[0])
                    if datasets[0].sizes["t"] > 1 else float("nan"),
                    elapsed_s=time.perf_counter() - t0)
    log.debug("%s: %d runs in %.1f s", call, len(datasets), time.perf_counter() - t0)
    return rs


def model_runs(system: BoundSystem | System | str, *, ensemble: float = 0.9,
               members: int = 6000, runs: int = 10, t_max: float = 60.0, seed: int = 1,
               sample_dt: float | None = None, threshold: float = 1.0, fit_start: float = 0.0,
               until_fit: bool = False, phase: str | float = "synchronised",
               initial: str = "volume", dt: float | None = None,
               bar_phase: str | float = "uniform", max_events: float | None = None,
               progress: bool | None = None, keep: str = "curves") -> RunSet:
    """``runs`` independent ensembles of the Markov-switching model, with rates.

    ``ensemble`` is ``E_b(0)/E``; ``sample_dt`` the spacing of the ``Delta KE`` samples
    (default: an eighth of the shortest period); ``threshold``/``fit_start`` the fit
    window (the paper's). ``until_fit`` stops each run once the default window is complete
    (another window runs to ``t_max``; the rate is the same). ``phase``, ``initial``,
    ``dt``, ``bar_phase``: the conventions the paper leaves open
    (:class:`slowfast.model.Conventions`). ``max_events``: the budget of RK4 steps over
    all members and runs (default :data:`slowfast.api.budget.DEFAULT_MAX_EVENTS`),
    checked before anything runs. ``progress``: a bar on stderr (default: only on a
    terminal). ``keep="members"`` also keeps every member's ``E_b``, ``E_p``, ``J``,
    component and event counts as :attr:`RunSet.members` (25 bytes per run, member and
    sample, spooled to disk: :mod:`slowfast.analysis.members`).
    """
    bound = as_bound(system)
    checked = check_runs(ensemble, members, runs, t_max, seed, sample_dt, threshold, fit_start)
    spool = keep_spool(keep, "springy", "model", checked["runs"], checked["members"])
    if dt is not None:
        A.positive("dt", dt, high=checked["t_max"])
    _check_conventions(phase, initial, dt, bar_phase)
    budget.check_samples(bound, checked["t_max"], checked["sample_dt"])
    budget.check_model(bound, dt, checked["members"], checked["runs"], checked["t_max"],
                       max_events)
    name = installed(bound)
    from ..report.runs import model_curves

    # model_run stops on the default window; any other window needs the whole run
    stop_early = bool(until_fit) and checked["threshold"] == 1.0 and checked["fit_start"] == 0
    call = _call(model_runs, name, ensemble=ensemble, members=members, runs=runs, t_max=t_max,
                 seed=seed, sample_dt=sample_dt, threshold=threshold, fit_start=fit_start,
                 until_fit=until_fit, phase=phase, initial=initial, dt=dt, bar_phase=bar_phase,
                 keep=keep)
    t0 = time.perf_counter()
    dss = each_run(checked["runs"], f"model {name}", progress, lambda r: model_curves(
        name, checked["ensemble"], checked["members"], r, checked["runs"], checked["seed"],
        checked["t_max"], dict(bound.params), checked["sample_dt"], phase=phase,
        initial=initial, dt=dt, until_fit=stop_early, bar_phase=bar_phase, spool=spool))
    rs = _gather(dss, checked, call, t0, spool)
    rs.attrs["until_fit"] = int(bool(until_fit))
    return rs


def direct_runs(system: BoundSystem | System | str, *, m: float = 1e-5,
                ensemble: float = 0.9, members: int = 6000, runs: int = 10,
                t_max: float = 60.0, seed: int = 1, sample_dt: float | None = None,
                threshold: float = 1.0, fit_start: float = 0.0, batch: int = 2000,
                lanes: int | None = None, max_events: float | None = None,
                progress: bool | None = None, keep: str = "curves") -> RunSet:
    """``runs`` independent ensembles of the direct event-driven simulation at mass ratio
    ``m``; the same arguments, seeds, sample times and result as :func:`model_runs`.

    ``batch`` members are simulated at once (memory). ``lanes=K`` (4, 8 or 16) runs the
    kernel's lock-step lanes version, ``K`` members per thread side by side, where the
    system's kernel has one (:mod:`slowfast.direct.lanes`: the same events). The result's
    attributes add the event counts (``count_*``), the worst relative energy drift and
    ``lanes`` (0: the scalar kernel). ``max_events``: the budget of boundary events over
    all members and runs (default :data:`slowfast.api.budget.DEFAULT_MAX_EVENTS`),
    checked before anything runs. ``keep="members"``: as in :func:`model_runs`, but
    ``component = -1`` and ``J`` NaN unless the system has a component function.
    """
    bound = as_bound(system)
    checked = check_runs(ensemble, members, runs, t_max, seed, sample_dt, threshold, fit_start)
    spool = keep_spool(keep, "springy", "direct", checked["runs"], checked["members"])
    mass = A.open_interval("m", m, 0.0, 1.0)
    batch = A.integer("batch", batch)
    _need_table(bound, "it can only be modelled")
    name = installed(bound)
    lanes = check_lanes(lanes, bound)
    budget.check_samples(bound, checked["t_max"], checked["sample_dt"])
    budget.check_direct(bound, mass, checked["members"], checked["runs"], checked["t_max"],
                        max_events)
    from ..report.runs import direct_curves

    call = _call(direct_runs, name, m=m, ensemble=ensemble, members=members, runs=runs,
                 t_max=t_max, seed=seed, sample_dt=sample_dt, threshold=threshold,
                 fit_start=fit_start, batch=batch, lanes=lanes, keep=keep)
    t0 = time.perf_counter()
    dss = each_run(checked["runs"], f"direct {name} m={mass:g}", progress, lambda r: direct_curves(
        name, mass, checked["ensemble"], checked["members"], r, checked["runs"],
        checked["seed"], checked["t_max"], dict(bound.params), checked["sample_dt"], batch,
        lanes=lanes, spool=spool))
    return _gather(dss, checked, call, t0, spool)


def check_lane_width(lanes: object) -> int | None:
    """``lanes`` as a lane width (one of :data:`slowfast.direct.lanes.WIDTHS`), or ``None``."""
    if lanes is None:
        return None
    from ..direct.lanes import WIDTHS

    K = A.integer("lanes", lanes)
    if K not in WIDTHS:
        raise ParameterError(f"{A.arg('lanes')} = {K} must be one of {', '.join(map(str, WIDTHS))}")
    return K


def lanes_kernel_name(bound: BoundSystem) -> str | None:
    """The name of ``bound``'s direct kernel if it has a lanes version, else ``None``."""
    from ..direct.kernels import with_lanes

    kernel = bound.table().kernel or "generic"
    return kernel if kernel in with_lanes() else None


def check_lanes(lanes: object, bound: BoundSystem) -> int | None:
    """``lanes`` as a lane width for ``bound``'s direct kernel, or ``None``; raises
    :class:`~slowfast.errors.ParameterError` if the kernel has no lanes version."""
    K = check_lane_width(lanes)
    if K is not None and lanes_kernel_name(bound) is None:
        from ..direct.kernels import with_lanes

        raise ParameterError(
            f"{A.arg('lanes')}: system {bound.name!r} runs the direct kernel "
            f"{bound.table().kernel or 'generic'!r}, which has no lanes version (kernels with "
            f"lanes: {', '.join(with_lanes())}); leave {A.arg('lanes')} out")
    return K


def _need_table(bound: BoundSystem, why: str) -> None:
    if not bound.has_table:
        raise ParameterError(f"system {bound.name!r} has no billiard table (System.table): "
                             + why)


def defaults(fn: Callable) -> dict[str, object]:
    """The keyword defaults of ``fn``: the one source for the commands' ``--help`` too."""
    return {k: p.default for k, p in inspect.signature(fn).parameters.items()
            if p.default is not inspect.Parameter.empty}


def _check_conventions(phase, initial, dt=None, bar_phase="uniform", *,
                       wall: str = "springy") -> None:
    """The model's checks of its conventions, before any compile; a message names the
    flag where the caller spelled it so."""
    if wall == "springy":
        from ..model.engine import Conventions as Checked

        kw = dict(phase=phase, initial=initial, dt=dt, bar_phase=bar_phase)
    else:
        from ..driven.engine import DriveConventions as Checked

        kw = dict(phase=phase, initial=initial)
    try:
        Checked(**kw)
    except ParameterError as exc:
        which = next((a for a in ("phase", "initial", "dt") if str(exc).startswith(a)), None)
        if which is not None and A.arg(which) != which:  # say which flag it was
            raise ParameterError(f"{A.arg(which)}: {exc}") from None
        raise
    if bar_phase != "uniform":
        try:
            float(bar_phase)
        except (TypeError, ValueError):
            raise ParameterError(f"{A.arg('bar_phase')} = {bar_phase!r} must be 'uniform' or "
                                 "a number (the initial bar phase)") from None


# ---------------------------------------------------------------------- prescribed wall
METHODS = ("model", "direct", "theory")


def _motion(motion: object, period: float | None,
            motion_values: Mapping[str, float] | None) -> PrescribedMotion:
    from ..driven.motion import motion as make

    if motion is None:
        raise ParameterError(f"{A.arg('motion')} is required: y(t) as an expression in t, "
                             "e.g. '0.1*sin(9*t)'")
    if period is not None:
        A.positive("period", period)
    return make(motion, period, **dict(motion_values or {}))


def check_stop_ratio(method: str, stop_ratio: float | None) -> float | None:
    """``stop_ratio`` (direct only): a member stops when ``E_p/E_p(0)`` reaches it (> 1)."""
    if stop_ratio is None:
        return None
    x = A.positive("stop_ratio", stop_ratio)
    if not x > 1.0:
        raise ParameterError(f"{A.arg('stop_ratio')} = {stop_ratio} must be > 1 (a ratio "
                             "E_p/E_p(0) at which a direct member stops)")
    if method != "direct":
        raise ParameterError(f"{A.arg('stop_ratio')} applies to the direct simulation only "
                             f"(the {method} never stops a member)")
    return x


def check_epsilon(method: str, epsilon: float | None) -> float | None:
    """``epsilon`` in (0, 1), and only for the direct simulation."""
    if method not in METHODS:
        raise ParameterError(f"{A.arg('method')} = {method!r} must be one of {', '.join(METHODS)}")
    if epsilon is None:
        return None
    eps = A.open_interval("epsilon", epsilon, 0.0, 1.0)
    if method != "direct":
        raise ParameterError(f"{A.arg('epsilon')} applies to the direct simulation only (the "
                             f"{method} is the epsilon -> 0 limit)")
    return eps


def drive_theory(system: BoundSystem | System | str, *, motion: object = None,
                 period: float | None = None,
                 motion_values: Mapping[str, float] | None = None) -> DriveTheory:
    """The growth rates in closed form (:mod:`slowfast.driven.theory`) for systems with
    scheduled switches or none. Leaky systems raise
    :class:`~slowfast.errors.ParameterError` (no closed form: use :func:`drive_runs`)."""
    from ..driven.theory import theory

    bound = as_bound(system)
    mot = _motion(motion, period, motion_values)
    t0 = time.perf_counter()
    th = theory(bound.spec, mot, bound.params)
    th.attrs["elapsed_s"] = time.perf_counter() - t0
    th.attrs["call"] = f"slowfast.drive_theory({bound.name!r}, motion={mot.text!r})"
    return th


def drive_runs(system: BoundSystem | System | str, *, motion: object = None,
               method: str = "model", epsilon: float | None = None, members: int = 2000,
               runs: int = 10, t_max: float = 200.0, seed: int = 1,
               period: float | None = None, motion_values: Mapping[str, float] | None = None,
               sample_dt: float | None = None, fit_start: float = 0.0,
               fit_end: float | None = None, phase: str | float = "random",
               initial: str = "volume", snapshots: int = 5,
               stop_ratio: float | None = None, max_events: float | None = None,
               progress: bool | None = None, keep: str = "curves") -> DriveSet:
    """``runs`` independent ensembles of ``members`` driven by ``motion`` up to ``t_max``.

    ``method="model"``: the Markov-switching model on the prescribed path
    (:mod:`slowfast.driven.engine`). ``method="direct"``: the direct simulation of the
    table with its bar moved as prescribed (:mod:`slowfast.driven.direct`), particle
    speed ``max|y'|/epsilon``; a member stops when ``E_p/E_p(0)`` reaches ``stop_ratio``
    (default ``e^18``) and each run's fit window ends before the first stop (``epsilon``
    and ``stop_ratio`` are for this method only). ``sample_dt``: spacing of the curves
    (default an eighth of the shortest period, at most 4000 samples). The rates are OLS
    slopes on ``[fit_start, fit_end]`` (default: the whole run). ``phase``, ``initial``:
    the model's conventions (:class:`slowfast.driven.engine.DriveConventions`).
    ``snapshots``: how many times (evenly spread, the last at ``t_max``) keep every
    member's ``ln E_p`` (histograms). ``max_events``: the budget of events (model path
    segments, direct boundary events) over all members and runs, checked before anything
    runs (default :data:`slowfast.api.budget.DEFAULT_MAX_EVENTS`). ``keep="members"``
    also keeps every member's ``E_p``, ``J`` and component on the sample grid (the model
    adds event counts, the direct simulation the wall's work ``W`` and stopping times) as
    :attr:`DriveSet.members` (:mod:`slowfast.analysis.members`).
    """
    eps = check_epsilon(method, epsilon)
    stop = check_stop_ratio(method, stop_ratio)
    if method == "theory":
        raise ParameterError(f"{A.arg('method')} theory: use drive_theory (no runs)")
    bound = as_bound(system)
    # sample_dt goes on as given: the call's provenance and the sample grid use it so
    checked = check_span(members, runs, t_max, seed, sample_dt, fit_start, members_low=2)
    members, runs, t_max, seed, fit_start = (checked[k] for k in (
        "members", "runs", "t_max", "seed", "fit_start"))
    spool = keep_spool(keep, "prescribed", method, runs, members)
    if fit_end is not None and not fit_start < A.positive("fit_end", fit_end) <= t_max:
        raise ParameterError(f"{A.arg('fit_end')} = {fit_end} must lie in ({A.arg('fit_start')} "
                             f"= {fit_start:g}, {A.arg('t_max')} = {t_max:g}]")
    budget.max_events(max_events)  # a bad budget is refused before the motion's checks
    snapshots = A.integer("snapshots", snapshots, low=0)
    _check_conventions(phase, initial, wall="prescribed")
    mot = _motion(motion, period, motion_values)
    lo, hi = bound.reachable_range()
    mot.check(lo, hi, bound.name, t_max)
    if method == "direct":
        if eps is None:
            raise ParameterError(f"{A.arg('method')} direct needs {A.arg('epsilon')}: the "
                                 "largest wall speed over the particle's initial speed, in "
                                 "(0, 1) (e.g. 0.01)")
        _need_table(bound, f"its driven wall can only be modelled ({A.arg('method')} model "
                           "or theory)")
        if phase != "random" or initial != "volume":
            raise ParameterError(f"{A.arg('phase')} and {A.arg('initial')} are the model's "
                                 "conventions; the direct simulation draws its particles "
                                 "uniformly in the table")
    budget.check_drive_samples(bound, mot, t_max, sample_dt)
    budget.check_drive(bound, mot, method, eps, members, runs, t_max, max_events)
    name = installed(bound)
    from ..driven.results import drive_set
    from ..report.runs import drive_direct_run, drive_model_run

    call = _call(drive_runs, name, motion=mot.text, method=method, epsilon=eps,
                 members=members, runs=runs, t_max=t_max, seed=seed, period=period,
                 sample_dt=sample_dt, fit_start=fit_start, fit_end=fit_end, phase=phase,
                 initial=initial, stop_ratio=stop, keep=keep)
    t0 = time.perf_counter()
    if method == "direct":
        dss = each_run(runs, f"drive {name} direct", progress, lambda r: drive_direct_run(
            bound.spec, mot, eps, members, r, runs, seed, t_max, dict(bound.params),
            sample_dt, stop, snapshots, spool=spool))
    else:
        dss = each_run(runs, f"drive {name} model", progress, lambda r: drive_model_run(
            bound.spec, mot, members, r, runs, seed, t_max, dict(bound.params), sample_dt,
            phase, initial, snapshots, spool=spool))
    rs = drive_set(dss, fit_start, fit_end)
    rs.members = None if spool is None else spool.dataset()
    rs.attrs.update(call=call, elapsed_s=time.perf_counter() - t0)
    return rs


__all__ = ["METHODS", "check_epsilon", "direct_runs", "drive_runs", "drive_theory", "model_runs"]
