"""The quantities a trajectory stores per frame under /observables (Hill frame, SI): energies and velocity
dispersions of the frame's particles, and pressure tensors and viscosities of the output interval ending at it."""

from __future__ import annotations

import numpy as np

from ringlmp.physics.hill import lammps_to_hill_tensor, peculiar_velocities
from ringlmp.physics.ring import kinetic_energy_per_mass
from ringlmp.physics.viscosity import viscosity_from_pressure


def frame_observables(positions_hill, velocities_hill, angular_velocities_hill, mass, radius, omega_orbit):
    """Energies per unit mass (J kg^-1: kinetic = translational + rotational) and the mass-weighted rms peculiar
    velocity per axis (velocity_dispersion, m s^-1) of one frame: (N, 3) positions in m, velocities in m s^-1,
    spins in rad s^-1; mass (N,) kg, radius (N,) m, omega_orbit s^-1."""
    translational, rotational = kinetic_energy_per_mass(positions_hill, velocities_hill, angular_velocities_hill,
                                                        mass, radius, omega_orbit)
    v_peculiar = peculiar_velocities(positions_hill, velocities_hill, omega_orbit)
    rms = np.sqrt(np.average(v_peculiar**2, axis=0, weights=mass))
    return {"kinetic_energy_per_mass": translational + rotational, "translational_energy_per_mass": translational,
            "rotational_energy_per_mass": rotational, "velocity_dispersion": rms}


def interval_observables(means_lammps: dict[str, np.ndarray], area: float, omega_orbit: float,
                         surface_density: float) -> dict[str, np.ndarray]:
    """Pressure tensors and viscosities of an output interval from fix ring/stress's interval means.

    means_lammps: {"translational" | "collisional" | "gravitational": (3, 3) sum (N m, LAMMPS axes)}; area in m^2
    (the patch's L_x L_y), omega_orbit in s^-1, surface_density in kg m^-2. Returns pressure_<part> (3, 3) in Hill
    axes (kg s^-2) and viscosity_<part> (m^2 s^-1)."""
    observables = {}
    for part, tensor in means_lammps.items():
        pressure = lammps_to_hill_tensor(tensor) / area
        observables[f"pressure_{part}"] = pressure
        observables[f"viscosity_{part}"] = viscosity_from_pressure(pressure, omega_orbit, surface_density)
    return observables
