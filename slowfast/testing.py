"""What a plugin author imports to test a new system: hypothesis strategies
(:func:`parameters`, :func:`states`) and checks that raise AssertionError
(:func:`check_identities`, :func:`check_invariant_along_flow`, :func:`check_direct`,
:func:`check_santalo`, :func:`check_table`, and :func:`check_system`: all at once).

Every helper that takes a system takes either the description (a
:class:`~slowfast.spec.System`, with ``params`` overriding its defaults) or what the API
gives, ``slowfast.system("rob", k=49)`` (its values used, ``params`` overriding them).
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from typing import Any

import numpy as np
import sympy as sp
from hypothesis import assume
from hypothesis import strategies as st
from scipy.integrate import solve_ivp

from .api.systems import BoundSystem
from .errors import ParameterError
from .spec import System
from .spec.symbols import E_p, J, v, y
from .symbolic.derive import Derivation, _numeric

#: the direct simulation's counters of boundary events
BOUNDARY_EVENTS = ("bar_collisions", "wall_events", "arc_events", "disk_events", "gap_events")

#: What every helper takes as a system: the description or a bound system from the API.
SystemLike = System | BoundSystem


def described(system: SystemLike, params: Mapping[str, float] | None = None
              ) -> tuple[System, dict[str, float]]:
    """``(description, every parameter value)`` of ``system``: a bound system's own values
    or a description's defaults, ``params`` overriding them, checked by
    :meth:`System.resolve` (a mistake raises :class:`~slowfast.errors.ParameterError`)."""
    if isinstance(system, BoundSystem):
        return system.spec, system.spec.resolve({**system.params, **(params or {})})
    if not isinstance(system, System):
        raise TypeError(f"expected a slowfast.spec.System or slowfast.system(...), "
                        f"not {type(system).__name__}")
    return system, system.resolve(params)


def parameters(system: SystemLike, spread: float = 0.3) -> st.SearchStrategy[dict[str, float]]:
    """Valid parameter values of ``system`` within ``(1 +- spread) * default``."""
    system, _ = described(system)

    def one(p):
        lo, hi = ((-spread, spread) if p.default == 0.0
                  else sorted((p.default * (1 - spread), p.default * (1 + spread))))
        lo, hi = max(lo, p.low), min(hi, p.high)
        return st.floats(lo, hi, allow_nan=False, exclude_min=p.low_open and lo == p.low,
                         exclude_max=p.high_open and hi == p.high)

    def valid(values):
        try:
            return system.resolve(values)
        except ParameterError:
            assume(False)

    return st.fixed_dictionaries({p.name: one(p) for p in system.parameters}).map(valid)


def states(system: SystemLike, params: Mapping[str, float] | None = None
           ) -> st.SearchStrategy[tuple[float, float]]:
    """``(y, v)`` with ``v**2/2 + U(y) < E`` (strictly inside the energy surface)."""
    system, params = described(system, params)
    lo, hi = system.reachable_range(params)
    E = system.total_energy(params)
    U = sp.lambdify(y, _numeric(system.potential, system, params), "math")

    def make(pair):
        s, frac = pair
        yy = lo + (hi - lo) * s
        return yy, math.sqrt(2.0 * max(E - U(yy), 0.0)) * frac

    return st.tuples(st.floats(0.02, 0.98), st.floats(-0.95, 0.95)).map(make)


def force_from_invariant_residual(derivation: Derivation, name: str) -> sp.Expr:
    """``F + dE_p/dy`` at fixed ``J`` (symbolic; zero when the law is consistent)."""
    law = derivation.components[name]
    Ep_of_J = (J / law.G) ** (2 / sp.Integer(derivation.system.d))
    res = -sp.diff(Ep_of_J, y) - law.force.subs(E_p, Ep_of_J)
    if not law.G_closed:  # G' = G g for a tabulated G
        res = res.subs(sp.Derivative(law.G, y), law.G * law.dlogG).doit()
    return sp.simplify(res)


def check_identities(system: SystemLike, params: Mapping[str, float] | None = None,
                     derivation: Derivation | None = None, points: int = 25) -> None:
    """Probabilities in [0, 1] summing to 1 and hazards >= 0 on a grid of the reachable range."""
    system, params = described(system, params)
    D = derivation or Derivation(system)
    ys = np.linspace(*system.reachable_range(params), points)
    for split in D.splits:
        probs = np.array([[float(_numeric(p, system, params).subs(y, yy)) for yy in ys]
                          for p in split.probabilities])
        assert np.all(probs >= -1e-15) and np.all(probs <= 1 + 1e-15), split
        assert np.allclose(probs.sum(axis=0), 1.0, atol=1e-13), split
    for cap in D.captures:
        h = sp.lambdify((y, v), _numeric(cap.hazard, system, params), "math")
        assert all(h(yy, vv) >= 0.0 for yy in ys for vv in (-1.0, 1.0))


def check_invariant_along_flow(system: SystemLike, params: Mapping[str, float] | None,
                               component: str, state: tuple[float, float], t_end: float = 5.0,
                               derivation: Derivation | None = None, rtol: float = 1e-8) -> float:
    """Integrate the averaged equation of ``component`` from ``state``; return max rel. J drift.

    ``params`` may be ``None``: the bound system's values, or the description's defaults."""
    system, params = described(system, params)
    D = derivation or Derivation(system)
    law = D.components[component]
    acc = sp.lambdify((y, v), _numeric(law.acceleration, system, params), "math")
    Ep = sp.lambdify((y, v), _numeric(D.E_p_of_state, system, params), "math")
    logG = D.log_G(component, params)
    lo, hi = system.reachable_range(params)
    sol = solve_ivp(lambda _t, s: [s[1], acc(s[0], s[1])], (0.0, t_end), list(state),
                    method="DOP853", rtol=1e-12, atol=1e-13, max_step=t_end / 200)
    assert sol.success, sol.message
    ys, vs = sol.y
    assert np.all((ys >= lo - 1e-9) & (ys <= hi + 1e-9))
    logJ = np.array([0.5 * system.d * math.log(Ep(a, b)) for a, b in zip(ys, vs, strict=True)])
    logJ = logJ + np.asarray(logG(ys), dtype=float)
    drift = float(np.max(np.abs(np.expm1(logJ - logJ[0]))))
    assert drift <= rtol, f"J drifts by {drift:.2e} along the {component} flow"
    return drift


# ---------------------------------------------------------------------- direct simulation
def mean_free_path(table: Any, y_b: float, n: int, t_run: float, rng: np.random.Generator):
    """Mean free path with the bar frozen at ``y_b`` and Santalo's ``pi Area / Perimeter``.

    ``n`` unit-speed particles, uniform in the free table and in direction; returns
    ``(measured, santalo, samples)``. ``table`` is a billiard table or a system (bound or
    described, at its own or default values).
    """
    from .direct.engine import simulate, system_table

    if isinstance(table, (System, BoundSystem)):
        table = system_table(*described(table))

    yb = np.full(n, y_b)
    px, py = table.sample_positions(rng, yb)
    ang = rng.uniform(0, 2 * np.pi, n)
    # frozen bar, unit speed: m only scales E_p
    s = simulate(table, 0.5, 1.0, yb, np.zeros(n), px, py, np.cos(ang), np.sin(ang),
                 np.array([0.0, t_run]), frozen=True)
    hits = sum(s.counters[k] for k in BOUNDARY_EVENTS)
    return n * t_run / hits, math.pi * table.area_fn(y_b) / table.perimeter_fn(y_b), s


def check_direct(system: SystemLike, params: Mapping[str, float] | None = None,
                 masses: tuple[float, ...] = (1e-4, 1e-2), members: int = 4,
                 events: float = 2e5, seed: int = 0) -> int:
    """Energy conserved (relative drift < 1e-10) and the particle inside the table.

    Runs long enough for about ``events`` boundary events in all; returns their number.
    """
    from .direct.engine import run_ensemble, system_table

    system, p = described(system, params)
    table = system_table(system, p)
    E = system.total_energy(p)
    rng = np.random.default_rng(seed)
    total = 0
    for m in masses:
        probe = run_ensemble(table, m, E, 0.5, members, 1.0, 2, rng)
        rate = max(sum(probe.counters[k] for k in BOUNDARY_EVENTS), 1)
        t_max = max(1.0, events / len(masses) / rate)
        s = run_ensemble(table, m, E, float(rng.uniform(0.1, 0.9)), members, t_max, 5, rng)
        total += sum(s.counters[k] for k in BOUNDARY_EVENTS)
        assert s.counters.get("aborted_members", 0) == 0, f"m={m}: members aborted"
        drift = float(np.abs(s.diagnostics["max_energy_drift"]).max())
        assert drift < 1e-10, f"m={m}: relative energy drift {drift:.2e}"
        viol = float(s.diagnostics["max_violation"].max())
        assert viol < 1e-9, f"m={m}: the particle left the table by {viol:.2e}"
        assert np.all(s.E_p >= 0)
    return total


def check_santalo(system: SystemLike, params: Mapping[str, float] | None = None,
                  y_b: float = 0.0, n: int = 20000, t_run: float = 30.0,
                  rel: float = 0.005, seed: int = 5) -> tuple[float, float]:
    """Frozen-bar mean free path equals ``pi Area / Perimeter`` within ``rel`` (planar d=2)."""
    from .direct.engine import system_table

    mfp, santalo, s = mean_free_path(system_table(*described(system, params)), y_b, n, t_run,
                                     np.random.default_rng(seed))
    assert abs(mfp / santalo - 1) <= rel, f"mean free path {mfp:.5g} vs Santalo {santalo:.5g}"
    assert s.diagnostics["max_violation"].max() < 1e-9
    return mfp, santalo


def check_table(system: SystemLike, params: Mapping[str, float] | None = None, *,
                points: int = 5, at: tuple[float, ...] = (), samples: int = 200_000,
                seed: int = 0, dynamics: bool = False) -> list:
    """The table held against the description at ``points`` bar positions of the
    reachable range (and at ``at``): areas against ``V_c/2 pi``, a leaky component's
    trapped fraction against ``V_ell/V``, perimeter, Santalo and the spring, and with
    ``dynamics`` a short direct run's energy drift and containment
    (:func:`slowfast.direct.held.table_checks`). Returns the rows (a row that cannot be
    measured is refused, its reason in ``Row.refused``); raises AssertionError naming
    every failing row."""
    from .direct.held import format_rows, table_checks

    system, p = described(system, params)
    rows = table_checks(system, p, points=points, at=at, samples=samples, seed=seed,
                        dynamics=dynamics)
    bad = [r for r in rows if r.failed]
    assert not bad, (f"{system.name}: the table and the description disagree in "
                     f"{', '.join(sorted({r.check for r in bad}))}\n" + format_rows(bad))
    return rows


def check_system(system: SystemLike, params: Mapping[str, float] | None = None, *,
                 states_per_component: int = 2, direct: bool = True, table: bool = True,
                 seed: int = 0) -> None:
    """Everything a plugin gets for free, for one parameter set: the laws' identities, ``J``
    conserved along every averaged flow and, where the system has a table, the table held
    against the description (``table``, :func:`check_table`, no compile) and the direct
    simulation's energy conservation, containment and (for d = 2) Santalo's mean free path.
    """
    system, p = described(system, params)
    if table and system.table is not None:
        check_table(system, p, seed=seed)
    D = Derivation(system)
    for name in D.components:
        res = force_from_invariant_residual(D, name)
        assert res == 0, f"{name}: F + dE_p/dy = {res}, not 0"
    check_identities(system, p, D)
    lo, hi = system.reachable_range(p)
    E = system.total_energy(p)
    U = sp.lambdify(y, _numeric(system.potential, system, p), "math")
    rng = np.random.default_rng(seed)
    for name in D.forcing_components:
        for _ in range(states_per_component):
            yy = lo + (hi - lo) * rng.uniform(0.1, 0.9)
            vv = math.sqrt(2 * max(E - U(yy), 0.0)) * rng.uniform(-0.9, 0.9)
            check_invariant_along_flow(system, p, name, (yy, vv), t_end=3.0, derivation=D)
    if direct and system.table is not None:
        check_direct(system, p, seed=seed)
        if system.d == 2:
            check_santalo(system, p, y_b=0.5 * (lo + hi))


# ---------------------------------------------------------------------- the command line
def run_cli(capsys, *argv: str) -> tuple[int, str, str]:
    """``(exit status, stdout, stderr)`` of ``slowfast ARGV...`` run in this process
    (``capsys`` is pytest's fixture)."""
    from .cli import main

    code = main(list(argv))
    out = capsys.readouterr()
    return code, out.out, out.err


def one_line(err: str) -> bool:
    """Is ``err`` what a user mistake must give: one line and no traceback?"""
    return "Traceback" not in err and len(err.strip().splitlines()) == 1
