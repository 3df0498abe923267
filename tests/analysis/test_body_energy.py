"""Kinetic energy split by bodies: rigid blocks of touching spheres (rotating, translating, across the sheared radial
boundary), a block flowing with the Keplerian shear and a gas of loners, against the planted motion's energies;
the three parts add up to the total translational energy relative to the local shear in every case."""

from __future__ import annotations

import numpy as np
import pytest

from ring_synthetic import OMEGA, box_edges, keplerian_velocities
from ringlmp.analysis.body_energy import BodyEnergy, kinetic_energy_split
from ringlmp.analysis.energy import KineticEnergy
from ringlmp.io.h5md import Trajectory
from ringlmp.physics.hill import peculiar_velocities
from ringlmp.physics.lattice import ShearLattice

LATTICE = ShearLattice(60.0, 80.0, 13.0, 200.0)
EDGES = box_edges(60.0, 80.0, 13.0)
SPACING = 1.9  # centre distance of neighbours in a block of R = 1 m spheres: touching (overlap 0.1 m)


def block(nx, ny, nz):
    """Offsets [m] of an nx x ny x nz block of touching spheres about its geometric centre."""
    grid = np.stack(np.meshgrid(np.arange(nx), np.arange(ny), np.arange(nz), indexing="ij"), axis=-1).reshape(-1, 3)
    return SPACING * (grid - grid.mean(axis=0))


def rigid_motion(offsets, centre, spin, drift, mass):
    """A rigid body: positions centre + offsets [m] wrapped into the patch, velocities u(X) + drift + spin x d
    [m s-1] (X the mass centre, u the Keplerian shear there, d the offset from it) carried to the wrapped images."""
    positions = np.asarray(centre, dtype=float) + offsets
    mass_centre = mass @ positions / mass.sum()
    velocities = (np.array([0.0, -1.5 * OMEGA * mass_centre[0], 0.0]) + drift
                  + np.cross(spin, positions - mass_centre))
    return wrap(positions, velocities)


def wrap(positions, velocities):
    x, y, n_radial = LATTICE.wrap(positions[:, 0], positions[:, 1])
    velocities = velocities.copy()
    velocities[:, 1] += 1.5 * OMEGA * LATTICE.length_radial * n_radial  # hill.image_velocity_shift
    return np.column_stack([x, y, positions[:, 2]]), velocities


def split_of(write_trajectory, positions, velocities, mass, spins=None):
    """BodyEnergy's parts [J kg-1] of one frame and KineticEnergy's translational and total energy."""
    path = write_trajectory(positions, 1.0, EDGES, velocities=velocities, mass=mass, spins=spins)
    parts = BodyEnergy(Trajectory(path)).run().results
    energy = KineticEnergy(Trajectory(path)).run().results
    return {name: float(parts[name][0]) for name in BodyEnergy.PARTS}, energy.translational[0], energy.total[0]


def assert_parts_add_up(parts, translational):
    assert min(parts.values()) >= -1e-15 * translational
    assert parts["translation"] + parts["rotation"] + parts["internal"] == pytest.approx(translational, rel=1e-10)


@pytest.mark.parametrize("centre", [(0.0, 5.0, 0.0), (28.0, 37.0, 0.5)])  # inside; across both boundaries
def test_a_rigid_rotating_body_holds_its_energy_in_rotation(write_trajectory, centre):
    """A 6 x 5 x 2 block of unequal masses spinning at W (tilted, |W| ~ Omega) about its mass centre, which moves
    with the local shear: all the energy relative to the shear, 1/2 sum m |W x d - s(d)|^2, is rotation."""
    rng = np.random.default_rng(1)
    offsets = block(6, 5, 2)
    mass = rng.uniform(500.0, 1500.0, len(offsets))
    spin = OMEGA * np.array([0.3, -0.2, 1.1])
    positions, velocities = rigid_motion(offsets, centre, spin, np.zeros(3), mass)
    spins = np.broadcast_to(spin, positions.shape)
    parts, translational, total = split_of(write_trajectory, positions, velocities, mass, spins)
    d = offsets - mass @ offsets / mass.sum()
    relative_to_shear = np.cross(spin, d)
    relative_to_shear[:, 1] += 1.5 * OMEGA * d[:, 0]  # less the shear across the body, (0, -1.5 Omega d_x, 0)
    expected = 0.5 * np.sum(mass * np.sum(relative_to_shear**2, axis=1)) / mass.sum()
    assert parts["rotation"] == pytest.approx(expected, rel=1e-9)
    assert parts["translation"] == pytest.approx(0.0, abs=1e-12 * expected)
    assert parts["internal"] == pytest.approx(0.0, abs=1e-12 * expected)
    assert_parts_add_up(parts, translational)
    assert parts["spin"] == pytest.approx(0.5 * 0.4 * np.dot(spin, spin), rel=1e-9)  # 1/2 (2/5 m R^2) W^2 / m
    assert sum(parts.values()) == pytest.approx(total, rel=1e-10)


def test_the_fit_recovers_the_planted_rotation_and_no_shear():
    rng = np.random.default_rng(2)
    offsets = block(4, 4, 3)
    mass = rng.uniform(500.0, 1500.0, len(offsets))
    spin = OMEGA * np.array([-0.5, 0.1, 0.7])
    positions = offsets + [3.0, -2.0, 0.0]
    centre = mass @ positions / mass.sum()
    velocities = np.cross(spin, positions - centre) + [0.0, -1.5 * OMEGA * centre[0], 0.0]
    v_peculiar = peculiar_velocities(positions, velocities, OMEGA)
    split = kinetic_energy_split(positions, v_peculiar, mass, np.zeros(len(mass), dtype=int), OMEGA)
    np.testing.assert_allclose(split["body_spin"][0], spin, rtol=1e-9)
    assert split["body_shear_share"][0] == pytest.approx(0.0, abs=1e-9)


def test_a_translating_rigid_body(write_trajectory):
    """A non-rotating block drifting at V0 against the shear at its centre: translation 1/2 V0^2; it resists the
    shear across it, 1/2 sum m (1.5 Omega d_x)^2 / M, in rotation; nothing internal."""
    offsets = block(5, 4, 1)
    mass = np.full(len(offsets), 1000.0)
    drift = np.array([1e-3, -2e-3, 5e-4])
    positions, velocities = rigid_motion(offsets, (-10.0, 0.0, 0.0), np.zeros(3), drift, mass)
    parts, translational, _ = split_of(write_trajectory, positions, velocities, mass)
    assert parts["translation"] == pytest.approx(0.5 * np.dot(drift, drift), rel=1e-10)
    assert parts["rotation"] == pytest.approx(0.5 * np.mean((1.5 * OMEGA * offsets[:, 0]) ** 2), rel=1e-9)
    assert parts["internal"] == pytest.approx(0.0, abs=1e-12 * translational)
    assert_parts_add_up(parts, translational)


def test_an_azimuthal_row_translating_is_all_translation(write_trajectory):
    """A row along y has no radial extent, so no shear across it: a drifting row's energy is all translation."""
    offsets = np.column_stack([np.zeros(12), SPACING * np.arange(12), np.zeros(12)])
    mass = np.full(12, 1000.0)
    drift = np.array([2e-3, 1e-3, 0.0])
    positions, velocities = rigid_motion(offsets, (5.0, 30.0, 0.0), np.zeros(3), drift, mass)  # across y = L_y / 2
    parts, translational, _ = split_of(write_trajectory, positions, velocities, mass)
    assert parts["translation"] == pytest.approx(translational, rel=1e-12)
    assert parts["translation"] == pytest.approx(0.5 * np.dot(drift, drift), rel=1e-12)
    assert parts["rotation"] == pytest.approx(0.0, abs=1e-12 * translational)
    assert parts["internal"] == pytest.approx(0.0, abs=1e-12 * translational)


def test_a_body_flowing_with_the_shear_has_no_rotation(write_trajectory):
    """A block whose particles move with the Keplerian shear plus one drift V0: only translation, 1/2 V0^2."""
    offsets = block(6, 6, 1)
    drift = np.array([0.0, 1e-3, 0.0])
    positions = offsets + [27.0, 0.0, 0.0]  # across x = L_x / 2
    velocities = keplerian_velocities(positions, OMEGA) + drift
    positions, velocities = wrap(positions, velocities)
    parts, translational, _ = split_of(write_trajectory, positions, velocities, np.full(len(offsets), 1000.0))
    assert parts["translation"] == pytest.approx(0.5 * np.dot(drift, drift), rel=1e-10)
    assert parts["rotation"] == pytest.approx(0.0, abs=1e-10 * translational)
    assert parts["internal"] == pytest.approx(0.0, abs=1e-10 * translational)


def test_a_gas_of_loners_is_all_translation(write_trajectory):
    """Loners 5 m apart with random peculiar velocities: every particle is a body of one."""
    i, j = np.meshgrid(np.arange(11), np.arange(15), indexing="ij")
    positions = np.column_stack([-27.5 + 5.0 * i.ravel(), -37.5 + 5.0 * j.ravel(), np.zeros(i.size)])
    rng = np.random.default_rng(3)
    velocities = 1e-3 * rng.standard_normal(positions.shape)
    parts, translational, _ = split_of(write_trajectory, positions, velocities, rng.uniform(500, 1500, i.size))
    assert parts["translation"] == pytest.approx(translational, rel=1e-12)
    assert parts["rotation"] == pytest.approx(0.0, abs=1e-15 * translational)  # round-off of a centre
    assert parts["internal"] == pytest.approx(0.0, abs=1e-15 * translational)


def test_bodies_and_loners_with_random_motion_add_up(write_trajectory):
    """Two rigid bodies (one across the sheared boundary), each with random motion added, among loners: every part
    positive, the three summing to the translational total; the internal part holds most of the random motion."""
    rng = np.random.default_rng(4)
    first, second = block(5, 5, 2), block(4, 6, 1)
    mass_first, mass_second = rng.uniform(500, 1500, len(first)), rng.uniform(500, 1500, len(second))
    p1, v1 = rigid_motion(first, (-15.0, -20.0, 0.0), OMEGA * np.array([0.0, 0.0, -2.0]), np.zeros(3), mass_first)
    p2, v2 = rigid_motion(second, (29.0, 20.0, 0.0), OMEGA * np.array([0.1, 0.0, 0.5]), [1e-3, 0, 0], mass_second)
    loners = np.column_stack([np.linspace(-25.0, 25.0, 11), np.full(11, 10.0), np.zeros(11)])
    positions = np.vstack([p1, p2, loners])
    velocities = np.vstack([v1, v2, np.zeros((11, 3))]) + 2e-4 * rng.standard_normal((len(positions), 3))
    velocities[-11:, 1] -= 1.5 * OMEGA * loners[:, 0]
    mass = np.concatenate([mass_first, mass_second, np.full(11, 1000.0)])
    parts, translational, _ = split_of(write_trajectory, positions, velocities, mass)
    assert_parts_add_up(parts, translational)
    random_energy = 0.5 * 3 * (2e-4) ** 2  # per mass, of the added noise
    assert 0.5 * random_energy < parts["internal"] < random_energy
