"""What ``±`` means in slowfast: one convention for every uncertainty it reports.

The same rule holds in the command-line text (written ``+-``), the JSON keys, the Python
attributes, the Markdown reports, the netCDF attributes and the figures:

- **± after a rate is the standard error of the mean over independent runs** (s.e.m.):
  ``sem = s / sqrt(n)``, where ``s`` is the sample standard deviation (``ddof = 1``) of
  the ``n`` per-run values that are finite. A run whose fit window did not complete has
  a NaN rate; it is reported, and left out of the mean, ``s`` and ``n``. Names:
  :attr:`RunSet.rate_sem <slowfast.analysis.results.RunSet.rate_sem>`, the JSON and
  netCDF key ``rate_sem``; ``log_energy_rate_sem`` and its two siblings for driven walls.
- **The spread of the runs**, ``s`` itself, has its own name: ``rate_std``
  (``log_energy_rate_std``, ...). It measures how much one run scatters and does not
  shrink as runs are added; the s.e.m. does, as ``1 / sqrt(n)``. The CLI prints it
  beside the s.e.m. as ``spread``.
- **Fewer than two finite runs: no error.** Both are NaN (``null`` in JSON), and the
  text says ``1 run: no error`` (``0 runs: no rate``) instead of a number. Never 0.
- ``rate_err`` and the ``*_err`` names are aliases of the ``*_sem`` ones, kept so that
  scripts written against earlier versions read the same number.
- **± after a fitted parameter** (the m -> 0 extrapolation,
  :mod:`slowfast.analysis.extrapolation`) is that fit's standard error: the square root
  of the diagonal of the parameter covariance of a least-squares fit weighted by each
  rate's s.e.m. For ``c + b sqrt(m)`` it is scaled by ``sqrt(chi2 / dof)`` when the
  points scatter more than their s.e.m.s allow (``chi2 > dof``); the other forms are not
  scaled. A fit's chi-square says whether its error can be trusted.
- **Bands** around a mean curve (``Delta KE(t)``, ``<ln E_p>(t)``) are one s.e.m. over
  runs at each time; for a single run, the standard error over its members.
- **Published numbers** shown beside ours carry the paper's own ±, whatever the paper
  meant by it.

The per-member standard errors inside one run (``delta_ke_se``, a rate's OLS
``rate_slope_se``) are other quantities and are named as such.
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
