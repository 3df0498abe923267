"""Scale height, filling factor, Toomre Q, equilibrium detection and the Tremaine limit against analytic values."""
import numpy as np
import pytest

from ring_synthetic import OMEGA, box_edges, cool_then_heat, keplerian_velocities
from ringlmp.analysis import EquilibriumDetector, ToomreQ, Trajectory, TremaineLimit, VerticalStructure
from ringlmp.analysis.equilibrium import mser_truncation
from ringlmp.analysis.stability import toomre_wavelength
from ringlmp.analysis.tremaine import cohesion_from_stress, max_structure_size, tensile_stress_limit


def test_scale_height_and_monolayer_filling_factor(write_trajectory):
    spacing, radius, n_side = 2.5, 1.0, 20
    x, y = np.meshgrid((np.arange(n_side) + 0.5) * spacing - 25.0, (np.arange(n_side) + 0.5) * spacing - 25.0)
    z = np.zeros(n_side**2)
    flat = np.column_stack([x.ravel(), y.ravel(), z])
    lifted = flat.copy()
    lifted[:, 2] = np.where(np.arange(n_side**2) % 2 == 0, 0.6, -0.6)  # symmetric: midplane stays at z = 0
    path = write_trajectory(np.stack([flat, lifted]), radius, box_edges(50.0, 50.0))
    result = VerticalStructure(Trajectory(path)).run().results
    np.testing.assert_allclose(result.scale_height, [0.0, 0.6], atol=1e-12)
    covering = np.pi * radius**2 / spacing**2
    np.testing.assert_allclose(result.filling_factor, [covering, covering * (1 - 0.6**2)], rtol=1e-12)


def test_toomre_q_analytic(write_trajectory):
    rng = np.random.default_rng(4)
    positions = (rng.random((1, 2000, 3)) - 0.5) * [100.0, 100.0, 2.0]
    velocities = keplerian_velocities(positions)
    sigma_x = 2e-3
    velocities[..., 0] = sigma_x * np.where(np.arange(2000) % 2 == 0, 1.0, -1.0)  # rms sigma_x, zero mean
    path = write_trajectory(positions, 1.0, box_edges(100.0, 100.0), velocities=velocities, mass=800.0)
    result = ToomreQ(Trajectory(path)).run().results
    surface_density = 2000 * 800.0 / 100.0**2
    assert result.surface_density[0] == pytest.approx(surface_density)
    assert result.sigma_radial[0] == pytest.approx(sigma_x)
    assert result.toomre_q[0] == pytest.approx(sigma_x * OMEGA / (3.36 * 6.674e-11 * surface_density))
    assert result.toomre_wavelength[0] == pytest.approx(4 * np.pi**2 * 6.674e-11 * surface_density / OMEGA**2)
    assert toomre_wavelength(surface_density, OMEGA, 6.674e-11) == pytest.approx(result.toomre_wavelength[0])


def test_equilibrium_after_planted_transient():
    rng = np.random.default_rng(8)
    times = np.arange(200) * 10.0
    plateau_start = 60
    transient = np.where(np.arange(200) < plateau_start, 5.0 * (1 - np.arange(200) / plateau_start), 0.0)
    values = 1.0 + transient + 0.05 * rng.normal(size=200)
    result = EquilibriumDetector(times, values).run().results
    assert result.equilibrated
    assert plateau_start - 3 <= result.index <= plateau_start + 10
    assert result.mean == pytest.approx(1.0, abs=3 * 0.05 / np.sqrt(200 - result.index) + 0.01)
    rising = EquilibriumDetector(times, np.arange(200.0)).run().results
    assert not rising.equilibrated and rising.index == 100


def test_a_heating_series_with_an_early_bump_is_not_called_equilibrated():
    """Like a self-gravitating patch heating towards Q ~ 1: an early transient bump, then exponential growth."""
    rng = np.random.default_rng(3)
    times = np.linspace(0.0, 1.5, 31)
    values = np.exp(2.0 * times) * (1 + 0.08 * rng.normal(size=31)) + 2.0 * np.exp(-((times - 0.1) / 0.05) ** 2)
    result = EquilibriumDetector(times, values).run().results
    assert not result.equilibrated and result.drift > 0.5
    # slow heating (+30 % over the run) in 5 % noise: MSER keeps nearly every frame (d* = 4), the trend flags it,
    # and then the averages are over the second half, as the report says, not from frame 4
    slow = (1 + 0.2 * times) * (1 + 0.05 * np.random.default_rng(1).normal(size=31))
    heating = EquilibriumDetector(times, slow).run().results
    assert mser_truncation(slow) == 4 and not heating.equilibrated
    assert heating.index == 15 and heating.n_frames == 16
    stationary = EquilibriumDetector(times, 3.0 + 0.08 * rng.normal(size=31)).run().results
    assert stationary.equilibrated and abs(stationary.drift) < 0.1



def test_a_start_that_cools_and_then_heats_is_not_called_equilibrated():
    """A cold start's first orbit (the 0.32 Pa layer's shape): the settling bump decays, then wakes heat the layer
    steadily. One line through the whole U is flat within its scatter; its last half rises plainly."""
    times = np.arange(23) * 0.05  # orbits
    result = EquilibriumDetector(times, cool_then_heat(times, 0.01, 6)).run().results
    assert not result.equilibrated and result.drift > 0.3
    assert result.index == 11  # the second half, as for any series not in equilibrium

def test_tremaine_limit_matches_paper():
    """Eqs. 12-13 by hand: c = 7 Pa -> C = (7/120)^(4/3) Pa -> Delta_r = 100 km sqrt(C / 4e4 Pa) ~ 75 m."""
    stress = (7.0 / 120.0) ** (4.0 / 3.0)
    by_hand = 1e5 * np.sqrt(stress / 4e4)
    assert max_structure_size(7.0, 300.0, 1e8) == pytest.approx(by_hand, rel=1e-12)
    assert 70.0 < by_hand < 80.0 and 2.0 < max_structure_size(5e-2, 300.0, 1e8) < 4.0  # "a few to 100 m"
    result = TremaineLimit(cohesion=[0.05, 1.0, 7.0], bulk_density=500.0, orbital_radius=1.2e8).run().results
    np.testing.assert_allclose(tensile_stress_limit(result.max_size, 500.0, 1.2e8), result.tensile_stress)
    np.testing.assert_allclose(cohesion_from_stress(result.tensile_stress), [0.05, 1.0, 7.0], rtol=1e-12)
    # C scales as rho r^-3 Delta_r^2
    assert tensile_stress_limit(2e5, 600.0, 2e8) == pytest.approx(4e4 * 2 * 4 / 8)
