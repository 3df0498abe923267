"""Hostile start files (patch.initial_state) get a one-line ConfigError naming the file and the problem before
LAMMPS starts, or a documented recovery: NaN and infinite values, wrong shapes and dtypes, overlapping
particles, particles outside the patch."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from ringlmp import from_dict
from ringlmp.config import ConfigError
from ringlmp.model.initial_state import check_initial_state, initial_particles
from ringlmp.physics.hill import hill_box_edges

SIZE = 20.0


def config_for(path):
    return from_dict({"patch": {"size_m": [SIZE, SIZE], "initial_state": str(path)}, "gravity": {"enabled": False}})


def grid_start(state_file, **changes):
    """16 spheres of 1 m on a 5 m grid at rest in the shear flow, Hill frame."""
    omega = from_dict({"patch": {"size_m": [SIZE, SIZE]}}).physics.omega_orbit
    grid = np.arange(-SIZE / 2 + 2.5, SIZE / 2, 5.0)
    x, y = np.meshgrid(grid, grid, indexing="ij")
    positions = changes.get("positions", np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)]))
    velocities = np.column_stack([np.zeros(len(positions)), -1.5 * omega * positions[:, 0], np.zeros(len(positions))])
    return state_file(positions, velocities, hill_box_edges(SIZE, SIZE, 40.0, 0.0)), positions, velocities


@pytest.mark.parametrize("value", [np.nan, np.inf])
@pytest.mark.parametrize("dataset", ["position", "velocity", "angular_velocity"])
def test_non_finite_values_are_named(state_file, dataset, value):
    path, _positions, _velocities = grid_start(state_file)
    with h5py.File(path, "a") as h5file:
        h5file[f"particles/ring/{dataset}/value"][0, 3, 1] = value
    with pytest.raises(ConfigError, match=rf"initial_state = .*start\.h5.*NaN or inf in '/particles/ring/{dataset}"):
        check_initial_state(config_for(path))


@pytest.mark.parametrize("dataset, replacement, named", [
    ("velocity/value", np.zeros((1, 15, 3)), r"velocity/value' has shape \(1, 15, 3\)"),  # a wrong shape
    ("radius", np.array([b"one"] * 16), r"initial_state = .*start.h5"),  # a wrong dtype
], ids=["shape", "dtype"])
def test_a_wrong_shape_or_dtype_is_named(state_file, dataset, replacement, named):
    path, _positions, _velocities = grid_start(state_file)
    with h5py.File(path, "a") as h5file:
        del h5file[f"particles/ring/{dataset}"]
        h5file[f"particles/ring/{dataset}"] = replacement
    with pytest.raises(ConfigError, match=named):
        check_initial_state(config_for(path))


def test_non_positive_masses_are_named(state_file):
    path, _positions, _velocities = grid_start(state_file)
    with h5py.File(path, "a") as h5file:
        h5file["particles/ring/mass"][2] = -1.0
    with pytest.raises(ConfigError, match=r"mass' has non-finite or non-positive values \(allowed: > 0 kg\)"):
        check_initial_state(config_for(path))


def test_overlapping_particles_are_refused_naming_the_pair(state_file):
    grid = np.arange(-SIZE / 2 + 2.5, SIZE / 2, 5.0)
    x, y = np.meshgrid(grid, grid, indexing="ij")
    positions = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    positions[5] = positions[4] + [0.8, 0.0, 0.0]  # 1 m spheres 0.8 m apart: 1.2 m = 0.6 diameters deep
    path, _p, _v = grid_start(state_file, positions=positions)
    with pytest.raises(ConfigError, match=r"particles 4 and 5 overlap by 1.2 m \(0.60 of the smaller diameter; "
                                          r"allowed: up to 0.25\)"):
        check_initial_state(config_for(path))


def test_particles_outside_the_patch_move_in_with_the_shear_of_their_image(state_file):
    path, positions, velocities = grid_start(state_file)
    config = config_for(path)
    shifted = positions.copy()
    shifted[0, 0] += SIZE  # one radial period outward: its image has the flow of x + L_x
    shifted[1, 1] -= 2 * SIZE  # two azimuthal periods
    moved_velocities = velocities.copy()
    moved_velocities[0, 1] -= 1.5 * config.physics.omega_orbit * SIZE  # the shear flow at its outer position
    moved = state_file(shifted, moved_velocities, hill_box_edges(SIZE, SIZE, 40.0, 0.0), name="outside.h5")
    state = initial_particles(config_for(moved))
    np.testing.assert_allclose(state.positions, positions, atol=1e-12)  # back at the lattice site it left
    np.testing.assert_allclose(state.velocities, velocities, atol=1e-15)  # with its image's shear undone
