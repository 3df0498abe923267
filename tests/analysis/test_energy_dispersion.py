"""Kinetic energy and velocity dispersion against analytic values and numpy references."""
import numpy as np
import pytest

from ring_synthetic import OMEGA, box_edges, keplerian_velocities
from ringlmp.analysis import KineticEnergy, Trajectory, VelocityDispersion


@pytest.fixture
def positions():
    rng = np.random.default_rng(5)
    return (rng.random((2, 400, 3)) - 0.5) * [300.0, 200.0, 8.0]


def test_pure_keplerian_shear_is_cold(write_trajectory, positions):
    path = write_trajectory(positions, 1.0, box_edges(300.0, 200.0, 40.0))
    energy = KineticEnergy(Trajectory(path)).run().results
    np.testing.assert_allclose(energy.total, 0.0, atol=1e-30)
    dispersion = VelocityDispersion(Trajectory(path)).run().results
    np.testing.assert_allclose(dispersion.tensor, 0.0, atol=1e-30)
    np.testing.assert_allclose(dispersion.speed, 0.0, atol=1e-15)
    np.testing.assert_allclose(dispersion.v_radial, 0.0, atol=1e-15)


def test_known_spins_give_known_rotational_energy(write_trajectory, positions):
    rng = np.random.default_rng(6)
    radius, mass = rng.uniform(0.5, 2.0, 400), rng.uniform(100.0, 900.0, 400)
    spin_rate = 1e-3  # rad s-1 about random axes
    axes = rng.normal(size=(400, 3))
    spins = spin_rate * axes / np.linalg.norm(axes, axis=1)[:, None]
    path = write_trajectory(positions, radius, box_edges(300.0, 200.0), spins=spins, mass=mass)
    energy = KineticEnergy(Trajectory(path)).run().results
    expected = np.sum(0.5 * 0.4 * mass * radius**2 * spin_rate**2) / mass.sum()
    np.testing.assert_allclose(energy.rotational, expected, rtol=1e-12)
    np.testing.assert_allclose(energy.translational, 0.0, atol=1e-30)
    # equal particles: rotational energy per mass is R^2 w^2 / 5
    path_equal = write_trajectory(positions, 1.5, box_edges(300.0, 200.0), spins=spins, name="equal.h5")
    np.testing.assert_allclose(KineticEnergy(Trajectory(path_equal)).run().results.rotational,
                               1.5**2 * spin_rate**2 / 5, rtol=1e-12)


def test_peculiar_dispersion_matches_numpy_covariance(write_trajectory, positions):
    rng = np.random.default_rng(7)
    covariance = np.array([[4.0, 1.0, 0.0], [1.0, 2.0, 0.3], [0.0, 0.3, 1.0]]) * 1e-6
    v_peculiar = rng.multivariate_normal([1e-4, 0, 0], covariance, size=(2, 400))
    velocities = keplerian_velocities(positions, OMEGA) + v_peculiar
    path = write_trajectory(positions, 1.0, box_edges(300.0, 200.0), velocities=velocities)
    result = VelocityDispersion(Trajectory(path)).run().results
    for f in range(2):
        np.testing.assert_allclose(result.tensor[f], np.cov(v_peculiar[f].T, bias=True), rtol=1e-10)
    np.testing.assert_allclose(result.speed, np.linalg.norm(v_peculiar[1], axis=1), rtol=1e-10)
    np.testing.assert_allclose(result.v_radial, v_peculiar[1, :, 0], rtol=1e-12)
    np.testing.assert_allclose(result.fastest, np.linalg.norm(v_peculiar, axis=2).max(axis=1), rtol=1e-10)
    energy = KineticEnergy(Trajectory(path)).run().results
    np.testing.assert_allclose(energy.translational, 0.5 * np.mean(np.sum(v_peculiar**2, axis=2), axis=1),
                               rtol=1e-12)


def test_fast_fraction_counts_peculiar_speeds_above_the_papers_half_centimetre_per_second(write_trajectory, positions):
    rng = np.random.default_rng(8)
    directions = rng.normal(size=(2, 400, 3))
    directions /= np.linalg.norm(directions, axis=2)[:, :, None]
    speeds = np.where(np.arange(400) < 100, 8e-3, 2e-3) * np.ones((2, 1))  # a quarter above 5 mm/s
    speeds[1, :300] = 6e-3  # three quarters in the second frame
    velocities = keplerian_velocities(positions, OMEGA) + directions * speeds[:, :, None]
    path = write_trajectory(positions, 1.0, box_edges(300.0, 200.0), velocities=velocities)
    np.testing.assert_allclose(VelocityDispersion(Trajectory(path)).run().results.fast_fraction, [0.25, 0.75])
