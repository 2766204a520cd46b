"""Growth rates in closed form for a prescribed motion, derived from the description.

The formulas are in docs/explanation/driven.md ("The theory, where it has a closed form").
**Scheduled switches** (the ROB): per stage, ``ln E_p`` gains
``g_c = (2/d) ln(V_c(y_in) / V_c(y_out))`` with probability ``p_c(y_in)``; with the cycle
start ``s`` uniform over the motion's period ``P_m``,

* ``log_energy_rate  = (1/P_s) < sum_i E[g | s] >_s``                  (slope of ``<ln E_p>``)
* ``variance_rate    = (1/P_s) < sum_i Var[g | s] >_s``                (slope of ``Var ln E_p``)
* ``mean_energy_rate = (1/P_s) < sum_i ln E[exp(g) | s] >_s``          (slope of ``ln <E_p>``)

each an integral over one motion period (:func:`scipy.integrate.quad`). ``s`` is uniform
because the model's default schedule phase is uniform in ``[0, P_s)``; a synchronised
schedule needs ``P_s/P_m`` irrational (the ROB's is).

Small amplitude: with ``y = ybar + s u(t)``, sympy expands each stage's ``E[g]``,
``Var[g]`` and ``ln E[exp g]`` to second order in ``s``; the phase averages of the
quadratic terms are the autocorrelation ``C(tau) = <u(t) u(t + tau)>`` at lags ``0`` and
``L_i``. ROB: ``lambda ~ A**2 (1 - cos Delta) / T_p``.

**No switches, every component ergodic** (the stadium): all three rates are 0.
**Leaky captures and releases** (the mushroom): no closed form; :func:`theory` says so.
"""

from __future__ import annotations

import math
import warnings
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np
import sympy as sp
from scipy import integrate

from ..arguments import arg
from ..errors import ParameterError
from ..spec import LeakyCapture, ReturnRelease, System
from ..spec.symbols import y as y_symbol
from ..symbolic import codegen
from ..symbolic.derive import Derivation
from .motion import PrescribedMotion
from .results import RATES, DriveTheory

QUAD = {"limit": 400, "epsabs": 1e-15, "epsrel": 1e-12}


class NoClosedFormError(ParameterError):
    """The system's switches have no closed-form growth rate (leaky captures)."""


@dataclass(frozen=True)
class StageGain:
    """Symbolic per-stage laws in ``y_in``, ``y_out`` (parameters substituted)."""

    index: int
    start: float  # S_i
    length: float  # L_i
    components: tuple[str, ...]
    mean: sp.Expr  # E[g]
    second: sp.Expr  # E[g**2]
    mgf: sp.Expr  # E[exp(g)]


Y_IN, Y_OUT = sp.symbols("y_in y_out", real=True)


def stage_gains(system: System, params: Mapping[str, float],
                derivation: Derivation | None = None) -> list[StageGain]:
    """The per-stage gain laws of a scheduled system, from its split laws and volumes."""
    D = derivation or Derivation(system)
    sched = system.schedule
    if sched is None:
        raise ParameterError(f"{system.name} has no schedule")
    d = sp.Integer(system.d)
    P_s = float(codegen.substitute(sched.period, params))
    out, start = [], 0.0
    for i, (stage, law) in enumerate(zip(sched.stages, D.splits, strict=True)):
        f = float(codegen.substitute(stage.fraction, params))
        mean = second = mgf = sp.Integer(0)
        for c, p in zip(law.components, law.probabilities, strict=True):
            V = codegen.substitute(D.components[c].volume, params)
            ratio = V.subs(y_symbol, Y_IN) / V.subs(y_symbol, Y_OUT)
            g = 2 / d * sp.log(ratio)
            pc = codegen.substitute(p, params).subs(y_symbol, Y_IN)
            mean += pc * g
            second += pc * g**2
            mgf += pc * ratio ** (2 / d)
        out.append(StageGain(i, start * P_s, f * P_s, law.components, mean, second, mgf))
        start += f
    return out


def _phase_average(f, P: float) -> tuple[float, float]:
    """The mean of ``f`` over ``[0, P]`` and its error by ``scipy.integrate.quad``, whose
    round-off warning is kept as the error estimate."""
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", integrate.IntegrationWarning)
        val, err = integrate.quad(f, 0.0, P, **QUAD)
    return val / P, err / P


def theory(system: System, motion: PrescribedMotion, params: Mapping[str, float] | None = None,
           derivation: Derivation | None = None) -> DriveTheory:
    """The growth rates of ``system`` driven by ``motion`` (see the module docstring).

    Raises :class:`NoClosedFormError` for leaky systems and a one-line
    :class:`~slowfast.errors.ParameterError` for a motion that leaves the range or
    that is not periodic when a schedule needs a period.
    """
    p = system.resolve(params)
    lo, hi = system.reachable_range(p)
    if any(isinstance(r, (LeakyCapture, ReturnRelease)) for r in system.rules):
        raise NoClosedFormError(
            f"{system.name}: no closed-form growth rate: its switches are leaky captures "
            "(a hazard along the path) and releases where the control returns, not a "
            f"schedule; use the model ({arg('method')} model)")
    # a long-time rate: the motion must repeat (and is then checked over one period)
    P_m = motion.need_period("the theory (a phase average over the motion's period)")
    motion.check(lo, hi, system.name)
    attrs: dict[str, object] = {"system": system.name, **motion.as_dict(),
                                **{f"param_{k}": float(v) for k, v in p.items()}}
    sched = system.schedule
    if sched is None:
        notes = ["every component is ergodic and nothing switches: J is conserved and "
                 "E_p(t) = (J/V(y(t)))^(2/d) stays bounded, so every rate is 0 in the "
                 "adiabatic limit"]
        return DriveTheory(0.0, 0.0, 0.0, attrs, {"order": 2, **dict.fromkeys(RATES, 0.0)}, 0.0,
                           notes)
    gains = stage_gains(system, p, derivation)
    P_s = float(codegen.substitute(sched.period, p))
    fns = [(*(sp.lambdify((Y_IN, Y_OUT), e, "math") for e in (g.mean, g.second, g.mgf)), g)
           for g in gains]
    y = motion.y

    def pair(s: float, g: StageGain) -> tuple[float, float]:
        return float(y(s + g.start)), float(y(s + g.start + g.length))

    def lam(s: float) -> float:
        return sum(fm(*pair(s, g)) for fm, _, _, g in fns)

    def var(s: float) -> float:
        tot = 0.0
        for fm, f2, _, g in fns:
            a, b = pair(s, g)
            m = fm(a, b)
            tot += f2(a, b) - m * m
        return tot

    def mgf(s: float) -> float:
        return sum(math.log(fe(*pair(s, g))) for _, _, fe, g in fns)

    (l_avg, l_err), (v_avg, v_err), (m_avg, m_err) = (
        _phase_average(f, P_m) for f in (lam, var, mgf))
    small = small_amplitude(gains, motion, P_s)
    notes = [f"phase average over the motion's period {P_m:.6g} of the per-cycle gain (schedule "
             f"period {P_s:.6g}, {len(gains)} stages): holds for a schedule phase uniform over "
             "its period (the model's default), and for a synchronised one when the periods "
             "are incommensurate"]
    attrs.update(schedule_period=P_s, motion_period=P_m)
    return DriveTheory(l_avg / P_s, m_avg / P_s, v_avg / P_s, attrs, small,
                       max(l_err, v_err, m_err) / P_s, notes)


def autocorrelation(motion: PrescribedMotion, mean: float, lag: float) -> float:
    """``C(lag) = <u(t) u(t + lag)>`` over one period, ``u = y - mean``."""
    P = motion.need_period("the autocorrelation")
    y = motion.y
    return _phase_average(lambda s: (float(y(s)) - mean) * (float(y(s + lag)) - mean), P)[0]


def small_amplitude(gains: list[StageGain], motion: PrescribedMotion, P_s: float
                    ) -> dict[str, object]:
    """Second-order expansion in ``s`` of the three rates (``y = ybar + s u(t)``)."""
    ybar = motion.mean()
    eps, a, b = sp.symbols("s a b", real=True)
    C = sp.Function("C")
    sub = {Y_IN: ybar + eps * a, Y_OUT: ybar + eps * b}
    total = {k: sp.Integer(0) for k in ("log_energy_rate", "variance_rate", "mean_energy_rate")}
    c0 = autocorrelation(motion, ybar, 0.0)
    values = {C(0): c0}
    for g in gains:
        lagsym = sp.Symbol(f"L_{g.index}", positive=True)
        values[C(lagsym)] = autocorrelation(motion, ybar, g.length)
        values[lagsym] = g.length
        for key, e in (("log_energy_rate", g.mean), ("variance_rate", g.second - g.mean**2),
                       ("mean_energy_rate", sp.log(g.mgf))):
            e = e.subs(sub)
            q = sp.diff(e, eps, 2).subs(eps, 0) / 2  # coefficient of s**2, a quadratic form
            q = sp.expand(sp.nsimplify(sp.simplify(q), rational=False))
            poly = sp.Poly(q, a, b)
            avg = (poly.coeff_monomial(a**2) * C(0) + poly.coeff_monomial(b**2) * C(0)
                   + poly.coeff_monomial(a * b) * C(lagsym))
            total[key] += avg / P_s
    out: dict[str, object] = {"order": 2, "about": ybar, "C0": c0,
                              "note": "rate(s) ~ coefficient * s**2 for y = about + s*(y(t) - "
                                      "about); C(tau) = <u(t) u(t+tau)>, L_i the stage lengths"}
    for key, expr in total.items():
        out[key] = float(expr.subs(values))
        out[f"{key}_formula"] = sp.sstr(sp.N(expr, 8))
    return out


def rate_curve(system: System, motion: PrescribedMotion, scales: np.ndarray,
               params: Mapping[str, float] | None = None) -> dict[str, np.ndarray]:
    """The three rates for the motion's deviation from its mean scaled by each of ``scales``."""
    ybar = motion.mean()
    D = Derivation(system)
    ths = [theory(system, motion.scaled(float(s), ybar), params, D) for s in scales]
    return {k: np.array([getattr(th, k) for th in ths]) for k in RATES}


__all__ = ["NoClosedFormError", "autocorrelation", "rate_curve", "small_amplitude", "stage_gains",
           "theory"]
