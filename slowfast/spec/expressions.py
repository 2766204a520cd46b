"""Expressions typed by a user, parsed and never evaluated.

A motion ``y(t)`` (``--motion``, ``slowfast.drive_runs(motion=...)``, a plugin's
:class:`~slowfast.spec.experiments.Drive`) is text that may come from someone else:
a sweep spec handed to dask workers, a shared script. ``sympy.sympify`` runs such text
through Python's ``eval``, so text like ``__import__('os').system(...)`` would run.
:func:`parse_expression` instead reads the text with :func:`ast.parse` and builds the
sympy expression node by node from a short whitelist:

- numbers (integers and decimals; not complex, not strings), the constants ``pi`` and
  ``E`` (Euler's number, as sympy reads it), and names: the ones the caller binds
  (``t``), else plain symbols that the caller gives values to or refuses;
- ``+ - * /``, unary ``-``/``+``, and ``**`` whose exponent is a number of magnitude at
  most :data:`MAX_EXPONENT` (a symbolic exponent could be given a huge integer later);
  a power of two exact numbers must stay below :data:`MAX_BITS` bits, so ``9**9**9``
  is refused before anything is computed, and every number must fit a double;
- calls of the functions in :data:`FUNCTIONS` with their number of arguments.

Everything else (attribute access, subscripts, strings, ``lambda``, comparisons,
``and``/``or``, keyword arguments, names starting with ``_``, ...) raises a one-line
:class:`~slowfast.errors.ParameterError` naming the argument and what is not allowed.
The text is also bounded in length (:data:`MAX_LENGTH`) and nesting
(:data:`MAX_DEPTH`), so the parser itself cannot be made to run long.
"""

from __future__ import annotations

import ast
import math
import operator
import sys
from collections.abc import Callable, Mapping

import sympy as sp

from ..errors import ParameterError

#: Longest accepted text (characters).
MAX_LENGTH = 2000
#: Deepest accepted nesting of operations and calls.
MAX_DEPTH = 200
#: Largest accepted ``|b|`` in ``a**b``.
MAX_EXPONENT = 100
#: Largest exact power of numbers (bits of its numerator or denominator): 2**4096.
MAX_BITS = 4096
#: Largest exact number (bits of its numerator or denominator): a double reaches 2**1024.
MAX_NUMBER_BITS = 1023

#: name -> (sympy function, accepted numbers of arguments)
FUNCTIONS: dict[str, tuple[Callable[..., sp.Expr], tuple[int, ...]]] = {
    "sin": (sp.sin, (1,)), "cos": (sp.cos, (1,)), "tan": (sp.tan, (1,)),
    "asin": (sp.asin, (1,)), "acos": (sp.acos, (1,)), "atan": (sp.atan, (1,)),
    "atan2": (sp.atan2, (2,)),
    "sinh": (sp.sinh, (1,)), "cosh": (sp.cosh, (1,)), "tanh": (sp.tanh, (1,)),
    "asinh": (sp.asinh, (1,)), "acosh": (sp.acosh, (1,)), "atanh": (sp.atanh, (1,)),
    "exp": (sp.exp, (1,)), "log": (sp.log, (1,)), "sqrt": (sp.sqrt, (1,)),
    "cbrt": (sp.cbrt, (1,)), "Abs": (sp.Abs, (1,)), "abs": (sp.Abs, (1,)),
    "sign": (sp.sign, (1,)), "Min": (sp.Min, (2, 3, 4)), "Max": (sp.Max, (2, 3, 4)),
}
#: Names that are numbers.
CONSTANTS: dict[str, sp.Expr] = {"pi": sp.pi, "E": sp.E}

_APPLY = {ast.Add: operator.add, ast.Sub: operator.sub, ast.Mult: operator.mul,
          ast.Div: operator.truediv}
_REFUSED = {
    ast.Attribute: "attribute access ('.')", ast.Subscript: "subscripts ('[...]')",
    ast.Lambda: "lambda", ast.BoolOp: "'and'/'or'", ast.Compare: "comparisons",
    ast.IfExp: "'if ... else'", ast.JoinedStr: "strings", ast.FormattedValue: "strings",
    ast.Tuple: "tuples", ast.List: "lists", ast.Dict: "dicts", ast.Set: "sets",
    ast.ListComp: "comprehensions", ast.SetComp: "comprehensions",
    ast.DictComp: "comprehensions", ast.GeneratorExp: "comprehensions",
    ast.NamedExpr: "':='", ast.Starred: "'*' unpacking", ast.Slice: "slices",
    ast.Await: "await", ast.Yield: "yield", ast.YieldFrom: "yield",
}
_OPERATORS = {ast.FloorDiv: "//", ast.Mod: "%", ast.MatMult: "@", ast.LShift: "<<",
              ast.RShift: ">>", ast.BitOr: "|", ast.BitXor: "^", ast.BitAnd: "&",
              ast.Not: "'not'", ast.Invert: "~"}


def allowed_text() -> str:
    """What an expression may contain, for messages and help texts."""
    return ("numbers, names, + - * / **, and the functions "
            + ", ".join(dict.fromkeys(FUNCTIONS)))


class _RefusedError(Exception):
    """A part of the text that is not allowed (internal: becomes a ParameterError)."""


def parse_expression(text: str, *, what: str, symbols: Mapping[str, sp.Symbol] | None = None,
                     kind: str = "an expression") -> sp.Expr:
    """The sympy expression that ``text`` writes, built from the whitelist above.

    ``what`` names the argument in messages (``--motion`` under the command);
    ``symbols`` binds names to given symbols (``{"t": t}``); any other name that is not a
    constant or a function becomes ``sympy.Symbol(name)``, for the caller to give a
    value or refuse. ``kind`` says what was expected (``"an expression in t"``).
    """
    shown = _shown(text)
    if not isinstance(text, str) or not text.strip():
        raise ParameterError(f"{what} = {shown} must be {kind}")
    if len(text) > MAX_LENGTH:
        raise ParameterError(f"{what}: the expression is {len(text)} characters long, more "
                             f"than {MAX_LENGTH}")
    try:
        tree = ast.parse(text.strip(), mode="eval")
    except (SyntaxError, ValueError, RecursionError, MemoryError):
        raise ParameterError(f"{what} = {shown} is not {kind} (it does not parse)") from None
    builder = _Builder(text.strip(), dict(symbols or {}))
    try:
        expr = builder.build(tree.body, 0)
    except _RefusedError as exc:
        raise ParameterError(f"{what} = {shown}: not allowed: {exc} (an expression may use "
                             f"{allowed_text()})") from None
    except _UnknownFunctionError as exc:
        raise ParameterError(f"{what} = {shown} uses unknown function(s) {exc}; allowed: "
                             f"{', '.join(dict.fromkeys(FUNCTIONS))}") from None
    except RecursionError:
        raise ParameterError(f"{what} = {shown} is nested too deeply") from None
    except (TypeError, ValueError, ArithmeticError) as exc:  # sympy refusing an operation
        raise ParameterError(f"{what} = {shown} is not {kind} ({type(exc).__name__})") from None
    if not isinstance(expr, sp.Expr):
        raise ParameterError(f"{what} = {shown} is not {kind}")
    return expr


class _UnknownFunctionError(Exception):
    """A call of a function outside the whitelist (its message is the name)."""


def _cut(text: str) -> str:
    return text if len(text) <= 40 else text[:37] + "..."


def _shown(text: object) -> str:
    s = repr(text)
    return s if len(s) <= 80 else s[:77] + "..."


class _Builder:
    def __init__(self, text: str, symbols: dict[str, sp.Symbol]) -> None:
        self.text = text
        self.symbols = symbols

    def build(self, node: ast.AST, depth: int) -> sp.Expr:
        out = self._build(node, depth)
        if isinstance(out, sp.Number) and out.is_finite:
            # every number must be a double: the motion's numbers become float constants
            # (an exact 10**400 or 1e300*1e300 overflows there, far from the text)
            too_big = (max(abs(out.p).bit_length(), out.q.bit_length()) > MAX_NUMBER_BITS
                       if isinstance(out, sp.Rational) else abs(out) > sys.float_info.max)
            if too_big:
                shown = ast.get_source_segment(self.text, node) or sp.sstr(out)
                raise _RefusedError(f"the number {_cut(shown)} (beyond the range of a double)")
        return out

    def _build(self, node: ast.AST, depth: int) -> sp.Expr:
        if depth > MAX_DEPTH:
            raise _RefusedError(f"nesting deeper than {MAX_DEPTH}")
        if isinstance(node, ast.Constant):
            return self.number(node)
        if isinstance(node, ast.Name):
            return self.name(node.id)
        if isinstance(node, ast.UnaryOp):
            if isinstance(node.op, ast.USub):
                return -self.build(node.operand, depth + 1)
            if isinstance(node.op, ast.UAdd):
                return self.build(node.operand, depth + 1)
            raise _RefusedError(f"the operator {_OPERATORS.get(type(node.op), '?')}")
        if isinstance(node, ast.BinOp):
            op = type(node.op)
            if op is ast.Pow:
                return self.power(node, depth)
            if op not in _APPLY:
                raise _RefusedError(f"the operator {_OPERATORS.get(op, op.__name__)}")
            return _APPLY[op](self.build(node.left, depth + 1), self.build(node.right, depth + 1))
        if isinstance(node, ast.Call):
            return self.call(node, depth)
        raise _RefusedError(_REFUSED.get(type(node), type(node).__name__))

    def number(self, node: ast.Constant) -> sp.Expr:
        value = node.value
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            what = {str: "strings", bytes: "strings", complex: "complex numbers"}.get(
                type(value), repr(value))
            raise _RefusedError(what)
        if isinstance(value, int):
            return sp.Integer(value)
        if not math.isfinite(value):
            raise _RefusedError(f"the number {ast.get_source_segment(self.text, node)} (not finite "
                           "as a float)")
        # from the literal's text, as sympy reads "0.1": the same Float, the same keys
        literal = (ast.get_source_segment(self.text, node) or repr(value)).replace("_", "")
        try:
            return sp.Float(literal)
        except ValueError:
            return sp.Float(value)

    def name(self, name: str) -> sp.Expr:
        if name.startswith("_"):
            raise _RefusedError(f"the name {name} (names starting with '_')")
        if name in self.symbols:
            return self.symbols[name]
        if name in CONSTANTS:
            return CONSTANTS[name]
        if name in FUNCTIONS:
            raise _RefusedError(f"the function {name} without arguments")
        return sp.Symbol(name)

    def power(self, node: ast.BinOp, depth: int) -> sp.Expr:
        base = self.build(node.left, depth + 1)
        expo = self.build(node.right, depth + 1)
        if expo.free_symbols:
            raise _RefusedError(f"a power with the symbolic exponent {sp.sstr(expo)} (an exponent "
                           "must be a number)")
        try:
            e = float(expo)
        except (TypeError, ValueError):
            raise _RefusedError(f"the exponent {sp.sstr(expo)} (not a real number)") from None
        if not (math.isfinite(e) and abs(e) <= MAX_EXPONENT):
            raise _RefusedError(f"the exponent {sp.sstr(expo)} (its size must be at most "
                           f"{MAX_EXPONENT})")
        if isinstance(base, sp.Rational) and isinstance(expo, sp.Rational):
            bits = max(abs(base.p).bit_length(), base.q.bit_length()) * abs(e)
            if bits > MAX_BITS:
                raise _RefusedError(f"the power {sp.sstr(base)}**{sp.sstr(expo)} (about "
                               f"{bits:.3g} bits, more than {MAX_BITS})")
        return base**expo

    def call(self, node: ast.Call, depth: int) -> sp.Expr:
        if not isinstance(node.func, ast.Name):
            if isinstance(node.func, ast.Attribute):
                raise _RefusedError(_REFUSED[ast.Attribute])
            raise _RefusedError("calling anything but a function name")
        name = node.func.id
        if name.startswith("_"):
            raise _RefusedError(f"the name {name} (names starting with '_')")
        if name not in FUNCTIONS:
            raise _UnknownFunctionError(name)
        if node.keywords:
            raise _RefusedError(f"keyword arguments (in {name}(...))")
        fn, arities = FUNCTIONS[name]
        if len(node.args) not in arities:
            n = " or ".join(map(str, arities))
            raise _RefusedError(f"{name} with {len(node.args)} argument(s) (it takes {n})")
        return fn(*(self.build(a, depth + 1) for a in node.args))


__all__ = ["CONSTANTS", "FUNCTIONS", "MAX_BITS", "MAX_DEPTH", "MAX_EXPONENT", "MAX_LENGTH",
           "MAX_NUMBER_BITS", "allowed_text", "parse_expression"]
