"""The only place where sympy expressions become numeric code.

Every function generated here takes plain float arguments in the order given by
``args`` (recorded in its docstring) and has all parameters substituted as
numbers. Jitted ones are emitted as Python *source* (:func:`function_source`,
sympy's own printer with common subexpressions shared) and compiled from a
generated module in the compile cache (:mod:`slowfast.cache.modules`), so the
same expression at the same parameter values compiles once per machine.
"""

from __future__ import annotations

import inspect
import re
from collections.abc import Callable, Mapping, Sequence

import sympy as sp

#: the header every generated module of jitted expressions starts with
MODULE_HEADER = ("from math import *  # noqa: F403 - sympy's math printer uses bare names\n"
                 "from slowfast.cache import jit\n")


def substitute(expr: sp.Expr, params: Mapping[str, float]) -> sp.Expr:
    """Replace parameter symbols by their numeric values (``params`` maps names)."""
    subs = {s: params[s.name] for s in expr.free_symbols if s.name in params}
    return sp.sympify(expr).subs(subs)


def lambdify(expr: sp.Expr, args: Sequence[sp.Symbol],
             params: Mapping[str, float] | None = None) -> Callable[..., float]:
    """A plain-Python float function of ``args`` (math module, common subexpressions shared)."""
    e = _substituted([expr], args, params)[0]
    fn = sp.lambdify(tuple(args), e, modules="math", cse=True)
    fn.__doc__ = f"{', '.join(a.name for a in args)} -> {sp.sstr(e)}"
    return fn


def _substituted(exprs: Sequence[sp.Expr], args: Sequence[sp.Symbol],
                 params: Mapping[str, float] | None) -> list[sp.Expr]:
    es = [substitute(sp.sympify(e), params or {}) for e in exprs]
    names = {a.name for a in args}
    for e in es:
        free = {s.name for s in e.free_symbols} - names
        if free:
            raise ValueError(
                f"expression {e} still depends on {sorted(free)} after substituting parameters")
    return es


def function_source(name: str, exprs: sp.Expr | Sequence[sp.Expr], args: Sequence[sp.Symbol],
                    params: Mapping[str, float] | None = None) -> str:
    """Source of ``@jit def name(*args)`` returning ``exprs`` (a tuple if a sequence).

    For a module that starts with :data:`MODULE_HEADER`. Common subexpressions are
    shared (the force and the capture density share ``V - V_ell(w(y))``); a
    comment records the arguments and the expressions.
    """
    single = not isinstance(exprs, (list, tuple))
    es = _substituted([exprs] if single else list(exprs), args, params)
    fn = sp.lambdify(tuple(args), es[0] if single else tuple(es), modules="math", cse=True)
    src = inspect.getsource(fn)
    src = re.sub(r"^def _lambdifygenerated\(", f"def {name}(", src, count=1)
    what = sp.sstr(es[0]) if single else "(" + ", ".join(sp.sstr(e) for e in es) + ")"
    note = " ".join(f"{', '.join(a.name for a in args)} -> {what}".split())
    return f"# {note}\n@jit\n{src}"


def _compiled(name: str, source: str) -> Callable:
    from ..cache import generated_module

    return getattr(generated_module("expr", MODULE_HEADER + source), name)


def njit(expr: sp.Expr, args: Sequence[sp.Symbol], params: Mapping[str, float] | None = None
         ) -> Callable:
    """``expr`` as a cached jitted function, callable from other jitted code."""
    return _compiled("f", function_source("f", expr, args, params))


def njit_tuple(exprs: Sequence[sp.Expr], args: Sequence[sp.Symbol],
               params: Mapping[str, float] | None = None) -> Callable:
    """One jitted function returning the tuple of ``exprs``, common subexpressions shared.

    Why: expressions evaluated at the same point (the force and the capture density
    share the denominator ``V - V_ell(w(y))`` and ``w(y)``) then cost one evaluation.
    """
    return _compiled("f", function_source("f", list(exprs), args, params))


__all__ = ["MODULE_HEADER", "function_source", "lambdify", "njit", "njit_tuple", "substitute"]
