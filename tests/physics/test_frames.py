"""Hill <-> LAMMPS axes: exact round trip and the physics of the map."""

import numpy as np

from ringlmp.physics.hill import (hill_box_edges, hill_to_lammps, lammps_to_hill, lammps_to_hill_images,
                                  lammps_to_hill_tensor, lattice_steps, nearest_image_counts, shear_velocity_hill,
                                  wrap_azimuthal, wrap_into_patch)


def test_round_trip_is_exact_for_positions_velocities_spins():
    rng = np.random.default_rng(3)
    vectors = rng.normal(size=(1000, 3)) * np.array([1e3, 1e-3, 1e2])
    np.testing.assert_array_equal(lammps_to_hill(hill_to_lammps(vectors)), vectors)
    np.testing.assert_array_equal(hill_to_lammps(lammps_to_hill(vectors)), vectors)


def test_map_is_a_proper_rotation_so_cross_products_map_too():
    rng = np.random.default_rng(4)
    r, f = rng.normal(size=(2, 50, 3))
    torque_hill = np.cross(r, f)
    np.testing.assert_allclose(hill_to_lammps(torque_hill), np.cross(hill_to_lammps(r), hill_to_lammps(f)),
                               atol=1e-14)


def test_shear_flow_points_along_lammps_x():
    omega = 2e-4
    positions = np.array([[10.0, 3.0, 0.0], [-5.0, 1.0, 2.0]])
    flow_lammps = hill_to_lammps(shear_velocity_hill(positions, omega))
    np.testing.assert_allclose(flow_lammps[:, 0], 1.5 * omega * hill_to_lammps(positions)[:, 1])
    np.testing.assert_array_equal(flow_lammps[:, 1:], 0.0)


def test_box_edges_are_the_lammps_lattice_in_hill_axes():
    lx_lmp, ly_lmp, lz, xy = 60.0, 40.0, 10.0, 7.0
    lammps_lattice = np.array([[lx_lmp, 0, 0], [xy, ly_lmp, 0], [0, 0, lz]])
    edges = hill_box_edges(lx_lmp, ly_lmp, lz, xy)
    # the radial edge is minus LAMMPS's b vector; the azimuthal edge is LAMMPS's a vector
    np.testing.assert_allclose(edges[0], -lammps_to_hill(lammps_lattice[1]))
    np.testing.assert_allclose(edges[1], lammps_to_hill(lammps_lattice[0]))


def test_wrap_azimuthal_keeps_positions_in_the_rectangle():
    positions = np.array([[1.0, 31.0, 0.0], [2.0, -30.0, 0.0], [0.0, 29.0, 1.0]])
    wrapped = wrap_azimuthal(positions, 60.0)
    np.testing.assert_allclose(wrapped[:, 1], [-29.0, -30.0, 29.0])
    np.testing.assert_array_equal(wrapped[:, [0, 2]], positions[:, [0, 2]])


def test_wrap_into_patch_uses_the_sheared_lattice_and_the_image_shear_flow():
    omega, length_x, length_y, offset = 2e-4, 40.0, 60.0, 7.0
    edges = np.array([[length_x, offset, 0.0], [0.0, length_y, 0.0], [0.0, 0.0, 10.0]])
    positions = np.array([[21.0, 0.0, 0.0], [-20.5, 29.0, 1.0], [3.0, -2.0, 0.0]])
    velocities = shear_velocity_hill(positions, omega)  # on circular orbits in their own image
    wrapped, new_velocities = wrap_into_patch(positions, velocities, edges, omega)
    np.testing.assert_allclose(wrapped[:, 0], [-19.0, 19.5, 3.0])
    np.testing.assert_allclose(wrapped[:, 1], [0.0 - offset, (29.0 + offset + 30.0) % 60.0 - 30.0, -2.0])
    # after the move each is still on the circular orbit of its new position
    np.testing.assert_allclose(new_velocities, shear_velocity_hill(wrapped, omega), atol=1e-15)


def test_tensors_map_as_the_outer_products_of_mapped_vectors():
    rng = np.random.default_rng(5)
    a, b = rng.normal(size=(2, 20, 3))
    tensors = np.einsum("ni,nj->nij", a, b)  # a pressure tensor is a sum of such products
    expected = np.einsum("ni,nj->nij", lammps_to_hill(a), lammps_to_hill(b))
    np.testing.assert_allclose(lammps_to_hill_tensor(tensors), expected, atol=1e-14)


def test_lammps_image_flags_in_hill_axes_unwrap_with_the_hill_edges():
    rng = np.random.default_rng(5)
    lx_lmp, ly_lmp, lz, xy = 60.0, 40.0, 10.0, -13.0
    lammps_lattice = np.array([[lx_lmp, 0, 0], [xy, ly_lmp, 0], [0, 0, lz]])
    positions_lammps = rng.normal(size=(20, 3)) * 10.0
    flags = rng.integers(-5, 6, size=(20, 3))
    unwrapped_lammps = positions_lammps + flags @ lammps_lattice  # LAMMPS's own rule: x + ix a + iy b + iz c
    images = lammps_to_hill_images(flags)
    assert images.dtype == np.int64
    np.testing.assert_allclose(lammps_to_hill(positions_lammps) + images @ hill_box_edges(lx_lmp, ly_lmp, lz, xy),
                               lammps_to_hill(unwrapped_lammps), atol=1e-12)


def test_lattice_steps_count_the_lattice_vectors_wrap_into_patch_took():
    omega, edges = 2e-4, np.array([[40.0, 7.0, 0.0], [0.0, 60.0, 0.0], [0.0, 0.0, 10.0]])
    positions = np.array([[21.0, 0.0, 0.0], [-20.5, 29.0, 1.0], [3.0, -2.0, 0.0], [101.0, -95.0, 0.0]])
    wrapped, _ = wrap_into_patch(positions, shear_velocity_hill(positions, omega), edges, omega)
    steps = lattice_steps(wrapped, positions, edges)
    np.testing.assert_allclose(wrapped + steps @ edges, positions, atol=1e-12)
    np.testing.assert_array_equal(steps[:, 0], [1, -1, 0, 3])


def test_image_counts_kept_modulo_a_period_are_taken_nearest_the_previous_frame():
    period = 1024
    true_counts = np.array([[0, 511, 0], [-3, 512, 0], [2, -1500, 1]])
    stored = (true_counts + period // 2) % period - period // 2  # LAMMPS's 10-bit flags
    previous = true_counts - np.array([[0, 1, 0], [1, 2, 0], [0, -1, 0]])
    np.testing.assert_array_equal(nearest_image_counts(stored, previous, period), true_counts)
