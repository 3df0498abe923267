"""Detection of the equilibrated part of a time series by the Marginal Standard Error Rule (MSER; White 1997).

For each candidate truncation d the rule computes MSER(d) = sum_{i>=d} (X_i - mean_d)^2 / (n - d)^2, the squared
standard error of the mean of the retained part (ignoring correlations); the optimal d* minimises it: dropping
more of a transient lowers the variance faster than it shrinks the sample. Candidates are limited to
d <= n - min_tail so a short tail cannot win by chance; if d* > n / 2 the series is flagged as not equilibrated
(the transient fills most of the run) and the second half is used. MSER assumes the series settles; a series
that is still drifting (a heating patch) can fool it, so the retained part is also tested for a linear trend: a
drift over the retained window larger than DRIFT_NOISE_RATIO times the scatter about the trend (and than
DRIFT_RELATIVE of the mean) flags it as not equilibrated, and then too the second half is used. The test is made
over the retained window and again over its last half: a cold start cools and then heats (a U), whose single
line is flat with a large scatter about it, while its last half rises plainly (the 0.32 Pa layer's first orbit,
which the whole-window test alone called equilibrated at 0 orbits).
"""
from __future__ import annotations

import numpy as np

from MDAnalysis.analysis.results import Results

DRIFT_NOISE_RATIO = 3.0  # trend over the window / rms scatter about it that counts as drifting
DRIFT_RELATIVE = 0.1  # ... and as a fraction of the mean
DETECTOR_VERSION = 2  # 2: the drift is tested over the retained window's last half too (early stops record it)


def mser_truncation(values, min_tail: int = 5) -> int:
    """Index d* minimising the MSER statistic of ``values[d:]``."""
    values = np.asarray(values, dtype=float)
    n = len(values)
    if n < 2 * min_tail:
        return 0
    tail_sum = np.cumsum(values[::-1])[::-1]
    tail_sum_sq = np.cumsum(values[::-1] ** 2)[::-1]
    tail_n = n - np.arange(n)
    variance_sum = tail_sum_sq - tail_sum**2 / tail_n
    statistic = variance_sum / tail_n**2
    return int(np.argmin(statistic[: n - min_tail + 1]))


def batch_mean_error(values, n_batches: int = 5) -> float:
    """Standard error of the mean from ``n_batches`` batch means (std / sqrt(n) below 2 n_batches values)."""
    values = np.asarray(values, dtype=float)
    if len(values) < 2:
        return 0.0
    if len(values) < 2 * n_batches:
        return float(values.std(ddof=1) / np.sqrt(len(values)))
    batches = np.array([batch.mean() for batch in np.array_split(values, n_batches)])
    return float(batches.std(ddof=1) / np.sqrt(n_batches))


def _linear_drift(times, values) -> tuple[float, bool]:
    """(change of the linear trend over the window / the mean, whether it drifts: the change exceeds
    DRIFT_NOISE_RATIO times the scatter about the trend and DRIFT_RELATIVE of the mean)."""
    slope, intercept = np.polyfit(times, values, 1)
    change = slope * (times[-1] - times[0])
    scatter = np.std(values - (slope * times + intercept))
    drift = float(change / values.mean()) if values.mean() != 0 else 0.0
    return drift, bool(abs(change) > DRIFT_NOISE_RATIO * scatter and abs(drift) > DRIFT_RELATIVE)


class EquilibriumDetector:
    """Start of equilibrium of a time series, and the mean over the equilibrated part.

    Parameters
    ----------
    times : (F,) [s]; values : (F,) e.g. kinetic energy per mass [J kg-1]; min_tail : smallest retained length

    Results: ``index`` (first equilibrated frame), ``time`` [s], ``equilibrated`` (bool: d* <= F/2 and no drift),
    ``drift`` (linear-trend change over the retained window / its mean; over its last half if that drifts), ``mean``,
    ``std`` (over the retained part), ``error`` (standard error of the mean from 5 batch means, or std/sqrt(n)
    for fewer than 10 retained frames), ``n_frames`` retained.
    """

    def __init__(self, times, values, min_tail: int = 5):
        self.times, self.values = np.asarray(times, dtype=float), np.asarray(values, dtype=float)
        self.min_tail = int(min_tail)
        self.results = Results()

    def run(self):
        n = len(self.values)
        index = mser_truncation(self.values, self.min_tail)
        window = min(index, n // 2)  # the part MSER keeps, tested for a drift
        tests = [_linear_drift(self.times[first:], self.values[first:])
                 for first in (window, (window + n) // 2) if n - first >= 4]  # the retained window, its last half
        drift, drifting = ([test for test in tests if test[1]] or tests or [(0.0, False)])[0]
        equilibrated = index <= n // 2 and not drifting
        start = index if equilibrated else n // 2  # not equilibrated (late d* or a drift): the second half
        tail = self.values[start:]
        self.results.update(index=int(start), time=float(self.times[start]), equilibrated=bool(equilibrated),
                            drift=drift,
                            mean=float(tail.mean()), std=float(tail.std()), error=batch_mean_error(tail),
                            n_frames=int(len(tail)))
        return self
