"""Surface-density contrast: the rms of Sigma_cell / <Sigma> - 1 over cells of a fraction of the Toomre wavelength.

The mass is binned on the shear-periodic lattice of the patch (wakes.lattice_cell_masses) in n_a x n_b cells of
side ~lambda_c / ``cells_per_toomre`` (default 8, so a wake of wavelength ~0.5 lambda_c spans 4 cells). A uniform layer's contrast is
its Poisson noise, sqrt(n_cells sum m^2) / sum m (``poisson_contrast``: 1 / sqrt(particles per cell) for equal
masses); a wave Sigma = <Sigma> (1 + A cos k.r) adds A W / sqrt(2) in quadrature, W the cells' smoothing of the
wave (sinc of the cell width over the wavelength per axis). Self-gravity wakes give 0.5-1 on lambda_c / 8.
"""
from __future__ import annotations

import numpy as np

from .base import AnalysisBase, quantity
from .wakes import lattice_cell_masses
from ringlmp.physics.lattice import ShearLattice
from ringlmp.physics.ring import toomre_wavelength

CELLS_PER_TOOMRE = 8  # cells per Toomre wavelength


def lattice_cell_counts(lattice: ShearLattice, cell_m: float) -> tuple[int, int]:
    """(n_a, n_b): cells per lattice axis whose side is nearest `cell_m` [m] (at least 1)."""
    return (max(1, round(lattice.length_radial / cell_m)), max(1, round(lattice.length_azimuthal / cell_m)))


def surface_density_contrast(positions_hill, mass, lattice: ShearLattice, cells: tuple[int, int]) -> float:
    """rms over the lattice's n_a x n_b cells of (cell mass / mean cell mass - 1); positions [m], mass [kg]."""
    cell_mass = lattice_cell_masses(positions_hill, mass, lattice, cells)
    return float(np.sqrt(np.mean(np.square(cell_mass / cell_mass.mean() - 1.0))))


def poisson_contrast(mass, n_cells: int) -> float:
    """The contrast of randomly placed particles of masses `mass` [kg] in `n_cells` equal cells."""
    mass = np.asarray(mass, dtype=float)
    return float(np.sqrt(n_cells * np.sum(mass**2)) / mass.sum())


class SurfaceDensityContrast(AnalysisBase):
    """rms surface-density contrast on cells of ~lambda_c / cells_per_toomre per frame.

    Parameters
    ----------
    trajectory, frames : see :class:`AnalysisBase`
    cells_per_toomre : cells per Toomre wavelength lambda_c = 4 pi^2 G Sigma / Omega^2 (default 8)
    cell_m : cell side [m] instead (needed when the trajectory has no masses)

    Results, each (F,): ``time`` [s], ``contrast``, ``poisson_contrast`` (a uniform layer's, the noise floor),
    ``cell_m`` [m] (the side asked for; the cells fit the patch's lattice exactly).
    """

    key = "density_contrast"
    order = 72
    columns = {"density_contrast": ("contrast", "value"), "density_contrast_poisson": ("poisson_contrast", "value")}

    def __init__(self, trajectory, frames=None, cells_per_toomre=CELLS_PER_TOOMRE, cell_m=None):
        super().__init__(trajectory, frames)
        if cell_m is None and not self.trajectory.has_mass:
            raise ValueError("SurfaceDensityContrast: the trajectory has no masses, so no Toomre wavelength: give "
                             "cell_m (the cell side in m)")
        self.cells_per_toomre, self.cell_m = float(cells_per_toomre), cell_m

    def _prepare(self):
        self._rows = []

    def _single_frame(self, frame):
        cell_m = self.cell_m
        if cell_m is None:
            cell_m = toomre_wavelength(self.trajectory.surface_density(frame), self.trajectory.omega_orbit,
                                       self.trajectory.gravitational_constant) / self.cells_per_toomre
        cells = lattice_cell_counts(frame.lattice, cell_m)
        self._rows.append((surface_density_contrast(frame.positions_hill, self.trajectory.mass, frame.lattice, cells),
                           poisson_contrast(self.trajectory.mass, cells[0] * cells[1]), cell_m))

    def _conclude(self):
        for name, column in zip(["contrast", "poisson_contrast", "cell_m"], np.array(self._rows).T):
            self.results[name] = column

    def summary(self) -> dict:
        return {"contrast": quantity(self.results.contrast, ""),
                "poisson_contrast": quantity(self.results.poisson_contrast, ""),
                "cell_m": quantity(self.results.cell_m, "m")}
