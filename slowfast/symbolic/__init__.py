"""Derivations from a description (sympy) and their numeric, numba-callable forms."""

from .derive import CaptureLaw, ComponentLaw, Derivation, ReleaseLaw, SplitLaw
from .numeric import NumericLaws, compile_laws

__all__ = [
    "CaptureLaw", "ComponentLaw", "Derivation", "NumericLaws", "ReleaseLaw", "SplitLaw",
    "compile_laws",
]
