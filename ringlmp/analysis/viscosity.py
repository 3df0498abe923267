"""Shear viscosity of the patch, split by the source of the momentum flux (docs/analysis.md, "Viscosity").

Reads the per-frame observables viscosity_<part> (docs/h5md_layout.md): each is nu = P_xy / (1.5 Omega Sigma) of
the pressure tensor part averaged over the output interval ending at that frame (translational and collisional:
every contact step; gravitational: ~500 gravity evaluations per orbit, plan.schedule.gravity_virial_every). The
summary is the mean over the analysed (equilibrated) frames, with the standard error from 5 block (batch) means of
the frames' values, in m^2 s^-1 and in the units R^2 Omega and G^2 Sigma^2 / Omega^3 (Daisaka et al. 2001).
"""
from __future__ import annotations

import numpy as np

from ringlmp.physics.lattice import ShearLattice
from ringlmp.physics.viscosity import viscosity_unit_gravity, viscosity_unit_radius

from .base import AnalysisBase
from .equilibrium import batch_mean_error
from .figures import plot_viscosity

PARTS = ("translational", "collisional", "gravitational")
ERROR_METHOD = "standard error of the mean from 5 block (batch) means of the frames' interval means"


class Viscosity(AnalysisBase):
    """Viscosity parts over time. Results: ``time`` [s], ``translational``, ``collisional``, ``gravitational``,
    ``total`` [m2 s-1] per frame (NaN for frames that end no measured interval), ``unit_r2_omega`` and
    ``unit_gravity`` [m2 s-1]."""

    key = "viscosity"
    frames_used = "equilibrated"
    order = 45
    needs_mass = True
    columns = {f"nu_{part}_m2_s": (part, "value") for part in (*PARTS, "total")} | {
        "nu_total_error_m2_s": ("total", "error"),
        "nu_total_r2_omega": ("in_units_r2_omega", "total", "value"),
        "nu_total_g2_sigma2_omega3": ("in_units_g2_sigma2_omega3", "total", "value")}

    def run(self):
        """Read the observables of the selected frames (no particle data needed); return ``self``."""
        trajectory = self.trajectory
        self.results.time = trajectory.times
        for part in PARTS:
            self.results[part] = trajectory.observable(f"viscosity_{part}")
        self.results.total = sum(self.results[part] for part in PARTS)
        omega = trajectory.omega_orbit
        area = ShearLattice.from_edges(trajectory.box_edges(int(trajectory.frame_indices[0]))).area
        self.results.unit_r2_omega = viscosity_unit_radius(float(np.mean(trajectory.radius)), omega)
        self.results.unit_gravity = viscosity_unit_gravity(trajectory.gravitational_constant,
                                                           float(trajectory.mass.sum()) / area, omega)
        return self

    def summary(self) -> dict:
        measured = np.isfinite(self.results.total)
        out = {"n_frames": int(measured.sum()), "error_method": ERROR_METHOD,
               "averaging": "interval means over every contact step (gravitational: ~500 gravity steps per orbit)"}
        units = {"in_units_r2_omega": ("R2 Omega", self.results.unit_r2_omega),
                 "in_units_g2_sigma2_omega3": ("G2 Sigma2 Omega-3", self.results.unit_gravity)}
        for name, (unit_name, unit) in units.items():
            out[name] = {"unit_m2_s": unit}
        for part in (*PARTS, "total"):
            values = self.results[part][measured]
            value = float(values.mean()) if len(values) else None
            error = batch_mean_error(values) if len(values) > 1 else None
            out[part] = {"value": value, "error": error, "unit": "m2 s-1"}
            for name, (unit_name, unit) in units.items():
                out[name][part] = {"value": None if value is None else value / unit,
                                   "error": None if error is None else error / unit, "unit": unit_name}
        return out

    def figures(self, out_dir) -> dict[str, str]:
        if not np.isfinite(self.results.total).any():
            return {}
        name = "viscosity.png"
        plot_viscosity(self.results.time, {part: self.results[part] for part in PARTS}, self.trajectory.omega_orbit,
                       out_dir / name)
        return {"viscosity": name}
