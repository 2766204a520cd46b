"""Checks of arguments, with messages that name the argument as the caller wrote it.

In Python the argument is ``members``; under the ``slowfast`` command the same check
must name ``--members``. The command sets :func:`named_as` once, so one check serves
both and no library message ever names a flag the caller did not type. Every layer
checks its arguments here (the API, the driven motions and runs, the drawings), so this
module sits low, beside :mod:`slowfast.errors`.
"""

from __future__ import annotations

import contextlib
import math
import os
import sys
from collections.abc import Callable, Iterator, Sequence
from contextvars import ContextVar

from .errors import ParameterError

_DISPLAY: ContextVar[Callable[[str], str] | None] = ContextVar("slowfast_arg_names", default=None)


#: Upper ends of the arguments that have one, checked by :func:`integer` and
#: :func:`positive` under these names: past them a run cannot fit in memory or end
#: (or a local cluster would drown the machine), so the value is a typo, not a wish.
LIMITS: dict[str, float] = {
    "members": 10**8, "model_members": 10**8, "runs": 10**5, "model_runs": 10**5, "t_max": 1e9,
    "model_t_max": 1e9, "connect_timeout": 86400.0, "workers": 4 * (os.cpu_count() or 1)}
#: Most samples one curve may have (``t_max / sample_dt``): 80 MB per curve.
MAX_SAMPLES = 10**7


def cli_flag(arg: str) -> str:
    """``t_max`` -> ``--t-max``: every API argument has the flag of the same name."""
    return "--" + arg.replace("_", "-")


@contextlib.contextmanager
def named_as(display: Callable[[str], str]) -> Iterator[None]:
    """Within the block, messages name argument ``a`` as ``display(a)``."""
    token = _DISPLAY.set(display)
    try:
        yield
    finally:
        _DISPLAY.reset(token)


def arg(name: str) -> str:
    """How the caller spells argument ``name``."""
    display = _DISPLAY.get()
    return display(name) if display else name


def _number(name: str, value: object) -> float:
    if isinstance(value, bool):
        raise ParameterError(f"{arg(name)} = {value} must be a number")
    try:
        x = float(value)  # type: ignore[arg-type]
    except (TypeError, ValueError):
        raise ParameterError(f"{arg(name)} = {value!r} must be a number") from None
    if not math.isfinite(x):
        raise ParameterError(f"{arg(name)} = {value} must be a finite number")
    return x


def integer(name: str, value: object, low: int = 1, high: int | None = None) -> int:
    """An integer ``>= low`` (and ``<= high``, by default ``LIMITS[name]`` if any)."""
    high = LIMITS.get(name) if high is None else high
    if isinstance(value, int) and not isinstance(value, bool):
        x: float = value  # exact: a float would round 10**21 and overflow later
    else:
        try:
            x = _number(name, value)
        except ParameterError:
            x = float("nan")
    if not (x == x and x == int(x) and x >= low):
        raise ParameterError(f"{arg(name)} = {value} must be an integer >= {low}")
    if high is not None and x > high:
        raise ParameterError(f"{arg(name)} = {value} must be an integer in [{low}, {int(high)}]")
    return int(x)


def positive(name: str, value: object, high: float | None = None) -> float:
    """A finite number ``> 0`` (and ``<= high``, by default ``LIMITS[name]`` if any)."""
    x = _number(name, value)
    high = LIMITS.get(name) if high is None else high
    if not x > 0:
        raise ParameterError(f"{arg(name)} = {value} must be > 0")
    if high is not None and x > high:
        raise ParameterError(f"{arg(name)} = {value} must lie in (0, {high:g}]")
    return x


def non_negative(name: str, value: object) -> float:
    x = _number(name, value)
    if x < 0:
        raise ParameterError(f"{arg(name)} = {value} must be >= 0")
    return x


def open_interval(name: str, value: object, low: float, high: float) -> float:
    """A number strictly between ``low`` and ``high``; a subnormal number (below
    ``sys.float_info.min`` in size, such as ``1e-320``) is refused: it carries fewer
    digits than a double, so no energy or mass ratio computed from it is exact."""
    x = _number(name, value)
    if not low < x < high:
        raise ParameterError(f"{arg(name)} = {value} must lie in ({low:g}, {high:g})")
    if 0 < abs(x) < sys.float_info.min:
        raise ParameterError(f"{arg(name)} = {value} is below {sys.float_info.min:.3g}, the "
                             "smallest double with full precision")
    return x


def _label(name: str) -> str:
    """An argument's name as the caller spells it; a name that is already a flag
    (``--vary dt``) as it is."""
    return name if name.startswith("-") else arg(name)


def distinct(name: str, values: Sequence[object], key: Callable[[object], object] = float
             ) -> list[object]:
    """``values`` unchanged, or a one-line error naming the first value given twice: a
    list such as ``--masses 1e-3,0.001`` would run the same case twice and merge it."""
    seen: dict[object, object] = {}
    for v in values:
        k = key(v)
        if k in seen:
            same = f" (= {seen[k]})" if str(seen[k]) != str(v) else ""
            raise ParameterError(f"{_label(name)}: {v}{same} is given twice")
        seen[k] = v
    return list(values)


def text_list(name: str, text: str) -> list[str]:
    """``"a, b"`` -> ``["a", "b"]``; an empty list or an empty entry is an error (never
    dropped: ``1e-3,,1e-4`` is a typo, not two values)."""
    parts = [p.strip() for p in str(text).split(",")]
    if not any(parts):
        raise ParameterError(f"{_label(name)} is empty")
    if "" in parts:
        raise ParameterError(f"{_label(name)} {text!r}: entry {parts.index('') + 1} is empty")
    return parts


def number_list(name: str, text: str) -> tuple[float, ...]:
    """A comma-separated list of distinct finite numbers (ranges are the caller's)."""
    parts = text_list(name, text)
    out = []
    for p in parts:
        try:
            x = float(p)
        except ValueError:
            raise ParameterError(f"{_label(name)} must be a comma-separated list of numbers, "
                                 f"got {text!r}") from None
        if not math.isfinite(x):
            raise ParameterError(f"{_label(name)} = {p} must be a finite number")
        out.append(x)
    distinct(name, parts)  # as typed: "1e-3 (= 0.001)" says which two entries
    return tuple(out)
