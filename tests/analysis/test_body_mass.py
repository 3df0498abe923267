"""Body mass function: planted blocks of touching spheres (sizes, a body across the sheared radial boundary, a
radial row spanning the patch) and masses giving a chosen Toomre wavelength, against what the diagnostic finds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ring_synthetic import OMEGA, box_edges
from ringlmp.analysis.body_mass import BodyMassFunction
from ringlmp.io.h5md import Trajectory
from ringlmp.physics.lattice import ShearLattice

G = 6.674e-11  # m3 kg-1 s-2, as the write_trajectory fixture records
LENGTH = 100.0  # m, L_x = L_y
SHEAR_OFFSET = 17.0  # m
TOOMRE_WAVELENGTH = 50.0  # m: the patch holds (100 / 50)^2 = 4 Toomre areas
SPACING = 1.9  # centre distance in a row of R = 1 m spheres: touching


def touching_block(corner_x, corner_y, nx, ny):
    i, j = np.meshgrid(np.arange(nx), np.arange(ny), indexing="ij")
    return np.column_stack([corner_x + SPACING * i.ravel(), corner_y + SPACING * j.ravel(), np.zeros(i.size)])


def results_of(write_trajectory, frames):
    """BodyMassFunction over frames of equal particle count, each particle's mass set for TOOMRE_WAVELENGTH."""
    n = len(frames[0])
    lattice = ShearLattice(LENGTH, LENGTH, SHEAR_OFFSET)
    wrapped = []
    for positions in frames:
        x, y, _ = lattice.wrap(positions[:, 0], positions[:, 1])
        wrapped.append(np.column_stack([x, y, positions[:, 2]]))
    surface_density = TOOMRE_WAVELENGTH * OMEGA**2 / (4 * math.pi**2 * G)  # lambda_c = 4 pi^2 G Sigma / Omega^2
    path = write_trajectory(np.stack(wrapped), 1.0, box_edges(LENGTH, LENGTH, SHEAR_OFFSET),
                            mass=surface_density * LENGTH**2 / n, times=np.arange(len(frames)) * 100.0)
    return BodyMassFunction(Trajectory(path)).run().results


def loners(n, y):
    return np.column_stack([np.linspace(-47.5, 47.5, n), np.full(n, y), np.zeros(n)])


def test_shares_counts_per_toomre_area_and_width(write_trajectory):
    """Frame 0: bodies of 72 (12 x 6, across x = L_x / 2), 60 and 40 touching spheres and 28 loners 3.5 m apart:
    share 72 / 200, 2 bodies of >= 50 in 4 lambda_c^2, the largest 12 columns wide. Frame 1: a radial row of 53
    touching spheres 98.8 m long, 16 of them wrapped across the sheared boundary, and 147 loners: width L_x, 1 body
    in 4 lambda_c^2."""
    first = np.vstack([touching_block(40.0, 20.0, 12, 6), touching_block(-40.0, -40.0, 10, 6),
                       touching_block(0.0, 0.0, 8, 5), loners(28, -10.0)])
    second = np.vstack([np.column_stack([-20.0 + SPACING * np.arange(53), np.full(53, 30.0), np.zeros(53)]),
                        loners(49, -40.0), loners(49, -20.0), loners(49, 0.0)])
    r = results_of(write_trajectory, [first, second])
    np.testing.assert_allclose(r.largest_share, [72 / 200, 53 / 200])
    np.testing.assert_allclose(r.toomre_wavelength, TOOMRE_WAVELENGTH, rtol=1e-12)
    np.testing.assert_allclose(r.large_per_toomre_area, [2 / 4, 1 / 4], rtol=1e-12)
    # 12 columns of centres 1.9 m apart occupy 11-12 bins of 2 m; the 98.8 m row all 50 of them
    assert 11 * 2.0 / LENGTH <= r.largest_width_share[0] <= 12 * 2.0 / LENGTH
    assert r.largest_width_share[1] == pytest.approx(1.0)


def test_an_azimuthal_body_is_one_bin_wide(write_trajectory):
    """A row of 52 touching spheres along y (round the patch azimuthally): one 2 m bin of L_x."""
    row = np.column_stack([np.full(52, 10.3), -49.0 + SPACING * np.arange(52), np.zeros(52)])
    r = results_of(write_trajectory, [np.vstack([row, loners(20, 30.3)])])
    assert r.largest_share[0] == pytest.approx(52 / 72)
    assert r.largest_width_share[0] == pytest.approx(2.0 / LENGTH)
