"""Helpers shared by the tests: Hill lattices, Keplerian velocities, one-frame H5MD starting states, planted density
waves and a cold start's energy series."""
import numpy as np

from ringlmp.io import h5md


OMEGA = 2.0e-4  # s-1, roughly the B ring


def box_edges(length_x, length_y, shear_offset=0.0, length_z=200.0):
    """Hill lattice rows [m]: e_radial = (L_x, -s, 0), e_azimuthal = (0, L_y, 0)."""
    return np.array([[length_x, -shear_offset, 0.0], [0.0, length_y, 0.0], [0.0, 0.0, length_z]])


def keplerian_velocities(positions_hill, omega=OMEGA):
    velocities = np.zeros_like(positions_hill)
    velocities[..., 1] = -1.5 * omega * positions_hill[..., 0]
    return velocities


def write_state(path, positions, velocities, radii, masses, edges, spins=None):
    """One-frame H5MD file (Hill frame, SI) usable as `patch.initial_state`."""
    positions = np.atleast_2d(np.asarray(positions, float))
    n = len(positions)
    h5md.create(path, np.asarray(radii, float), np.asarray(masses, float), {}, "")
    fields = {"position": positions, "velocity": np.atleast_2d(np.asarray(velocities, float)),
              "angular_velocity": np.zeros((n, 3)) if spins is None else np.atleast_2d(spins),
              "id": np.arange(1, n + 1), "box/edges": np.asarray(edges, float)}
    zeros = {name: np.zeros(shape) for name, (shape, _unit) in h5md.OBSERVABLES.items()}
    h5md.append_frame(path, 0, 0.0, fields, zeros)
    return path


def sample_wave(rng, n, lattice, k_x, k_y, amplitude=0.9):
    """Rejection-sample n points [m] with density proportional to 1 + amplitude cos(k.r) in the fundamental box of a
    ShearLattice (k [m-1]); z = 0."""
    points = np.empty((0, 2))
    while len(points) < n:
        trial = (rng.random((4 * n, 2)) - 0.5) * [lattice.length_radial, lattice.length_azimuthal]
        accept = rng.random(4 * n) * (1 + amplitude) < 1 + amplitude * np.cos(trial @ [k_x, k_y])
        points = np.vstack([points, trial[accept]])
    return np.column_stack([points[:n], np.zeros(n)])


def cool_then_heat(times_orbits, noise, seed):
    """A cold start's kinetic energy [arbitrary units] against time [orbits], as the 0.32 Pa layer's first orbit:
    the settling bump decays (e-folding 0.1 orbit), then wakes heat the layer steadily from 0.4 orbit; times
    1 + noise N(0, 1)."""
    times_orbits = np.asarray(times_orbits, dtype=float)
    shape = 1.0 + 1.5 * np.exp(-times_orbits / 0.1) + 2.5 * np.maximum(times_orbits - 0.4, 0.0)
    return shape * (1.0 + noise * np.random.default_rng(seed).standard_normal(len(times_orbits)))
