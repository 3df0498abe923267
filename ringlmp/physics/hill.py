"""Hill-frame kinematics of the shearing sheet and the map to LAMMPS's axes.

User-facing Hill frame: x radial outward, y orbital direction, z up. LAMMPS needs the shear flow along its X axis
(tilt factors are xy, xz, yz only), so inside LAMMPS we use the rotation about z by -90 degrees:
    X = y_hill,  Y = -x_hill,  Z = z_hill.
A proper rotation keeps handedness, so the same map applies to positions, velocities, spins and torques.
In LAMMPS axes the Keplerian shear flow is V_X = +SHEAR_RATE Omega Y.
"""

from __future__ import annotations

import math

import numpy as np

from ringlmp.physics.constants import SHEAR_RATE


def orbital_frequency(gm: float, orbit_radius: float) -> float:
    """Keplerian Omega = sqrt(GM / r^3), s^-1; gm in m^3 s^-2, orbit_radius in m."""
    return math.sqrt(gm / orbit_radius**3)


def orbit_radius_of(omega_orbit: float, gm: float) -> float:
    """Keplerian orbital radius r = (GM / Omega^2)^(1/3), m; omega_orbit in s^-1, gm in m^3 s^-2."""
    return (gm / omega_orbit**2) ** (1.0 / 3.0)


def hill_to_lammps(vectors_hill: np.ndarray) -> np.ndarray:
    """(..., 3) Hill-frame vectors (positions m, velocities m/s, spins rad/s) -> LAMMPS axes."""
    vectors_hill = np.asarray(vectors_hill, dtype=float)
    out = np.empty_like(vectors_hill)
    out[..., 0] = vectors_hill[..., 1]
    out[..., 1] = -vectors_hill[..., 0]
    out[..., 2] = vectors_hill[..., 2]
    return out


def lammps_to_hill(vectors_lammps: np.ndarray) -> np.ndarray:
    """(..., 3) LAMMPS-axes vectors -> Hill frame (inverse of hill_to_lammps)."""
    vectors_lammps = np.asarray(vectors_lammps, dtype=float)
    out = np.empty_like(vectors_lammps)
    out[..., 0] = -vectors_lammps[..., 1]
    out[..., 1] = vectors_lammps[..., 0]
    out[..., 2] = vectors_lammps[..., 2]
    return out


def lammps_to_hill_images(flags_lammps: np.ndarray) -> np.ndarray:
    """(N, 3) LAMMPS image flags (ix, iy, iz) -> Hill image counts a = (-iy, ix, iz), int64.

    LAMMPS unwraps (X + ix L_X + iy xy, Y + iy L_Y, Z + iz L_Z); with X = y, Y = -x and the Hill lattice rows of
    hill_box_edges, e_radial = (L_Y, -xy, 0), e_azimuthal = (0, L_X, 0), that is r_hill + a . edges."""
    flags = np.asarray(flags_lammps, dtype=np.int64)
    return np.stack([-flags[..., 1], flags[..., 0], flags[..., 2]], axis=-1)


def nearest_image_counts(counts: np.ndarray, reference: np.ndarray, period: int) -> np.ndarray:
    """The image counts congruent to `counts` modulo `period` that lie nearest to `reference` (the same
    particles' counts a frame earlier). LAMMPS keeps each image flag modulo 2**IMGBITS (1024 in the wheel's
    build), which the shear drift of the azimuthal count passes after ~100 orbits; between two frames a count
    changes by far less than period / 2."""
    counts = np.asarray(counts, dtype=np.int64)
    return counts + period * np.rint((np.asarray(reference) - counts) / period).astype(np.int64)


def lammps_to_hill_tensor(tensor_lammps: np.ndarray) -> np.ndarray:
    """(..., 3, 3) tensor (e.g. a pressure) on LAMMPS axes -> Hill frame: R T R^T with R the map of lammps_to_hill."""
    rotation = lammps_to_hill(np.eye(3)).T  # column j: the Hill-frame image of LAMMPS axis j
    return rotation @ np.asarray(tensor_lammps, dtype=float) @ rotation.T


def hill_box_edges(length_x_lammps: float, length_y_lammps: float, length_z: float, tilt_xy: float) -> np.ndarray:
    """Lattice vectors (rows, Hill frame, m) of a LAMMPS triclinic box with sides L_X, L_Y, L_Z and tilt xy.

    LAMMPS identifies (X, Y) with (X + xy, Y + L_Y); in Hill axes that is the radial image (x + L_x, y - xy).
    """
    return np.array([[length_y_lammps, -tilt_xy, 0.0],
                     [0.0, length_x_lammps, 0.0],
                     [0.0, 0.0, length_z]])


def shear_velocity_hill(positions_hill: np.ndarray, omega_orbit: float) -> np.ndarray:
    """Keplerian shear flow (0, -SHEAR_RATE Omega x, 0) at Hill positions, m/s."""
    positions_hill = np.asarray(positions_hill, dtype=float)
    flow = np.zeros_like(positions_hill)
    flow[..., 1] = -SHEAR_RATE * omega_orbit * positions_hill[..., 0]
    return flow


def image_velocity_shift(omega_orbit: float, length_radial: float) -> float:
    """Change of the shear velocity in y between neighbouring radial images, SHEAR_RATE Omega L_x, m/s."""
    return SHEAR_RATE * omega_orbit * length_radial


def radial_image_slips(velocities_hill: np.ndarray, recorded_hill: np.ndarray, image_shift: float) -> np.ndarray:
    """Per particle (N,), the whole number k of radial images' shear velocities (image_shift, m/s) by which its
    velocity's y component differs from the recorded one where that is the whole difference (to 1e-9 of a shift),
    0 elsewhere: a particle moved to another radial image without the velocity change that goes with it."""
    difference = np.asarray(velocities_hill, dtype=float) - np.asarray(recorded_hill, dtype=float)
    k = np.rint(difference[:, 1] / image_shift)
    tolerance = 1e-9 * image_shift
    whole = (np.abs(difference[:, 1] - k * image_shift) < tolerance) & (np.abs(difference[:, 0]) < tolerance) & (
        np.abs(difference[:, 2]) < tolerance)
    return np.where(whole, k, 0.0).astype(np.int64)


def unremapped_radial_crossings(positions_hill: np.ndarray, velocities_hill: np.ndarray, omega_orbit: float,
                                length_radial: float, step_time: float) -> np.ndarray:
    """Per particle (N,), k = +1 or -1 (the sign of x) where it sits within two steps' radial travel inside the
    radial boundary x = k L_x / 2, moving inward, with a velocity off the shear flow by k image shifts in y to within
    a quarter of a shift, 0 elsewhere; k shifts (image_velocity_shift) taken off v_y put it back on the flow. Such a
    particle crossed the far boundary in the last step (step_time, s) and was moved in without remap v's velocity
    change: what a frame of record (radial_image_slips) shows exactly, read off the flow where there is none.
    positions m, velocities m/s (Hill frame, shear included), omega_orbit s^-1, length_radial m."""
    positions = np.asarray(positions_hill, dtype=float)
    peculiar = peculiar_velocities(positions, velocities_hill, omega_orbit)
    shift = image_velocity_shift(omega_orbit, length_radial)
    side = np.sign(positions[:, 0])
    depth = 0.5 * length_radial - np.abs(positions[:, 0])
    inward = peculiar[:, 0] * side < 0
    near = depth <= 2.0 * np.abs(peculiar[:, 0]) * step_time
    mended = peculiar.copy()
    mended[:, 1] -= side * shift
    on_flow = np.linalg.norm(mended, axis=1) < 0.25 * shift
    return np.where(near & inward & on_flow, side, 0.0).astype(np.int64)


def peculiar_velocities(positions_hill: np.ndarray, velocities_hill: np.ndarray, omega_orbit: float) -> np.ndarray:
    """v_pec = v - v_shear(x), m/s, for (N, 3) positions (m) and velocities (m/s), Omega in s^-1."""
    return np.asarray(velocities_hill, dtype=float) - shear_velocity_hill(positions_hill, omega_orbit)


def peculiar_speed(positions_hill: np.ndarray, velocities_hill: np.ndarray, omega_orbit: float) -> np.ndarray:
    """|v - v_shear(x)| per particle, m/s (the paper's Fig. 10 speed)."""
    return np.linalg.norm(peculiar_velocities(positions_hill, velocities_hill, omega_orbit), axis=1)


def wrap_azimuthal(positions_hill: np.ndarray, length_y: float) -> np.ndarray:
    """Positions with y wrapped into [-L_y/2, L_y/2); exact, since (0, L_y, 0) is a lattice vector at every tilt."""
    wrapped = np.array(positions_hill, dtype=float)
    wrapped[..., 1] = (wrapped[..., 1] + 0.5 * length_y) % length_y - 0.5 * length_y
    return wrapped


def lattice_steps(positions_from: np.ndarray, positions_to: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """(N, 3) integers n with positions_to = positions_from + n . edges: the lattice vectors between two copies of
    each particle [m in], e.g. a position and its wrap_into_patch; edges: Hill box rows [m]."""
    displacement = np.asarray(positions_to, dtype=float) - np.asarray(positions_from, dtype=float)
    return np.rint(np.linalg.solve(np.asarray(edges, dtype=float).T, displacement.T).T).astype(np.int64)


def wrap_into_patch(positions_hill: np.ndarray, velocities_hill: np.ndarray, edges: np.ndarray,
                    omega_orbit: float) -> tuple[np.ndarray, np.ndarray]:
    """Positions moved into the rectangle [-L_x/2, L_x/2) x [-L_y/2, L_y/2) by lattice vectors, velocities given
    the shear flow of the image they land in (v_y += SHEAR_RATE Omega L_x per radial period). edges: Hill box rows."""
    positions = np.array(positions_hill, dtype=float)
    velocities = np.array(velocities_hill, dtype=float)
    length_x, offset = edges[0, 0], edges[0, 1]
    periods = np.floor((positions[:, 0] + 0.5 * length_x) / length_x)
    positions[:, 0] -= periods * length_x
    positions[:, 1] -= periods * offset
    velocities[:, 1] += periods * image_velocity_shift(omega_orbit, length_x)
    return wrap_azimuthal(positions, edges[1, 1]), velocities
