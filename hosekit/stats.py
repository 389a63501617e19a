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


OUTCOME_RATES = ("success", "failure", "inconclusive")
"""The outcome rates of a learning run's greedy test (thesis §5.3: S_G, S_F, the step limit in
S_I), the columns :func:`summarise` summarises unless told others."""

RATE_COLUMNS = OUTCOME_RATES + ("blocked", "refused_episodes")
"""Result columns that are shares of a seed's ``n_validation`` test episodes: given rate
intervals (:func:`rate_ci`) by :func:`summarise`."""


def summarise(frame, by, columns=OUTCOME_RATES, rates=RATE_COLUMNS, confidence: float = 0.95,
              sort: bool = True, n_column: str = "n_validation"):
    """Mean and interval over seeds of ``columns`` per group of the ``by`` columns of
    ``frame`` (a pandas DataFrame, one row per seed and group): :func:`rate_ci` for the columns
    in ``rates`` (shares of the ``n_column`` test episodes of each seed), :func:`mean_ci`
    (Student t) for the others. One row per group (sorted by ``by`` unless ``sort`` is False):
    the ``by`` values, ``n_seeds``, then ``<column>``, ``<column>_low`` and ``<column>_high``
    for each column."""
    import pandas as pd

    by = list(by)
    rows = []
    for key, group in frame.groupby(by, sort=sort):
        key = key if isinstance(key, tuple) else (key,)
        row = dict(zip(by, key, strict=True))
        row["n_seeds"] = len(group)
        for column in columns:
            if column in rates:
                mean, low, high = rate_ci(group[column], int(group[n_column].iloc[0]),
                                          confidence)
            else:
                mean, low, high = mean_ci(group[column], confidence)
            row[column], row[f"{column}_low"], row[f"{column}_high"] = mean, low, high
        rows.append(row)
    return pd.DataFrame(rows)
