"""The only place where sympy expressions become numeric code.

Every function generated here takes plain float arguments in the order given by
``args`` (recorded in its docstring), has all parameters substituted as
numbers, and is compiled with numba so that compiled kernels can call it.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence

import numba
import sympy as sp


def substitute(expr: sp.Expr, params: Mapping[str, float]) -> sp.Expr:
    """Replace parameter symbols by their numeric values (``params`` maps names)."""
    subs = {s: params[s.name] for s in expr.free_symbols if s.name in params}
    return sp.sympify(expr).subs(subs)


def lambdify(
    expr: sp.Expr,
    args: Sequence[sp.Symbol],
    params: Mapping[str, float] | None = None,
) -> Callable[..., float]:
    """A plain-Python float function of ``args`` (math module, common subexpressions shared)."""
    e = substitute(sp.sympify(expr), params or {})
    free = {s.name for s in e.free_symbols} - {a.name for a in args}
    if free:
        raise ValueError(
            f"expression {e} still depends on {sorted(free)} after substituting parameters"
        )
    fn = sp.lambdify(tuple(args), e, modules="math", cse=True)
    fn.__doc__ = f"{', '.join(a.name for a in args)} -> {sp.sstr(e)}"
    return fn


def njit(
    expr: sp.Expr,
    args: Sequence[sp.Symbol],
    params: Mapping[str, float] | None = None,
) -> numba.core.registry.CPUDispatcher:
    """``lambdify`` compiled with numba, callable from other jitted code."""
    fn = lambdify(expr, args, params)
    doc = fn.__doc__
    out = numba.njit(cache=False, fastmath=False)(fn)
    out.__doc__ = doc
    return out


def njit_tuple(
    exprs: Sequence[sp.Expr],
    args: Sequence[sp.Symbol],
    params: Mapping[str, float] | None = None,
) -> numba.core.registry.CPUDispatcher:
    """One jitted function returning the tuple of ``exprs``, common subexpressions shared.

    Why: expressions evaluated at the same point (the force and the capture density
    share the denominator ``V - V_ell(w(y))`` and ``w(y)``) then cost one evaluation.
    """
    es = [substitute(sp.sympify(e), params or {}) for e in exprs]
    names = {a.name for a in args}
    for e in es:
        free = {s.name for s in e.free_symbols} - names
        if free:
            raise ValueError(
                f"expression {e} still depends on {sorted(free)} after substituting parameters"
            )
    fn = sp.lambdify(tuple(args), tuple(es), modules="math", cse=True)
    doc = f"{', '.join(a.name for a in args)} -> ({', '.join(sp.sstr(e) for e in es)})"
    out = numba.njit(cache=False, fastmath=False)(fn)
    out.__doc__ = doc
    return out


__all__ = ["lambdify", "njit", "njit_tuple", "substitute"]
