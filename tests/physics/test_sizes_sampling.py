"""The initial particles of a size distribution: radii follow dN/dR ~ R^-q (KS test against the CDF from a
numerical integral), moments match, the drawn optical depth is within the stated bound, no overlaps."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.integrate import quad
from scipy.stats import kstest

from ringlmp import from_dict
from ringlmp.model.initial_state import _tau_tolerance, initial_particles
from ringlmp.physics.sizes import radius_quantile


def config_for(q, ratio=4.0, side=60.0, seed=3):
    return from_dict({"particles": {"radius_min": 0.5, "radius_max": 0.5 * ratio, "size_index": q},
                      "gravity": {"enabled": False}, "patch": {"size_m": [side, side], "seed": seed}})


def analytic_cdf(q, low, high):
    norm = quad(lambda r: r**-q, low, high)[0]
    return np.vectorize(lambda r: quad(lambda s: s**-q, low, min(max(r, low), high))[0] / norm)


@pytest.mark.parametrize("q, ratio", [(3.0, 4.0), (2.5, 10.0), (1.0, 4.0)])
def test_drawn_radii_follow_the_law(q, ratio):
    config = config_for(q, ratio, side=40.0 * ratio ** 0.5)
    state = initial_particles(config)
    radii = state.radii
    p_value = kstest(radii, analytic_cdf(q, 0.5, 0.5 * ratio)).pvalue
    assert p_value > 0.05
    for k in (2, 3):
        moment = quad(lambda r: r ** (k - q), 0.5, 0.5 * ratio)[0] / quad(lambda r: r**-q, 0.5, 0.5 * ratio)[0]
        assert np.mean(radii**k) == pytest.approx(moment, rel=5.0 / len(radii))
    tau = np.sum(np.pi * radii**2) / np.prod(config.physics.patch_size)
    assert abs(tau / config.physics.patch.tau_dyn - 1) <= _tau_tolerance(config)
    np.testing.assert_allclose(state.masses, 4 / 3 * np.pi * radii**3 * 1000.0, rtol=1e-12)


def test_plain_inverse_cdf_samples_pass_ks():
    """The quantile function itself (no stratification) turns uniform numbers into the law."""
    rng = np.random.default_rng(5)
    samples = radius_quantile(rng.uniform(size=4000), 0.5, 2.0, 3.0)
    assert kstest(samples, analytic_cdf(3.0, 0.5, 2.0)).pvalue > 0.01


def test_no_overlaps_at_start_and_a_seed_is_reproducible():
    config = config_for(3.0, 4.0, side=50.0)
    state = initial_particles(config)
    x, r = state.positions, state.radii
    lx, ly = config.physics.patch_size
    d = x[:, None, :] - x[None, :, :]
    d[..., 0] -= lx * np.round(d[..., 0] / lx)
    d[..., 1] -= ly * np.round(d[..., 1] / ly)
    gap = np.sqrt(np.sum(d**2, axis=-1)) - (r[:, None] + r[None, :])
    np.fill_diagonal(gap, np.inf)
    assert gap.min() > 0.0
    assert np.all(np.abs(x[:, 2]) + r <= 0.5 * config.physics.patch.initial_thickness * 2.0 + 1e-12)
    np.testing.assert_array_equal(initial_particles(config).radii, r)
    assert not np.array_equal(initial_particles(config_for(3.0, 4.0, side=50.0, seed=4)).radii, r)
