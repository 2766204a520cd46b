"""A derivation as plain data: strings of sympy expressions and numbers.

Expression strings use :func:`sympy.sstr`, so ``sympy.sympify`` reads them back
with the symbols ``y``, ``v``, ``E_p``, ``J`` and the parameter names. A leaky
component whose ``G`` has no closed form shows it as ``G_<name>(y)`` and says so.
"""

from __future__ import annotations

from collections.abc import Mapping
from typing import Any

import sympy as sp

from ..spec import System
from .derive import Derivation


def derivation_report(system: System, params: Mapping[str, float] | None = None,
                      latex: bool = False, derivation: Derivation | None = None
                      ) -> dict[str, Any]:
    """The derivation of ``system`` at ``params`` as data; ``derivation`` reuses one
    already made (both the text and the LaTeX form of one derivation).

    Without ``derivation`` the report is kept in the compile cache
    (:func:`slowfast.cache.memo`): sympy's simplifications and the quadrature of
    ``log G`` run once per description and parameter values.
    """
    from ..cache import memo

    p = system.resolve(params)
    # a derivation is a function of the description alone, so the key need not name it
    return memo("derivation-report", (system, p, latex),
                lambda: _report(system, p, latex, derivation or Derivation(system)))


def _report(system: System, p: Mapping[str, float], latex: bool, D: Derivation
            ) -> dict[str, Any]:
    text = sp.latex if latex else sp.sstr
    comps: dict[str, Any] = {}
    for name, law in D.components.items():
        entry = {"kind": law.kind, "J": text(law.J), "force": text(law.force),
                 "U_eff": text(law.U_eff), "acceleration": text(law.acceleration),
                 "G": text(law.G), "G_closed": law.G_closed}
        if not law.G_closed:
            tab = D.logG_table(name, p)
            entry["G_numeric"] = (
                f"no closed form: log G tabulated by Gauss-Legendre panels on {len(tab.nodes)} "
                f"nodes, measured max relative error of G {tab.max_rel_error:.1e}")
        if name in D.forcing_components:
            entry["y_f"], entry["J_f"] = D.equilibrium(name, p)
        comps[name] = entry
    rules: list[dict[str, Any]] = []
    sched = system.schedule
    for s in D.splits:
        rules.append({"type": "scheduled_split", "period": text(sched.period), "stage": s.stage,
                      "fraction": text(sched.stages[s.stage].fraction),
                      "probabilities": {c: text(pr) for c, pr in zip(
                          s.components, s.probabilities, strict=True)}})
    for c in D.captures:
        rules.append({"type": "leaky_capture", "source": c.source, "target": c.target,
                      "hazard": text(c.hazard)})
    for r in D.releases:
        rules.append({"type": "return_release", "source": r.source, "target": r.target,
                      "control": text(r.control), "label_density": text(r.label_density)})
    principal = D.forcing_components[0] if D.forcing_components else None
    return {"system": system.name, "d": system.d, "parameters": p,
            "potential": text(system.potential), "components": comps,
            "y_f": comps[principal]["y_f"] if principal else None,
            "J_f": comps[principal]["J_f"] if principal else None,
            "y_f_component": principal, "rules": rules}
