"""Direct simulation API: validate, draw, allocate, then call a compiled kernel.

Everything that can go wrong with user input is caught and explained here, in Python;
the kernels (:mod:`slowfast.direct.toolkit`) take plain arrays and records and trust
them. Other kernels (:class:`~slowfast.direct.kernels.Kernel`) are registered with
:func:`register_kernel` or a plugin's ``slowfast_direct_kernels`` hook, and chosen by
``Table.kernel`` or ``simulate(kernel=...)``; ``kernel="generic"`` runs every table.

What :func:`run_ensemble` draws, in this order, from ``rng``:

1. the bar, with :func:`slowfast.analysis.ensembles.bar_states`: ``E_b = fraction E``
   at a uniform phase; the particle gets ``E_p = E - E_b``;
2. the particle position, uniform in the free part of the table for that bar
   position (rejection from the bounding box above the bar);
3. the direction. ``d = 2``: angle uniform in ``[0, 2 pi)``, speed
   ``sqrt(2 E_p / m)``. ``d = 1`` (ROB): ``v_x = +-u_p`` and ``v_y = +-sqrt(2 E_p/m)``
   with independent fair signs (horizontal signs first, then vertical).
"""

from __future__ import annotations

import math
import sys
from collections.abc import Mapping

import numpy as np

from ..analysis.ensembles import bar_states, check_fraction
from ..analysis.samples import Samples
from ..errors import ParameterError
from .geometry import Table
from .kernels import KERNELS, get, register, run_springy
from .toolkit import BOUNDARY, COUNTERS, DIAGNOSTICS, Options, new_tally
from .walls import Harmonic, wall_for

#: what :func:`simulate` fills: ``state0[i] = (y_b, v_b, x, y, v_x, v_y)``,
#: ``out[0|1|2, i, j] = y_b, v_b, E_p`` at ``t_grid[j]`` and ``tally`` the members'
#: :data:`~slowfast.direct.toolkit.TALLY` records; the kernels are
#: :class:`~slowfast.direct.kernels.Kernel` records (:mod:`slowfast.direct.kernels`)
register_kernel = register
get_kernel = get


def system_table(system, params: Mapping[str, float]) -> Table:
    """The direct simulation's table of ``system`` at resolved ``params``: the plugin's
    geometry with the slow wall made from the description's potential
    (:func:`slowfast.direct.walls.wall_for`). Raises :class:`ParameterError` where the
    potential disagrees with the table (its minimum off the rest, a reach beyond the
    table's bar range)."""
    if system.table is None:
        raise ParameterError(f"system {system.name!r} has no billiard table (System.table): "
                             "it can only be modelled")
    table = system.table(params)
    lo, hi = table.y_range
    scale = max(abs(lo), abs(hi)) if math.isfinite(lo) and math.isfinite(hi) else 1.0
    E = float(system.total_energy(params))
    wall = wall_for(system.potential, params, table.name, scale, E,
                    held=lambda: _held_range(system, params, table.name))
    # the plugin sized its walls for some reach: the description's bar must stay inside it
    r_lo, r_hi = wall.reach(E)
    if not (lo < r_lo and r_hi < hi):
        raise ParameterError(f"at E = {E:g} the bar reaches y = {r_lo:.6g} .. {r_hi:.6g} in "
                             f"the description's potential, beyond table {table.name}'s bar "
                             f"range ({lo:.6g}, {hi:.6g}): a table that disagrees with the "
                             "description cannot be built")
    return table.with_wall(wall)


def _held_range(system, params: Mapping[str, float], table: str) -> tuple[float, float]:
    """The description's range for a linear ``U``: every component's volume must vanish at
    the end ``U`` falls towards, so that the particle holds the bar back (else refused)."""
    bar = system.bar_potential(params)
    side = 0 if bar.walls[0] else 1
    end, other = bar.y_range[side], bar.y_range[1 - side]
    for name, (at_end, inside) in system.volumes(params, [end, other]).items():
        if not abs(at_end) <= 1e-9 * abs(inside):
            raise ParameterError(
                f"the potential U = {system.potential} of table {table} is linear in y: the "
                f"bar has no well, and in component {name!r} nothing holds it back (that "
                f"volume does not vanish at y = {end:.6g}, where U falls), so it would fall "
                "out of the table between two hits (the model runs it; the direct "
                "simulation needs U, or the particle, to confine the bar)")
    return bar.y_range


_NOTED: set[tuple[str, str]] = set()


def _own_kernel(table: Table, kernel: str | None, lanes: int | None = None):
    """The kernel to run: ``kernel``, else the table's. One not written for the table's
    slow wall is refused when named; the table's own choice falls back to the generic
    kernel, with one note on stderr."""
    own = get_kernel(kernel or table.kernel or "generic")
    kind = table.wall.kind if table.wall is not None else "harmonic"
    if own.supports(kind):
        return own
    if kernel is not None or lanes is not None:
        what = "lanes version" if kernel is None else "kernel"
        raise ParameterError(f"the {own.name!r} direct {what} runs the harmonic wall only, "
                             f"and table {table.name}'s bar moves in U = {table.wall.text}: "
                             + ("use lanes=None" if kernel is None else "use kernel='generic'"))
    from ..cache import notice

    if notice.ENABLED and (table.name, own.name) not in _NOTED:
        _NOTED.add((table.name, own.name))
        print(f"note: the {own.name!r} direct kernel runs the harmonic wall only; table "
              f"{table.name} (U = {table.wall.text}) runs the generic kernel", file=sys.stderr)
    return get_kernel("generic")


def check_mass(m: float) -> float:
    """The particle/bar mass ratio ``m`` must lie in (0, 1)."""
    if not (0.0 < m < 1.0):
        raise ParameterError(f"mass ratio m = {m} must lie in (0, 1)")
    return float(m)


def simulate(
    table: Table,
    m: float,
    E: float,
    y0: np.ndarray,
    v0: np.ndarray,
    px: np.ndarray,
    py: np.ndarray,
    pvx: np.ndarray,
    pvy: np.ndarray,
    t_grid: np.ndarray,
    *,
    frozen: bool = False,
    max_events: float = 1e15,
    check_inside: bool = True,
    kernel: str | None = None,
    lanes: int | None = None,
) -> Samples:
    """Exact event-driven motion of independent members, sampled at ``t_grid``.

    Per member: bar ``(y0, v0)``, particle position ``(px, py)`` and velocity
    ``(pvx, pvy)``. ``E`` is the nominal total energy recorded in the result (each
    member's own energy is measured, and its relative drift reported in
    ``diagnostics["energy_drift"]``). ``frozen=True`` fixes the bar at ``y0``
    (infinitely heavy, no spring): collisions with it are specular; used for
    the billiard checks. The samples are the exact free motion evaluated at the
    grid times, not the state at the nearest event. ``kernel`` overrides
    ``table.kernel``; ``"generic"`` forces the generic kernel. ``lanes=K`` (4, 8 or 16)
    runs the kernel's lock-step lanes version (:mod:`slowfast.direct.lanes`; the same
    events, ``K`` members per thread side by side), where it has one.
    """
    m = check_mass(m)
    arrs = [np.ascontiguousarray(np.atleast_1d(np.asarray(a, float)))
            for a in (y0, v0, px, py, pvx, pvy)]
    n = arrs[0].size
    for name, a in zip(("y0", "v0", "px", "py", "pvx", "pvy"), arrs, strict=True):
        if a.shape != (n,):
            raise ParameterError(f"{name} must have shape ({n},), got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise ParameterError(f"{name} must be finite")
    t_grid = np.ascontiguousarray(np.asarray(t_grid, float))
    if t_grid.ndim != 1 or t_grid.size == 0:
        raise ParameterError("t_grid must be a non-empty 1-d array")
    if t_grid[0] < 0 or np.any(np.diff(t_grid) < 0):
        raise ParameterError("t_grid must be non-negative and non-decreasing")
    lo, hi = table.y_range
    if np.any(arrs[0] <= lo) or np.any(arrs[0] >= hi):
        raise ParameterError(f"bar positions y0 must lie in ({lo}, {hi}) for table "
                             f"{table.name}")
    if check_inside:
        ins = table.inside(arrs[2], arrs[3], arrs[0])
        if not np.all(ins):
            bad = int(np.flatnonzero(~ins)[0])
            raise ParameterError(f"member {bad}: particle ({arrs[2][bad]}, {arrs[3][bad]}) "
                                 f"is outside table {table.name} for y_b = {arrs[0][bad]}")
    if table.wall is None and not frozen:
        raise ParameterError(f"table {table.name} has no slow wall: build it from its "
                             "description (slowfast.direct.system_table) or run it frozen")
    own = _own_kernel(table, kernel, lanes)
    if lanes is not None:
        from .lanes import lane_width

        lanes = lane_width(own, lanes)
    state0 = np.stack(arrs, axis=1)
    if frozen:
        state0[:, 1] = 0.0
    opt = Options(m, bool(frozen), float(max_events))
    out = np.empty((3, n, t_grid.size))
    tally = new_tally(n)
    run_springy(own, table.pack(), opt, state0, t_grid, out, tally, lanes=lanes)
    counters = {nm: int(tally[f].sum()) for nm, f in COUNTERS.items()}
    diagnostics = {nm: tally[f].copy() for nm, f in DIAGNOSTICS.items()}
    diagnostics["events_per_member"] = sum(tally[f] for f in BOUNDARY).astype(float)
    return Samples(t=t_grid, y=out[0], v=out[1], E_p=out[2], d=table.d, E=float(E),
                   counters=counters, diagnostics=diagnostics)


def initial_states(
    table: Table, m: float, E: float, fraction: float, members: int, rng: np.random.Generator
) -> tuple[np.ndarray, ...]:
    """``(y0, v0, px, py, pvx, pvy)`` drawn as the module docstring says."""
    m = check_mass(m)
    check_fraction(fraction)
    if members < 1:
        raise ParameterError(f"members must be >= 1, got {members}")
    if not (E > 0 and math.isfinite(E)):
        raise ParameterError(f"energy E must be finite and > 0, got {E}")
    y0, v0 = bar_states(rng, E, _bar_potential(table, E), fraction, members)
    # (the spring's closed form: bit for bit as before)
    U = 0.5 * table.k * y0**2 if isinstance(table.wall, Harmonic) else table.wall.U(y0)
    E_p = E - (0.5 * v0**2 + U)
    px, py = table.sample_positions(rng, y0)
    speed = np.sqrt(2.0 * np.maximum(E_p, 0.0) / m)
    return (y0, v0, px, py, *directions(table, speed, members, rng))


def directions(table: Table, speed: float | np.ndarray, members: int,
               rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """``(v_x, v_y)`` of ``members`` particles of ``speed``, drawn after their positions:
    ``d = 2``, an angle uniform in ``[0, 2 pi)``; ``d = 1``, ``v_x = +-u_p`` (the table's
    horizontal speed) and ``v_y = +-speed`` with independent fair signs."""
    if table.d == 1:
        return (rng.choice([-1.0, 1.0], members) * table.horizontal_speed,
                rng.choice([-1.0, 1.0], members) * speed)
    ang = rng.uniform(0.0, 2.0 * np.pi, members)
    return speed * np.cos(ang), speed * np.sin(ang)


def _bar_potential(table: Table, E: float):
    """The bar's potential as the initial draws read it
    (:class:`slowfast.spec.orbit.BarPotential`), from the table's wall."""
    from ..spec.orbit import BarPotential

    w = table.wall
    if w is None or isinstance(w, Harmonic):  # a missing wall: Table.k refuses it
        return BarPotential.harmonic_spring(table.k, E)
    lo, hi = w.reach(E)
    walls = (math.isfinite(w.held[0]), math.isfinite(w.held[1]))
    # U is least at the rest, or, linear, at the end it falls towards (held by the gas)
    y_min = lo if walls[0] else hi if walls[1] else 0.0
    return BarPotential(w.U, y_min, (lo, hi), float(E), walls)


def run_ensemble(
    table: Table,
    m: float,
    E: float,
    fraction: float,
    members: int,
    t_max: float,
    n_t: int,
    rng: np.random.Generator,
    **kwargs,
) -> Samples:
    """Ensemble ``E_b(0) = fraction E`` (drawn as above) sampled on ``linspace(0, t_max, n_t)``."""
    if not (t_max > 0 and math.isfinite(t_max)):
        raise ParameterError(f"t_max must be finite and > 0, got {t_max}")
    if n_t < 1:
        raise ParameterError(f"n_t must be >= 1, got {n_t}")
    state = initial_states(table, m, E, fraction, members, rng)
    return simulate(table, m, E, *state, np.linspace(0.0, t_max, n_t), **kwargs)


__all__ = ["KERNELS", "check_mass", "directions", "get_kernel", "initial_states",
           "register_kernel", "run_ensemble", "simulate", "system_table"]
