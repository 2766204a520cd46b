"""Rates against the mass ratio: the m -> 0 extrapolation and its functional form.

The paper fits ``rate = c + b sqrt(m)`` and reads ``c`` as the m -> 0 rate. Whether the
data prefer that to a power law ``A m**p`` that vanishes at m = 0 may or may not be
decidable, so :func:`compare_forms` fits both (and ``c + b m**p``) and reports chi-square
and AIC rather than a verdict. The ``err`` passed in is each rate's s.e.m. over runs; the
``errors`` of a :class:`FormFit` are that fit's standard errors, scaled by ``sqrt(chi2 /
dof)`` for ``c + b sqrt(m)`` only (see :mod:`slowfast.analysis.uncertainty`): read the
curve fits' ± together with their chi-square.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import optimize


@dataclass(frozen=True)
class FormFit:
    """One fitted form: ``params`` and their standard errors ``errors`` (the fit's, see the
    module), chi-square and degrees of freedom."""

    name: str
    params: dict[str, float]
    errors: dict[str, float]
    chi2: float
    dof: int

    @property
    def aic(self) -> float:
        return self.chi2 + 2 * len(self.params)

    @property
    def limit(self) -> float:
        """The fitted rate at m = 0."""
        return self.params.get("c", 0.0)

    @property
    def limit_se(self) -> float:
        """The fit's standard error of :attr:`limit` (0 for a form that is 0 at m = 0)."""
        return self.errors.get("c", 0.0)


def _errors(err: np.ndarray, rate: np.ndarray) -> np.ndarray:
    err = np.asarray(err, dtype=float)
    floor = 1e-3 * max(float(np.nanmax(np.abs(rate))), 1e-300)
    return np.where(np.isfinite(err) & (err > 0), err, floor)


def linear_in_sqrt_m(m, rate, err) -> FormFit:
    """Weighted least squares ``rate = c + b sqrt(m)``."""
    m, rate = np.asarray(m, float), np.asarray(rate, float)
    sig = _errors(err, rate)
    X = np.column_stack([np.ones_like(m), np.sqrt(m)])
    W = 1.0 / sig**2
    cov = np.linalg.inv(X.T @ (X * W[:, None]))
    beta = cov @ (X.T @ (W * rate))
    chi2 = float((((rate - X @ beta) / sig) ** 2).sum())
    dof = max(len(m) - 2, 0)
    scale = chi2 / dof if dof > 0 and chi2 > dof else 1.0  # inflate when scatter exceeds errors
    se = np.sqrt(np.diag(cov) * scale)
    return FormFit("c + b sqrt(m)", {"c": float(beta[0]), "b": float(beta[1])},
                   {"c": float(se[0]), "b": float(se[1])}, chi2, dof)


def _curve(name, f, p0, m, rate, sig, keys) -> FormFit | None:
    try:
        popt, pcov = optimize.curve_fit(f, m, rate, p0=p0, sigma=sig, absolute_sigma=True,
                                        maxfev=20000)
    except (RuntimeError, ValueError, optimize.OptimizeWarning):
        return None
    chi2 = float((((rate - f(m, *popt)) / sig) ** 2).sum())
    se = np.sqrt(np.clip(np.diag(pcov), 0, None))
    return FormFit(name, dict(zip(keys, map(float, popt), strict=True)),
                   dict(zip(keys, map(float, se), strict=True)), chi2, max(len(m) - len(keys), 0))


def compare_forms(m, rate, err) -> list[FormFit]:
    """``c + b sqrt(m)``, ``A m**p`` (zero at m = 0) and ``c + b m**p``; best AIC first."""
    m, rate = np.asarray(m, float), np.asarray(rate, float)
    sig = _errors(err, rate)
    fits = [linear_in_sqrt_m(m, rate, err)]
    if np.all(rate > 0):
        slope, icpt = np.polyfit(np.log(m), np.log(rate), 1)
        fits.append(_curve("A m**p", lambda x, A, p: A * x**p, (np.exp(icpt), slope), m, rate,
                           sig, ("A", "p")))
    lin = fits[0].params
    if len(m) > 3:
        fits.append(_curve("c + b m**p", lambda x, c, b, p: c + b * x**p,
                           (lin["c"], lin["b"], 0.5), m, rate, sig, ("c", "b", "p")))
    return sorted((f for f in fits if f is not None), key=lambda f: f.aic)
