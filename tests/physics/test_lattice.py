"""The sheared lattice's minimum image against a brute-force search over lattice vectors."""

import numpy as np

from ringlmp.physics.lattice import ShearLattice


def test_minimum_image_is_the_shortest_lattice_equivalent_displacement():
    rng = np.random.default_rng(11)
    for length_radial, length_azimuthal, offset in ((20.0, 24.0, 7.3), (40.0, 12.0, -5.9), (15.0, 60.0, 29.0)):
        lattice = ShearLattice(length_radial, length_azimuthal, offset)
        dx = rng.uniform(-3, 3, 500) * length_radial
        dy = rng.uniform(-3, 3, 500) * length_azimuthal
        got_dx, got_dy = lattice.minimum_image(dx, dy)
        e_radial = np.array([length_radial, -offset])
        e_azimuthal = np.array([0.0, length_azimuthal])
        shifts = np.array([i * e_radial + j * e_azimuthal for i in range(-6, 7) for j in range(-8, 9)])
        candidates = np.stack([dx, dy], axis=1)[:, None, :] + shifts[None, :, :]
        shortest = np.sqrt((candidates ** 2).sum(axis=2)).min(axis=1)
        np.testing.assert_allclose(np.hypot(got_dx, got_dy), shortest, rtol=1e-12)
        # the result is the displacement plus a lattice vector: integer coefficients
        n_radial = (got_dx - dx) / length_radial
        np.testing.assert_allclose(n_radial, np.round(n_radial), atol=1e-9)
        n_azimuthal = (got_dy - dy + np.round(n_radial) * offset) / length_azimuthal
        np.testing.assert_allclose(n_azimuthal, np.round(n_azimuthal), atol=1e-9)
