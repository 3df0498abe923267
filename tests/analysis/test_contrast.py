"""Surface-density contrast on lambda_c / 8 cells against the Poisson noise of a uniform layer and a planted wave."""
import h5py
import numpy as np
import pytest

from ring_synthetic import OMEGA, box_edges, sample_wave
from ringlmp.analysis import ShearLattice, SurfaceDensityContrast, Trajectory
from ringlmp.analysis.contrast import lattice_cell_counts, poisson_contrast, surface_density_contrast

G = 6.674e-11


def test_a_uniform_layer_has_its_poisson_contrast():
    """Randomly placed particles of unequal masses: the cell masses' relative rms is sqrt(n_cells sum m^2) / sum m
    (to the sampling error of the rms over 400 cells, ~1/sqrt(2 * 400) = 3.5 %)."""
    rng = np.random.default_rng(3)
    lattice = ShearLattice(200.0, 200.0, 37.0)
    positions = np.column_stack([(rng.random((40000, 2)) - 0.5) * 200.0, np.zeros(40000)])
    mass = rng.uniform(100.0, 900.0, 40000)
    measured = np.mean([surface_density_contrast(np.column_stack([(rng.random((40000, 2)) - 0.5) * 200.0,
                                                                   np.zeros(40000)]), mass, lattice, (20, 20))
                        for _ in range(8)] + [surface_density_contrast(positions, mass, lattice, (20, 20))])
    assert measured == pytest.approx(poisson_contrast(mass, 400), rel=0.03)


def test_a_planted_wave_adds_its_smoothed_rms_in_quadrature(write_trajectory):
    """n0 (1 + A cos kx) with lambda = 8 cells radially: the cells keep W = sinc(1/8) of the wave, so the contrast is
    sqrt((A W)^2 / 2 + Poisson^2), with lambda_c / 8 cells from the trajectory's own surface density."""
    rng = np.random.default_rng(7)
    n, mass, amplitude = 60000, 500.0, 0.6
    # the patch is sized so that L = 2 lambda_c with Sigma = M / L^2: the cell, lambda_c / 8, is 1/16 of it
    length = (2 * 4 * np.pi**2 * G * n * mass / OMEGA**2) ** (1 / 3)
    lambda_c = 4 * np.pi**2 * G * (n * mass / length**2) / OMEGA**2
    assert lambda_c == pytest.approx(length / 2)
    lattice = ShearLattice(length, length, 0.25 * length)
    k_x = 2 * np.pi / (lambda_c / 8 * 8)  # a radial wave of wavelength 8 cells, periodic on the lattice
    positions = sample_wave(rng, n, lattice, k_x, 0.0, amplitude=amplitude)
    path = write_trajectory(positions, 1.0, box_edges(length, length, 0.25 * length), mass=mass)
    result = SurfaceDensityContrast(Trajectory(path)).run().results
    cells = lattice_cell_counts(lattice, result.cell_m[0])
    assert cells == (16, 16) and result.cell_m[0] == pytest.approx(lambda_c / 8)
    smoothing = np.sinc(1 / 8)
    expected = np.hypot(amplitude * smoothing / np.sqrt(2), poisson_contrast(np.full(n, mass), 256))
    assert result.poisson_contrast[0] == pytest.approx(1 / np.sqrt(n / 256))
    assert result.contrast[0] == pytest.approx(expected, rel=0.04)


def test_without_masses_the_cell_must_be_given(write_trajectory):
    """A trajectory from another code may carry no masses: no surface density, so no lambda_c."""
    path = write_trajectory(np.zeros((10, 3)), 1.0, box_edges(50.0, 50.0, 0.0))
    with h5py.File(path, "a") as handle:
        del handle["particles/ring/mass"]
    with pytest.raises(ValueError, match="cell_m"):
        SurfaceDensityContrast(Trajectory(path))
    assert SurfaceDensityContrast(Trajectory(path), cell_m=5.0).run().results.contrast[0] == pytest.approx(
        np.sqrt(99.0))  # all ten particles in one of 100 cells
