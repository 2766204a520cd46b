"""``slowfast.derive``: the averaged laws of a bound system, printable and notebook-ready."""

from __future__ import annotations

import copy
from typing import TYPE_CHECKING, Any

from .systems import BoundSystem, as_bound

if TYPE_CHECKING:
    from ..symbolic.derive import Derivation

#: Rule fields that hold expressions (the rest are names and numbers).
_EXPRESSIONS = frozenset({"period", "fraction", "hazard", "control", "label_density"})
_LAW_KEYS = ("J", "force", "U_eff", "acceleration")


class Derived:
    """What sympy derives from a description (:mod:`slowfast.symbolic.derive`), for one
    set of parameter values: per component ``J``, force, ``U_eff``, acceleration,
    ``y_f``/``J_f``; the switching rules. ``print()`` gives the text of ``slowfast
    derive``, a notebook shows it typeset, :meth:`to_dict` is the ``--json`` object.
    """

    def __init__(self, system: BoundSystem, derivation: Derivation, report: dict[str, Any]):
        self.system = system
        self._derivation = derivation
        self._report = report
        self._latex: dict[str, Any] | None = None

    @property
    def components(self) -> dict[str, dict[str, Any]]:
        """Per component: its laws as strings ``sympy.sympify`` reads back, and numbers."""
        return self._report["components"]

    @property
    def y_f(self) -> float | None:
        """Pressure equilibrium of the first component that exerts a force."""
        return self._report["y_f"]

    @property
    def J_f(self) -> float | None:
        return self._report["J_f"]

    @property
    def laws(self) -> Derivation:
        """The :class:`~slowfast.symbolic.derive.Derivation` itself: sympy expressions."""
        return self._derivation

    def to_dict(self, latex: bool = False) -> dict[str, Any]:
        """The derivation as JSON-ready data; ``latex=True`` writes expressions as LaTeX."""
        if not latex:
            return copy.deepcopy(self._report)
        if self._latex is None:
            from ..symbolic.report import derivation_report

            self._latex = derivation_report(self.system.spec, self.system.params, latex=True,
                                            derivation=self._derivation)
        return copy.deepcopy(self._latex)

    def to_text(self, latex: bool = False) -> str:
        """What ``slowfast derive [--latex]`` prints."""
        rep = self.to_dict(latex)
        lines = [str(self.system.spec), f"parameters: {rep['parameters']}",
                 f"U(y) = {rep['potential']}"]
        for name, c in rep["components"].items():
            lines += ["", f"[{name}] ({c['kind']})"]
            lines += [f"  {key:13s}= {c[key]}" for key in _LAW_KEYS]
            if "G_numeric" in c:
                lines.append(f"  G({name})     : {c['G_numeric']}")
            if "y_f" in c:
                lines.append(f"  y_f = {c['y_f']:.6f}, J_f = {c['J_f']:.6f}")
        for r in rep["rules"]:
            lines += ["", f"rule {r['type']}"]
            for key, val in r.items():  # its type is in the heading
                if isinstance(val, dict):  # split probabilities, one line per component
                    lines += [f"  {'P(' + c + ')':13s}= {p}" for c, p in val.items()]
                elif key != "type":
                    lines.append(f"  {key:13s}= {val}")
        return "\n".join(lines)

    def __str__(self) -> str:
        return self.to_text()

    def __repr__(self) -> str:
        return f"<Derived {self.system!r}: components {', '.join(self.components)}>"

    def _repr_markdown_(self) -> str:  # Jupyter typesets $...$
        rep = self.to_dict(latex=True)
        out = [f"**{self.system.name}** (d = {self.system.d}): {self.system.spec.summary}",
               "", f"$U(y) = {rep['potential']}$", ""]
        for name, c in rep["components"].items():
            out.append(f"- **{name}** ({c['kind']}): " + ", ".join(
                f"${k} = {c[k]}$" for k in ("J", "force", "U_eff") if k in c)
                + (f"; $y_f = {c['y_f']:.6g}$, $J_f = {c['J_f']:.6g}$" if "y_f" in c else ""))
        for r in rep["rules"]:
            body = []
            for key, val in r.items():
                if isinstance(val, dict):
                    body += [f"$P_{{{c}}} = {p}$" for c, p in val.items()]
                elif key in _EXPRESSIONS:
                    body.append(f"{key} ${val}$")
                elif key != "type":
                    body.append(f"{key} {val}")
            out.append(f"- rule *{r['type']}*: " + ", ".join(body))
        return "\n".join(out)


def derive(system: BoundSystem | str) -> Derived:
    """The averaged laws of ``system`` (a :func:`slowfast.system`, a ``System`` or a name).

    Works on any description, installed or not; the mushroom takes a few seconds
    (its ``G`` is tabulated by quadrature).
    """
    from ..symbolic.derive import Derivation
    from ..symbolic.report import derivation_report

    bound = as_bound(system)
    laws = Derivation(bound.spec)
    return Derived(bound, laws, derivation_report(bound.spec, bound.params, derivation=laws))
