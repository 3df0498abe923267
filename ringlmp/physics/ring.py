"""Scales of a ring of spheres: masses, surface density, Toomre wavelength and Q, kinetic energy (SI units)."""

from __future__ import annotations

import math

import numpy as np

from ringlmp.physics.constants import SPHERE_INERTIA_FACTOR
from ringlmp.physics.hill import peculiar_velocities

TOOMRE_Q_COEFFICIENT = 3.36  # Q = sigma_x Omega / (3.36 G Sigma) for a collisional-particle (stellar-like) disk


def mean_sphere_volume(radius_cubed_mean):
    """4/3 pi <R^3>, m^3: the mean volume of spheres whose radii have third moment <R^3> (m^3)."""
    return 4.0 / 3.0 * math.pi * radius_cubed_mean


def sphere_volume(radius):
    """4/3 pi R^3, m^3; radius in m (scalar or array)."""
    return mean_sphere_volume(np.asarray(radius, dtype=float) ** 3)


def sphere_mass(radius, density):
    """4/3 pi R^3 rho, kg; radius in m, density in kg m^-3 (scalars or arrays)."""
    return sphere_volume(radius) * density


def particles_surface_density(masses, area: float) -> float:
    """Sigma = sum(m) / area, kg m^-2: what particles of masses m (kg) make on a patch of `area` (m^2)."""
    return float(np.sum(masses)) / area


def surface_density(tau_dyn: float, radius: float, density: float) -> float:
    """Sigma = tau_dyn (4/3) R rho of identical spheres at dynamical optical depth tau_dyn, kg m^-2."""
    return tau_dyn * 4.0 / 3.0 * radius * density


def toomre_wavelength(surface_density_, omega_orbit, gravitational_constant):
    """lambda_c = 4 pi^2 G Sigma / Omega^2 (paper Eq. 10), m; Sigma in kg m^-2, Omega in s^-1."""
    return 4.0 * math.pi**2 * gravitational_constant * surface_density_ / omega_orbit**2


def toomre_q(sigma_radial, omega_orbit, surface_density_, gravitational_constant):
    """Q = sigma_x Omega / (3.36 G Sigma); sigma_x in m/s."""
    return sigma_radial * omega_orbit / (TOOMRE_Q_COEFFICIENT * gravitational_constant * surface_density_)


def kinetic_energy_per_mass(positions_hill, velocities_hill, angular_velocities_hill, mass, radius, omega_orbit):
    """(translational, rotational) kinetic energy per unit mass, J kg^-1.

    translational = sum(1/2 m |v_pec|^2) / sum(m); rotational = sum(1/2 (2/5 m R^2) |w|^2) / sum(m).
    Inputs: (N, 3) arrays in m, m s^-1, rad s^-1; mass (N,) kg; radius (N,) m; omega_orbit s^-1.
    """
    v_peculiar = peculiar_velocities(positions_hill, velocities_hill, omega_orbit)
    total_mass = np.sum(mass)
    translational = 0.5 * np.sum(mass * np.sum(v_peculiar**2, axis=1)) / total_mass
    moment_of_inertia = SPHERE_INERTIA_FACTOR * mass * radius**2
    rotational = 0.5 * np.sum(moment_of_inertia * np.sum(np.asarray(angular_velocities_hill) ** 2, axis=1)) / total_mass
    return float(translational), float(rotational)


def dispersion_tensor(v_peculiar, mass):
    """Mass-weighted velocity dispersion tensor <v_i v_j> - <v_i><v_j>, m^2 s^-2; v_peculiar (N, 3), mass (N,)."""
    weights = np.asarray(mass, dtype=float) / np.sum(mass)
    mean = weights @ v_peculiar
    deviation = v_peculiar - mean
    return (deviation * weights[:, None]).T @ deviation


def hill_radius_ratio(mass_i, mass_j, radius_i, radius_j, planet_gm, orbit_radius, gravitational_constant):
    """r_h = R_Hill / (R_i + R_j) of a pair, R_Hill = ((m_i + m_j) / (3 M)) ^ (1/3) a (Salo et al. 2018).

    Masses in kg, radii and orbit radius a in m, planet_gm = G M in m^3 s^-2."""
    planet_mass = planet_gm / gravitational_constant
    hill = ((mass_i + mass_j) / (3.0 * planet_mass)) ** (1.0 / 3.0) * orbit_radius
    return hill / (radius_i + radius_j)
