"""Kinetic energy per unit mass (paper Fig. 8): translational (peculiar) plus rotational, I = 2/5 m R^2."""
from __future__ import annotations

import numpy as np

from ringlmp.physics.ring import kinetic_energy_per_mass

from .base import AnalysisBase
from .equilibrium import EquilibriumDetector, batch_mean_error
from .figures import plot_kinetic_energy



class KineticEnergy(AnalysisBase):
    """Time series of kinetic energy per unit mass.

    Results: ``time`` [s], ``translational``, ``rotational``, ``total`` [J kg-1], each shape (F,); and the
    equilibrium of the total (MSER): ``equilibrium_index`` (first equilibrated frame), ``equilibrium_time`` [s],
    ``equilibrated`` (False while the tail still drifts). The pipeline's equilibrated frames start there.
    """

    key = "kinetic_energy_per_mass"
    frames_used = "all"
    order = 10
    columns = {"kinetic_energy_total_j_kg": ("total", "value"),
               "kinetic_energy_total_err_j_kg": ("total", "error"),
               "kinetic_energy_translational_j_kg": ("translational", "value"),
               "kinetic_energy_rotational_j_kg": ("rotational", "value")}

    def _prepare(self):
        self._rows = []

    def _single_frame(self, frame):
        self._rows.append(kinetic_energy_per_mass(
            frame.positions_hill, frame.velocities_hill, frame.angular_velocities_hill,
            self.trajectory.mass, self.trajectory.radius, self.trajectory.omega_orbit))

    def _conclude(self):
        translational, rotational = np.array(self._rows).T
        times = self.trajectory.times
        self.results.translational = translational
        self.results.rotational = rotational
        self.results.total = translational + rotational
        equilibrium = EquilibriumDetector(times, self.results.total).run().results
        self.results.equilibrium_index = equilibrium.index
        self.results.equilibrium_time = equilibrium.time
        self.results.equilibrated = equilibrium.equilibrated

    def summary(self) -> dict:
        start = self.results.equilibrium_index
        return {name: {"value": float(np.mean(self.results[name][start:])),
                       "error": batch_mean_error(self.results[name][start:]), "unit": "J kg-1"}
                for name in ["total", "translational", "rotational"]}

    def figures(self, out_dir) -> dict[str, str]:
        name = "kinetic_energy.png"
        plot_kinetic_energy(self.results.time, self.results.total, self.results.translational,
                            self.results.rotational, self.trajectory.omega_orbit, out_dir / name,
                            self.results.equilibrium_time)
        return {"kinetic_energy": name}
