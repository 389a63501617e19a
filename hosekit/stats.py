"""Confidence intervals shared by every chapter: the thesis ran each experiment once, we report
means over seeds with intervals."""

from __future__ import annotations

import math

import numpy as np


def _check_confidence(confidence):
    if not 0 < confidence < 1:
        raise ValueError(f"confidence must lie in (0, 1), got {confidence!r}")


def mean_ci(values, confidence: float = 0.95) -> tuple[float, float, float]:
    """Mean and Student-t interval ``(mean, low, high)`` over independent seeds; non-finite
    values are dropped; NaN bounds for a single value, all NaN for none."""
    _check_confidence(confidence)
    values = np.asarray(values, dtype=float)
    values = values[np.isfinite(values)]
    if values.size == 0:
        return math.nan, math.nan, math.nan
    mean = float(values.mean())
    if values.size < 2:
        return mean, math.nan, math.nan
    from scipy import stats  # here, not at import: scipy.stats takes 0.7 s to import

    half = float(stats.t.ppf(0.5 + confidence / 2, values.size - 1) * values.std(ddof=1)
                 / math.sqrt(values.size))
    return mean, mean - half, mean + half


def wilson_interval(successes, n, confidence: float = 0.95) -> tuple[float, float]:
    """Wilson score interval of a binomial proportion ``successes / n``."""
    _check_confidence(confidence)
    if n <= 0 or not 0 <= successes <= n:
        raise ValueError(f"need 0 <= successes <= n and n > 0, got {successes!r}, {n!r}")
    from scipy import stats  # here, not at import: scipy.stats takes 0.7 s to import

    z = stats.norm.ppf(0.5 + confidence / 2)
    p = successes / n
    denominator = 1 + z**2 / n
    centre = (p + z**2 / (2 * n)) / denominator
    half = z * math.sqrt(p * (1 - p) / n + z**2 / (4 * n**2)) / denominator
    return max(0.0, centre - half), min(1.0, centre + half)


def rate_ci(rates, n_per_seed, confidence: float = 0.95) -> tuple[float, float, float]:
    """Mean rate over seeds with a CI: Student t over two or more seeds, clipped to [0, 1];
    for one seed, the Wilson interval of its ``n_per_seed`` test episodes."""
    rates = np.asarray(rates, dtype=float)
    if rates.size >= 2:
        mean, low, high = mean_ci(rates, confidence)
        return mean, max(0.0, low), min(1.0, high)
    if rates.size == 1:
        low, high = wilson_interval(round(rates[0] * n_per_seed), n_per_seed, confidence)
        return float(rates[0]), low, high
    return math.nan, math.nan, math.nan
