"""The truncated power-law size distribution of ring particles, dN/dR = C R^-q on [R_min, R_max] (SI units).

Planetary rings have q close to 3 (Saturn's A and B rings: q = 2.7-3.1 between centimetres and metres; Zebker et
al. 1985, French & Nicholson 2000). Moments, the cumulative distribution and its inverse are closed forms; the
q = 1 and k - q = -1 cases are the logarithmic limits.
"""

from __future__ import annotations

import math

import numpy as np


def _integral(exponent: float, low: float, high: float) -> float:
    """Integral of R^exponent dR from low to high."""
    if abs(exponent + 1.0) < 1e-12:
        return math.log(high / low)
    return (high ** (exponent + 1.0) - low ** (exponent + 1.0)) / (exponent + 1.0)


def radius_moment(order: float, radius_min: float, radius_max: float, size_index: float) -> float:
    """<R^order> of dN/dR ~ R^-q on [radius_min, radius_max], m^order."""
    return (_integral(order - size_index, radius_min, radius_max)
            / _integral(-size_index, radius_min, radius_max))


def radius_quantile(fraction, radius_min: float, radius_max: float, size_index: float):
    """The radius (m) below which `fraction` (in [0, 1]) of the particles lie: the inverse of the number fraction
    below R, (R^s - R_min^s) / (R_max^s - R_min^s) with s = 1 - q (ln(R / R_min) / ln(R_max / R_min) at q = 1)."""
    u = np.asarray(fraction, dtype=float)
    s = 1.0 - size_index
    if abs(s) < 1e-12:
        return radius_min * (radius_max / radius_min) ** u
    return (radius_min**s + u * (radius_max**s - radius_min**s)) ** (1.0 / s)


def stratified_radii(n: int, radius_min: float, radius_max: float, size_index: float,
                     rng: np.random.Generator) -> np.ndarray:
    """n radii (m) drawn from the law by inverse-CDF sampling, one uniform draw in each of n equal strata of the
    CDF (then shuffled), so each radius follows the law and the sum of any monotone g(R) over the set is within
    g(R_max) - g(R_min) of n <g> (the drawn optical depth is exact to O(1/n), not O(1/sqrt(n)))."""
    fractions = (np.arange(n) + rng.uniform(0.0, 1.0, size=n)) / n
    radii = radius_quantile(fractions, radius_min, radius_max, size_index)
    return rng.permutation(np.clip(radii, radius_min, radius_max))
