"""Independent direct-summation gravity for a shear-periodic sheet (periodic in X, Y with tilt, free in Z).

Shares no code with ringlmp. Forces on every particle are summed over the in-plane images of all particles,
weighted by a smooth window w(rho) = erfc((rho - R_mid) / s) / 2 of the horizontal distance rho from the receiving
particle; the remaining (1 - w) part of each image lattice is replaced by a uniform sheet of surface density m_j / A
at height z_j. That sheet has no in-plane force at the window's centre (symmetry) and pulls vertically with
    F_z = -G m_i (m_j / A) * 2 pi dz * int_0^inf (1 - w(rho)) rho / (rho^2 + dz^2)^(3/2) d rho,   dz = z_i - z_j.
For a window much wider than the lattice spacing the lattice-minus-continuum difference is exponentially small
(Poisson summation of a smooth function), so the result is the converged infinite sheared-lattice sum; as
R_mid -> inf the vertical part tends to the infinite-sheet field -2 pi G (m_j / A) sign(dz).
Units: SI (m, kg, N).
"""

from __future__ import annotations

import numpy as np
from scipy.special import erfc

G_NEWTON = 6.67430e-11  # m^3 kg^-1 s^-2


def _window(rho, r_mid, width):
    return 0.5 * erfc((rho - r_mid) / width)


def _far_sheet_factor(dz, r_mid, width):
    """2 pi dz int_0^inf (1 - w) rho (rho^2 + dz^2)^(-3/2) d rho for an array of dz (odd in dz)."""
    rho = np.linspace(0.0, r_mid + 12.0 * width, 20001)
    tail = 1.0 - _window(rho, r_mid, width)
    dz_grid = np.linspace(0.0, max(float(np.max(np.abs(dz))), 1e-9), 257)
    values = np.array([np.trapezoid(tail * rho / (rho**2 + d**2) ** 1.5, rho) * 2.0 * np.pi * d if d > 0 else 0.0
                       for d in dz_grid])
    # the integral beyond the grid: (1 - w) = 1 there, int rho^-2 = 1 / rho_end
    values += 2.0 * np.pi * dz_grid / np.sqrt(rho[-1] ** 2 + dz_grid**2)
    return np.sign(dz) * np.interp(np.abs(dz), dz_grid, values)


def _windowed_images(positions, masses, length_x, length_y, tilt_xy, r_mid_sides, width_sides, targets=None):
    """Every in-plane image shift: yields (dx, dy, dz, coeff) (T, N) with (dx, dy, dz) = x_j + shift - x_i and
    coeff = G m_i m_j w / r^3, so the force on i from that image of j is coeff (dx, dy, dz); then the window.
    The receiving particles i are those indexed by `targets` (default: all N)."""
    positions = np.asarray(positions, dtype=float)
    masses = np.asarray(masses, dtype=float)
    targets = np.arange(len(positions)) if targets is None else np.asarray(targets)
    side = max(length_x, length_y)
    r_mid, width = r_mid_sides * side, width_sides * side
    rho_max = r_mid + 6.0 * width
    a = np.array([length_x, 0.0])
    b = np.array([tilt_xy, length_y])
    # displacement j - i with the in-plane part reduced to the basic cell so |n| bounds are simple
    delta = positions[None, :, :] - positions[targets, None, :]
    frac_b = np.round(delta[..., 1] / length_y)
    delta[..., 0] -= frac_b * tilt_xy
    delta[..., 1] -= frac_b * length_y
    delta[..., 0] -= np.round(delta[..., 0] / length_x) * length_x
    mass_pair = G_NEWTON * masses[targets, None] * masses[None, :]
    itself = targets[:, None] == np.arange(len(positions))[None, :]
    n_b_max = int(np.ceil(rho_max / length_y)) + 2
    for k in range(-n_b_max, n_b_max + 1):
        shift_b = k * b
        n_a_max = int(np.ceil((rho_max + abs(shift_b[0])) / length_x)) + 2
        for j in range(-n_a_max, n_a_max + 1):
            shift = j * a + shift_b
            if np.hypot(*shift) > rho_max + 2.0 * side:
                continue
            dx = delta[..., 0] + shift[0]
            dy = delta[..., 1] + shift[1]
            dz = delta[..., 2]
            rho2 = dx * dx + dy * dy
            r2 = rho2 + dz * dz
            weight = _window(np.sqrt(rho2), r_mid, width)
            if j == 0 and k == 0:
                r2[itself] = np.inf
            yield dx, dy, dz, mass_pair * weight / (r2 * np.sqrt(r2))
    return r_mid, width


def sheet_forces(positions, masses, length_x, length_y, tilt_xy, r_mid_sides=7.0, width_sides=1.5, targets=None):
    """Gravitational forces (N, shape (T, 3)) on point masses in a shear-periodic, z-free sheet.

    positions (N, 3) in m (LAMMPS axes: lattice vectors (L_X, 0, 0) and (xy, L_Y, 0)), masses (N,) in kg;
    the window's centre and width are given in units of the larger side; the forces are those on the particles
    indexed by `targets` (default: all N), pulled by all N.
    """
    positions = np.asarray(positions, dtype=float)
    masses = np.asarray(masses, dtype=float)
    targets = np.arange(len(positions)) if targets is None else np.asarray(targets)
    forces = np.zeros((len(targets), 3))
    for dx, dy, dz, coeff in _windowed_images(positions, masses, length_x, length_y, tilt_xy, r_mid_sides,
                                               width_sides, targets):
        forces[:, 0] += np.sum(coeff * dx, axis=1)
        forces[:, 1] += np.sum(coeff * dy, axis=1)
        forces[:, 2] += np.sum(coeff * dz, axis=1)
    side = max(length_x, length_y)
    r_mid, width = r_mid_sides * side, width_sides * side
    mass_pair = G_NEWTON * masses[targets, None] * masses[None, :]
    dz_pairs = positions[targets, None, 2] - positions[None, :, 2]
    far = _far_sheet_factor(dz_pairs.ravel(), r_mid, width).reshape(dz_pairs.shape)
    forces[:, 2] -= np.sum(mass_pair / (length_x * length_y) * far, axis=1)
    return forces


def sheet_virial(positions, masses, length_x, length_y, tilt_xy, r_mid_sides=7.0, width_sides=1.5):
    """Gravitational virial W_ab = 1/2 sum_i sum_(j, images) (x_i - x_j - shift)_a F_b (N m, (3, 3), LAMMPS axes)
    of the same sheet; F the force on i from that image of j.

    Converged for the off-diagonal in-plane components (xy, yx, and xz, yz): the uniform sheet that replaces the
    far lattice adds nothing to them by symmetry. Its diagonal in-plane part is left out (not converged here).
    """
    virial = np.zeros((3, 3))
    for dx, dy, dz, coeff in _windowed_images(positions, masses, length_x, length_y, tilt_xy, r_mid_sides,
                                               width_sides):
        separation = (-dx, -dy, -dz)  # x_i - (x_j + shift)
        force = (coeff * dx, coeff * dy, coeff * dz)
        for a in range(3):
            for b in range(3):
                virial[a, b] += 0.5 * np.sum(separation[a] * force[b])
    return virial


def two_body_force(mass, separation):
    """Newton's attraction G m^2 / r^2 between two equal point masses, N."""
    return G_NEWTON * mass * mass / separation**2
