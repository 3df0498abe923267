"""Body mass function per frame: the largest body's share of the particles, the large bodies per Toomre area and
the largest body's radial width in units of L_x.

Bodies as in aggregates.py (default "touching"). Large bodies hold at least aggregates.MIN_MEMBERS particles; their
count per lambda_c^2 is count lambda_c^2 / (L_x L_y) with lambda_c = 4 pi^2 G Sigma / Omega^2 of the frame (Sigma the
total mass over L_x L_y). The width is aggregates.occupied_extent over x: radial images lie L_x apart in x at every
shear offset (the offset moves them in y only), so x on a circle of length L_x measures a body across the sheared
radial boundary whole; the occupied bins of LINK_BIN_RADII mean radii, over L_x, reach 1 for a body spanning the
patch radially.
"""
from __future__ import annotations

import numpy as np

from ringlmp.physics.lattice import ShearLattice
from ringlmp.physics.ring import toomre_wavelength

from .aggregates import LINK_BIN_RADII, MIN_MEMBERS, aggregate_labels, link_gap, occupied_extent
from .base import AnalysisBase


def body_mass_function(labels, x_hill, lattice: ShearLattice, toomre_wavelength_m: float, bin_width: float) -> dict:
    """``largest_share`` (particles of the largest body / all), ``large_per_toomre_area`` (bodies of >= MIN_MEMBERS
    particles per lambda_c^2) and ``largest_width_share`` (radial width / L_x) of one frame.

    labels (N,) body of each particle, largest first (aggregates.labels_of_bonds); x_hill (N,) radial positions [m];
    toomre_wavelength_m lambda_c [m] (nan: unknown); bin_width [m] of the occupied radial extent."""
    sizes = np.bincount(labels)
    n_large = int(np.count_nonzero(sizes >= MIN_MEMBERS))
    width = occupied_extent(np.asarray(x_hill)[labels == 0], lattice.length_radial, bin_width)
    return {"largest_share": sizes[0] / len(labels),
            "large_per_toomre_area": n_large * toomre_wavelength_m**2 / lattice.area,
            "largest_width_share": width / lattice.length_radial}


class BodyMassFunction(AnalysisBase):
    """Per frame: the largest body's share of the particles, the bodies of >= MIN_MEMBERS particles per lambda_c^2
    and the largest body's radial width / L_x (module notes).

    definition: what bonds a body, one of aggregates.BODY_DEFINITIONS (default "touching": overlapping pairs).

    Results, each (F,): ``time`` [s], ``largest_share``, ``large_per_toomre_area`` [per lambda_c^2; nan for a file
    without masses], ``largest_width_share`` [L_x], ``toomre_wavelength`` [m].
    """

    NAMES = ("largest_share", "large_per_toomre_area", "largest_width_share", "toomre_wavelength")

    def __init__(self, trajectory, frames=None, definition: str = "touching"):
        super().__init__(trajectory, frames)
        self.gap = link_gap(definition)
        self.definition = definition

    def _prepare(self):
        self._rows = []

    def _single_frame(self, frame):
        traj = self.trajectory
        wavelength = (toomre_wavelength(traj.surface_density(frame), traj.omega_orbit, traj.gravitational_constant)
                      if traj.has_mass else float("nan"))
        labels = aggregate_labels(frame.positions_hill, traj.radius, frame.lattice, self.gap)
        bodies = body_mass_function(labels, frame.positions_hill[:, 0], frame.lattice, wavelength,
                                    LINK_BIN_RADII * float(np.mean(traj.radius)))
        self._rows.append([bodies[name] for name in self.NAMES[:-1]] + [wavelength])

    def _conclude(self):
        columns = np.array(self._rows, dtype=float).reshape(-1, len(self.NAMES)).T
        for name, column in zip(self.NAMES, columns):
            self.results[name] = column
