"""What ``±`` means in slowfast: one convention for every uncertainty it reports.

The table of names is in docs/reference/analysis.md ("Uncertainties: what ± means"). In
short: ± after a rate is the standard error of the mean over runs, ``sem = s / sqrt(n)``
with ``s`` the sample standard deviation (``ddof = 1``) of the ``n`` finite per-run values
(a NaN rate is reported and left out); ``s`` itself is ``rate_std`` (the ``spread``);
fewer than two finite runs give NaN, printed ``1 run: no error`` (``0 runs: no rate``),
never 0; ``*_err`` alias ``*_sem``.

± after a fitted parameter (:mod:`slowfast.analysis.extrapolation`) is that fit's standard
error from the parameter covariance of a fit weighted by each rate's s.e.m.; for ``c + b
sqrt(m)`` it is scaled by ``sqrt(chi2 / dof)`` when ``chi2 > dof``. Bands around a mean
curve are one s.e.m. over runs (one run: over its members). Published numbers carry the
paper's own ±. Per-member errors inside one run (``delta_ke_se``, ``rate_slope_se``) are
other quantities and named as such.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Iterable

import numpy as np

#: One sentence for report tables and netCDF attributes.
CONVENTION = ("+- is the standard error of the mean over runs: spread / sqrt(runs), the "
              "spread being the standard deviation over runs with ddof = 1; runs without a "
              "rate are left out; fewer than 2 runs: NaN (no error)")


def _finite(values: Iterable[float]) -> np.ndarray:
    v = np.asarray(values if isinstance(values, np.ndarray) else list(values), dtype=float)
    return v[np.isfinite(v)]


def count(values: Iterable[float]) -> int:
    """How many of ``values`` are finite: the ``n`` of :func:`sem`."""
    return int(_finite(values).size)


def mean(values: Iterable[float]) -> float:
    """Mean of the ``values`` that are not NaN (runs without a rate left out); NaN when
    none is finite."""
    v = np.asarray(values if isinstance(values, np.ndarray) else list(values), dtype=float)
    return float(np.nanmean(v)) if np.isfinite(v).any() else float("nan")


def spread(values: Iterable[float]) -> float:
    """Standard deviation (``ddof = 1``) of the finite ``values``; NaN for fewer than 2."""
    v = _finite(values)
    return float(v.std(ddof=1)) if v.size > 1 else float("nan")


def sem(values: Iterable[float]) -> float:
    """Standard error of the mean of the finite ``values``: ``spread / sqrt(n)``; NaN for
    fewer than 2."""
    v = _finite(values)
    return float(v.std(ddof=1)) / math.sqrt(v.size) if v.size > 1 else float("nan")


def over_runs(values: Callable[[object], np.ndarray], what: str
              ) -> tuple[property, property, property]:
    """A per-run value of a result as three attributes: its :func:`mean` over runs, the
    standard error of that mean (:func:`sem`) and the spread of the runs (:func:`spread`);
    ``values(result)`` gives one value per run, ``what`` names them in the documentation."""
    return (property(lambda self: mean(values(self)), doc=f"Mean over runs of {what}."),
            property(lambda self: sem(values(self)),
                     doc=f"Standard error of the mean over runs of {what}: the spread over "
                         "sqrt(runs) (NaN with fewer than 2 runs)."),
            property(lambda self: spread(values(self)),
                     doc=f"Spread over runs of {what}: their standard deviation, ddof = 1 "
                         "(NaN with fewer than 2 runs)."))


def no_error(n: int) -> str:
    """Why there is no error bar: ``"1 run: no error"`` or ``"0 runs: no rate"``."""
    return "1 run: no error" if n == 1 else f"{n} runs: no rate"


def plus_minus(value: float, err: float, n: int, *, digits: int = 4, err_digits: int = 2,
               sign: str = "±") -> str:
    """``"0.00553 ± 0.00033"`` (``err`` an s.e.m. over ``n`` runs), or
    ``"0.00553 (1 run: no error)"`` where ``n < 2``; ``sign="+-"`` for terminal text."""
    v = f"{value:.{digits}g}" if math.isfinite(value) else "nan"
    if n < 2 or not math.isfinite(err):
        return f"{v} ({no_error(n)})" if n < 2 else v
    return f"{v} {sign} {err:.{err_digits}g}"
