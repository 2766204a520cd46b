"""Jitted ensemble reduction of ``ln(E_p/E_p(0))`` samples (members x times), NaN skipped.

Two passes per sample time (mean, then central moments and the log-sum-exp of
``ln <E_p>``); a numpy version costs about twice the model kernel itself.
"""

from __future__ import annotations

import math

import numba
import numpy as np

from slowfast.cache import jit


@jit(parallel=True)
def reduce_columns(x, mean, logmean, var, skew, kurt, count):
    n_m, n_t = x.shape
    for j in numba.prange(n_t):
        n = 0
        s = 0.0
        top = -np.inf
        for i in range(n_m):
            v = x[i, j]
            if math.isfinite(v):
                n += 1
                s += v
                if v > top:
                    top = v
        count[j] = n
        if n == 0:
            mean[j] = logmean[j] = var[j] = skew[j] = kurt[j] = np.nan
            continue
        mu = s / n
        m2 = m3 = m4 = 0.0
        se = 0.0
        for i in range(n_m):
            v = x[i, j]
            if math.isfinite(v):
                dv = v - mu
                d2 = dv * dv
                m2 += d2
                m3 += d2 * dv
                m4 += d2 * d2
                se += math.exp(v - top)
        m2 /= n
        m3 /= n
        m4 /= n
        mean[j] = mu
        logmean[j] = top + math.log(se / n)
        var[j] = m2 * n / max(n - 1, 1)
        if m2 > 0.0:
            skew[j] = m3 / m2**1.5
            kurt[j] = m4 / (m2 * m2) - 3.0
        else:
            skew[j] = kurt[j] = np.nan
