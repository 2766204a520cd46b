"""Ergodic components of the frozen fast system.

Each component is described by phase volumes on the level ``E_p = 1`` as sympy
expressions in ``y`` (and the system's parameters):

* :class:`Ergodic` -- one ergodic component of volume ``V_c(y)``; the adiabatic law
  ``J = E_p**(d/2) V_c(y)`` holds while the fast motion stays in it.
* :class:`Leaky` -- a chaotic zone of total volume ``V(y)`` that exchanges the
  volume ``V_ell`` with a :class:`Trapped` component. ``V_ell`` is written as a
  function of the control parameter ``w`` (symbol :data:`slowfast.spec.symbols.w`),
  and ``control`` gives ``w(y)``; trapped orbits are labelled by the ``w`` at which
  they leave. The leaky law ``(d/2) dE_p/E_p = -dV/V_c`` with ``V_c = V - V_ell``
  applies (the paper states it for ``d = 2``; other ``d`` are an extension, see
  docs/explanation/theory.md).
* :class:`Trapped` -- an integrable component that exerts no force: the slow and
  fast energies are conserved separately while the fast motion is in it.
"""

from __future__ import annotations

from dataclasses import dataclass

import sympy as sp

from ..errors import DescriptionError
from .symbols import w as w_symbol
from .symbols import y as y_symbol


def _expr(value: object, where: str) -> sp.Expr:
    try:
        return sp.sympify(value)
    except (sp.SympifyError, TypeError) as exc:
        raise DescriptionError(f"{where}: {value!r} is not a sympy expression") from exc


def _check_name(name: str) -> None:
    if not isinstance(name, str) or not name.isidentifier():
        raise DescriptionError(f"component name {name!r} must be an identifier")


@dataclass(frozen=True)
class Ergodic:
    """An ergodic component with phase volume ``volume = V_c(y)``."""

    name: str
    volume: sp.Expr
    doc: str = ""

    def __post_init__(self) -> None:
        _check_name(self.name)
        object.__setattr__(self, "volume", _expr(self.volume, f"{self.name}.volume"))
        if w_symbol in self.volume.free_symbols:
            raise DescriptionError(f"{self.name}.volume may depend on y, not on w")


@dataclass(frozen=True)
class Leaky:
    """A chaotic zone of volume ``volume = V(y)`` that trades ``lost_volume = V_ell(w)``.

    ``control = w(y)`` may be piecewise (sympy ``Piecewise``/``Min``/``Max``).
    """

    name: str
    volume: sp.Expr
    lost_volume: sp.Expr
    control: sp.Expr
    doc: str = ""

    def __post_init__(self) -> None:
        _check_name(self.name)
        for attr in ("volume", "lost_volume", "control"):
            object.__setattr__(self, attr, _expr(getattr(self, attr), f"{self.name}.{attr}"))
        if y_symbol in self.lost_volume.free_symbols:
            raise DescriptionError(
                f"{self.name}.lost_volume must be written in the control symbol w, not in y")
        if w_symbol in self.volume.free_symbols or w_symbol in self.control.free_symbols:
            raise DescriptionError(f"{self.name}.volume and .control are functions of y, not w")

    @property
    def lost_volume_of_y(self) -> sp.Expr:
        """``V_ell(w(y))``."""
        return self.lost_volume.subs(w_symbol, self.control)

    @property
    def chaotic_volume(self) -> sp.Expr:
        """``V_c(y) = V(y) - V_ell(w(y))``."""
        return self.volume - self.lost_volume_of_y


@dataclass(frozen=True)
class Trapped:
    """An integrable component: no force; ``E_b`` and ``E_p`` conserved separately."""

    name: str
    doc: str = ""

    def __post_init__(self) -> None:
        _check_name(self.name)


Component = Ergodic | Leaky | Trapped
