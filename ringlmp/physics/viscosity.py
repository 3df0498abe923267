"""Kinematic shear viscosity of a ring patch from its momentum-flux (pressure) tensor, Hill frame.

The vertically integrated pressure tensor P_ab (kg s^-2; a = direction of transport, b = momentum component) has a
translational part sum_i m_i v'_a v'_b / A (v' = v - v_shear), a collisional part sum_contacts x_ij,a F_ij,b / A
and a gravitational part sum_pairs x_ij,a F^grav_ij,b / A (x_ij = x_i - x_j, F_ij the force on i from j, A the
patch area). Keplerian shear dv_y/dx = -SHEAR_RATE Omega, so the Newtonian closure P_xy = -nu Sigma dv_y/dx gives
    nu = P_xy / (SHEAR_RATE Omega Sigma)          (m^2 s^-1),
the convention of Wisdom & Tremaine (1988), Salo (1991) and Daisaka et al. (2001).
"""

from __future__ import annotations

import numpy as np

from ringlmp.physics.constants import SHEAR_RATE

def viscosity_from_pressure(pressure_hill: np.ndarray, omega_orbit: float, surface_density: float) -> np.ndarray:
    """nu = P_xy / (SHEAR_RATE Omega Sigma), m^2 s^-1, of (..., 3, 3) Hill pressure tensors (kg s^-2); omega_orbit
    in s^-1, surface_density in kg m^-2."""
    return np.asarray(pressure_hill, dtype=float)[..., 0, 1] / (SHEAR_RATE * omega_orbit * surface_density)


def viscosity_unit_radius(radius: float, omega_orbit: float) -> float:
    """R^2 Omega, m^2 s^-1 (particle radius R in m): the unit of non-gravitating ring viscosities."""
    return radius**2 * omega_orbit


def viscosity_unit_gravity(gravitational_constant: float, surface_density: float, omega_orbit: float) -> float:
    """G^2 Sigma^2 / Omega^3, m^2 s^-1: the unit of Daisaka et al. (2001) for self-gravitating rings."""
    return gravitational_constant**2 * surface_density**2 / omega_orbit**3
