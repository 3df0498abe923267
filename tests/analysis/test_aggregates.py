"""Aggregates of touching particles: bodies built by hand (blocks of touching spheres, one across the sheared
radial boundary) with a known membership, extent and velocity field, against what the diagnostic finds; the linked
and touching definitions; a body made whole across the sheared boundary."""

from __future__ import annotations

import numpy as np
import pytest

from ring_synthetic import OMEGA, box_edges
from ringlmp.analysis import Aggregates
from ringlmp.analysis.aggregates import (aggregate_labels, contiguous_positions, labels_of_bonds, link_gap,
                                         nearest_images, occupied_extent, shear_of)
from ringlmp.io.h5md import Trajectory
from ringlmp.physics.lattice import ShearLattice
from ringlmp.physics.overlaps import contact_pairs

SPACING = 2.01  # centre distance of neighbours in a block of R = 1 m spheres: within the link gap, not touching


def block(corner_x, corner_y, nx, ny):
    """An nx x ny square block of spheres SPACING apart in x and y (z = 0), from (corner_x, corner_y)."""
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    return np.column_stack([corner_x + SPACING * i.ravel(), corner_y + SPACING * j.ravel(), np.zeros(i.size)])


def test_blocks_and_loners_are_told_apart():
    lattice = ShearLattice(100.0, 100.0, 0.0, 200.0)
    big, small = block(-40.0, -40.0, 10, 8), block(20.0, 20.0, 3, 3)
    loners = np.array([[0.0, 0.0, 0.0], [5.0, 5.0, 0.0], [0.0, 2.2, 0.0]])  # 2.2 m apart: beyond the link gap
    positions = np.vstack([small, loners, big])
    labels = aggregate_labels(positions, np.ones(len(positions)), lattice)
    assert np.all(labels[-80:] == 0) and np.all(labels[:9] == 1)  # largest first
    assert len(set(labels[9:12])) == 3 and not set(labels[9:12]) & {0, 1}


def test_a_body_across_the_sheared_radial_boundary_is_one_body_with_its_width():
    """A 12 x 6 block whose left 5 columns are wrapped to the other radial edge, at the sheared image."""
    lattice = ShearLattice(60.0, 80.0, 13.0, 200.0)
    positions = block(30.0 - 5 * SPACING + 0.5 * SPACING, 10.0, 12, 6)  # straddles x = L_x / 2 = 30 m
    x, y, _ = lattice.wrap(positions[:, 0], positions[:, 1])
    wrapped = np.column_stack([x, y, positions[:, 2]])
    assert 0 < (wrapped[:, 0] < 0).sum() < len(wrapped)  # part of it on the far side
    labels = aggregate_labels(wrapped, np.ones(len(wrapped)), lattice)
    assert np.all(labels == 0)
    # 12 columns of centres SPACING apart occupy about 12 bins of 2 m (the bins are 60 / 30 m)
    width = occupied_extent(wrapped[:, 0], lattice.length_radial, 2.0)
    assert 11 * 2.0 <= width <= 13 * 2.0
    # its azimuthal length at the image nearest its centre: 6 rows, not the wrapped part's 13 m shear offset more
    _, y_near, _ = nearest_images(wrapped, np.zeros_like(wrapped), lattice, OMEGA)
    assert 5 * 2.0 <= occupied_extent(y_near, lattice.length_azimuthal, 2.0) <= 7 * 2.0
    assert occupied_extent(wrapped[:, 1], lattice.length_azimuthal, 2.0) > 10 * 2.0  # not so in the rectangle


@pytest.mark.parametrize("slope", [-1.5, 0.0, 0.4])
def test_shear_across_a_body_across_the_boundary(slope):
    """v_y = slope Omega x in the unwrapped body; wrapped particles carry their image's shear velocity."""
    lattice = ShearLattice(60.0, 80.0, 13.0, 200.0)
    positions = block(22.0, -5.0, 8, 5)  # x from 22 to 36 m: past the edge at 30 m
    velocities = np.zeros_like(positions)
    velocities[:, 1] = slope * OMEGA * positions[:, 0]
    x, y, n_radial = lattice.wrap(positions[:, 0], positions[:, 1])
    velocities[:, 1] += 1.5 * OMEGA * lattice.length_radial * n_radial  # hill.image_velocity_shift
    wrapped = np.column_stack([x, y, positions[:, 2]])
    x_near, _, vy_near = nearest_images(wrapped, velocities, lattice, OMEGA)
    assert shear_of(x_near, vy_near, OMEGA) == pytest.approx(slope, abs=1e-9)


def test_diagnostic_over_frames(write_trajectory):
    """Frame 0: a block of 80 of 100 particles in Keplerian shear (and loners); frame 1: the block spread into
    loners. Share, extent and shear per frame, and the summary's means."""
    edges = box_edges(100.0, 100.0, 0.0)
    loners = np.column_stack([np.linspace(-45, 45, 20), np.full(20, 40.0), np.zeros(20)])  # 4.7 m apart
    together = np.vstack([block(-30.0, -30.0, 10, 8), loners])
    spread = np.vstack([np.column_stack([np.tile(np.linspace(-45, 45, 20), 4), np.repeat([-40.0, -20.0, 0.0, 20.0], 20),
                                         np.zeros(80)]), loners])
    path = write_trajectory(np.stack([together, spread]), 1.0, edges)
    aggregates = Aggregates(Trajectory(path)).run()
    r = aggregates.results
    np.testing.assert_allclose(r.largest_share, [0.8, 0.01])
    assert 9 * 2.0 <= r.largest_width[0] <= 11 * 2.0 and 7 * 2.0 <= r.largest_length[0] <= 9 * 2.0
    assert r.largest_shear[0] == pytest.approx(-1.5, abs=1e-9)  # write_trajectory's default: Keplerian shear
    assert np.isnan(r.largest_shear[1])  # one particle: no body to measure
    np.testing.assert_array_equal(r["count"], [1, 0])
    np.testing.assert_allclose(r.share_in_aggregates, [0.8, 0.0])
    summary = aggregates.summary()
    assert summary["largest_share"]["value"] == pytest.approx(0.405)
    assert summary["largest_shear"]["value"] == pytest.approx(-1.5)
    assert summary["percolates"]["value"] == 0.0


@pytest.mark.parametrize("spacing, n_linked, n_touching", [(2.01, 1, 48), (1.99, 1, 1)])
def test_linked_and_touching_bodies(spacing, n_linked, n_touching):
    """A 8 x 6 block of R = 1 m spheres across the sheared radial boundary: 2.01 m apart it is one linked body of
    non-touching spheres (48 bodies of one when only overlaps bond), 1.99 m apart one body by either definition."""
    lattice = ShearLattice(60.0, 80.0, 13.0, 200.0)
    i, j = np.meshgrid(np.arange(8), np.arange(6), indexing="ij")
    x, y, _ = lattice.wrap(25.0 + spacing * i.ravel(), 10.0 + spacing * j.ravel())
    positions = np.column_stack([x, y, np.zeros(x.size)])
    for definition, n_bodies in (("linked", n_linked), ("touching", n_touching)):
        labels = aggregate_labels(positions, np.ones(len(positions)), lattice, link_gap(definition))
        assert labels.max() + 1 == n_bodies


def test_a_body_definition_outside_the_table_is_refused(write_trajectory):
    path = write_trajectory(np.zeros((1, 3)), 1.0, box_edges(100.0, 100.0))
    with pytest.raises(ValueError, match="'linked', 'touching'"):
        Aggregates(Trajectory(path), definition="contact")
    assert Aggregates(Trajectory(path), definition="touching").run().summary()["link_gap"] == 0.0


def test_contiguous_positions_make_a_body_across_the_sheared_boundary_whole():
    """A 28.5 m x 7.6 m block (half the patch radially) and a 3-sphere bent chain, both wrapped across x = L_x / 2 and
    y = L_y / 2: their contiguous positions are the planted ones up to one lattice vector per body."""
    lattice = ShearLattice(60.0, 80.0, 13.0, 200.0)
    i, j = np.meshgrid(np.arange(16), np.arange(5), indexing="ij")
    planted = np.vstack([np.column_stack([15.0 + 1.9 * i.ravel(), 35.0 + 1.9 * j.ravel(), np.zeros(i.size)]),
                         [[-31.0, 0.0, 0.5], [-29.2, 0.4, 0.0], [-29.0, 2.2, -0.3]]])
    x, y, _ = lattice.wrap(planted[:, 0], planted[:, 1])
    wrapped = np.column_stack([x, y, planted[:, 2]])
    pairs, _ = contact_pairs(wrapped, np.ones(len(wrapped)), lattice)
    labels = labels_of_bonds(pairs, len(wrapped))
    assert labels.max() == 1
    whole = contiguous_positions(wrapped, pairs, labels, lattice)
    for body in (0, 1):
        shift = whole[labels == body] - planted[labels == body]
        np.testing.assert_allclose(shift, np.broadcast_to(shift[0], shift.shape), atol=1e-9)
        n_radial = shift[0, 0] / lattice.length_radial  # a lattice vector: (n L_x, -n s + k L_y, 0)
        k_azimuthal = (shift[0, 1] + n_radial * lattice.shear_offset) / lattice.length_azimuthal
        assert n_radial == pytest.approx(round(n_radial), abs=1e-9)
        assert k_azimuthal == pytest.approx(round(k_azimuthal), abs=1e-9) and shift[0, 2] == 0.0
