"""Velocity dispersion tensor of peculiar velocities, and per-particle speed / radial-velocity maps (Figs 10-11)."""
from __future__ import annotations

import numpy as np

from ringlmp.physics.hill import peculiar_velocities
from ringlmp.physics.ring import dispersion_tensor

from .base import AnalysisBase, quantity
from .figures import plot_snapshot

PAPER_FAST_SPEED = 5.0e-3  # m s-1: Lu et al. (2018, Fig. 10) find no particle faster than 0.5 cm s-1 at low cohesion


class VelocityDispersion(AnalysisBase):
    """Velocity dispersion of v_pec = v - v_shear per frame.

    Results: ``time`` (F,) [s]; ``tensor`` (F, 3, 3) [m2 s-2] (mass-weighted, mean removed); ``sigma`` (F, 3)
    [m s-1] = sqrt of its diagonal; ``fast_fraction`` (F,): the fraction of particles with |v_pec| above
    PAPER_FAST_SPEED (the paper's Fig. 10 threshold); ``fastest`` (F,) [m s-1]: the largest |v_pec|; and for the last
    selected frame ``speed`` (N,) = |v_pec| and
    ``v_radial`` (N,) = v_x [m s-1] with ``positions_hill`` (N, 3) [m] for maps.
    """

    key = "velocity_dispersion"
    frames_used = "equilibrated"
    order = 20
    columns = {"sigma_x_m_s": ("sigma", "value", 0), "sigma_y_m_s": ("sigma", "value", 1),
               "sigma_z_m_s": ("sigma", "value", 2), "sigma_z_err_m_s": ("sigma", "error", 2),
               "fraction_faster_5mm_s": ("fast_fraction", "value")}

    def _prepare(self):
        self._tensors, self._fast, self._fastest = [], [], []

    def _single_frame(self, frame):
        v_peculiar = peculiar_velocities(frame.positions_hill, frame.velocities_hill, self.trajectory.omega_orbit)
        self._tensors.append(dispersion_tensor(v_peculiar, self.trajectory.mass))
        speed = np.linalg.norm(v_peculiar, axis=1)
        self._fast.append(np.mean(speed > PAPER_FAST_SPEED))
        self._fastest.append(speed.max())
        self._last = (frame.positions_hill, v_peculiar)

    def _conclude(self):
        self.results.tensor = np.array(self._tensors)
        self.results.sigma = np.sqrt(np.diagonal(self.results.tensor, axis1=1, axis2=2))
        self.results.fast_fraction = np.array(self._fast)
        self.results.fastest = np.array(self._fastest)
        positions_hill, v_peculiar = self._last
        self.results.positions_hill = positions_hill
        self.results.speed = np.linalg.norm(v_peculiar, axis=1)
        self.results.v_radial = v_peculiar[:, 0]

    def summary(self) -> dict:
        return {"tensor": quantity(self.results.tensor, "m2 s-2"), "sigma": quantity(self.results.sigma, "m s-1"),
                "fast_fraction": quantity(self.results.fast_fraction, "", threshold_m_s=PAPER_FAST_SPEED)}

    def figures(self, out_dir) -> dict[str, str]:
        last = self.trajectory[self.trajectory.n_frames - 1]
        names = {"speed_map": "speed_map.png", "radial_velocity_map": "radial_velocity_map.png"}
        plot_snapshot(self.results.positions_hill, self.trajectory.radius, last.box_edges_hill,
                      out_dir / names["speed_map"], colors=self.results.speed,
                      color_label="peculiar speed [m s$^{-1}$]", cmap="inferno")
        plot_snapshot(self.results.positions_hill, self.trajectory.radius, last.box_edges_hill,
                      out_dir / names["radial_velocity_map"], colors=self.results.v_radial,
                      color_label="$v_x$ [m s$^{-1}$]", cmap="coolwarm")
        return names
