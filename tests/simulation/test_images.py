"""The trajectory's periodic image counts: position + image . box edges is each particle's path in the unbounded
sheet, across radial crossings, box flips and a resume (on 2 ranks, past LAMMPS's 10-bit image flags), against the
analytic epicycle."""

from __future__ import annotations

import h5py
import numpy as np

from ringlmp import Simulation, from_dict
from ringlmp.io.h5md import Trajectory

LENGTH_X, LENGTH_Y = 20.0, 60.0  # m
SPACING = 2.5  # m between lattice sites: rows never meet (they all swing alike), so no particle ever collides
AMPLITUDE = 25.0  # m, radial epicycle amplitude: beyond L_x, so every particle crosses both radial edges
WRAP = 1024  # LAMMPS keeps image flags modulo 2**10 (the wheel's IMGBITS)


def lattice_start(state_file, omega):
    """8 x 24 particles on a lattice, each on an epicycle about its own site, all with the same radial phase."""
    x0, y0 = np.meshgrid(np.arange(-LENGTH_X / 2, LENGTH_X / 2, SPACING) + SPACING / 2,
                         np.arange(-LENGTH_Y / 2, LENGTH_Y / 2, SPACING) + SPACING / 2, indexing="ij")
    positions = np.stack([x0.ravel(), y0.ravel(), np.zeros(x0.size)], axis=1)
    velocities = np.stack([np.full(x0.size, omega * AMPLITUDE), -1.5 * omega * positions[:, 0],
                           np.zeros(x0.size)], axis=1)
    return positions, state_file(positions, velocities, np.diag([LENGTH_X, LENGTH_Y, 100.0]))


def epicycle_unbounded(positions0, times, omega):
    """x = x0 + a sin(W t), y = y0 - 1.5 W x0 t - 2 a (1 - cos W t): the start's epicycles in the unbounded sheet."""
    phase = omega * times[:, None]
    x = positions0[:, 0] + AMPLITUDE * np.sin(phase)
    y = positions0[:, 1] - 1.5 * omega * positions0[:, 0] * times[:, None] - 2.0 * AMPLITUDE * (1.0 - np.cos(phase))
    return np.stack([x, y], axis=-1)


def test_unwrapped_positions_follow_the_unbounded_epicycles_through_crossings_flips_and_a_resume(tmp_path,
                                                                                                  state_file):
    omega = from_dict({}).physics.omega_orbit
    positions0, start = lattice_start(state_file, omega)
    config = from_dict({"patch": {"size_m": [LENGTH_X, LENGTH_Y], "initial_state": str(start), "tau_dyn": 0.4},
                        "gravity": {"enabled": False}, "contact": {"softening": 10.0},
                        "run": {"orbits": 0.3, "output_interval": "0.01 orbits", "checkpoint_interval": "1 orbits"}})
    with Simulation(config, tmp_path / "run", progress=False) as sim:
        sim.run()
    # as if the run had drifted 1024 azimuthal periods, LAMMPS's 10-bit flags' whole range: the resumed frames must
    # go on from the recorded counts, not from LAMMPS's wrapped flags
    with h5py.File(tmp_path / "run" / "trajectory.h5", "a") as h5file:
        h5file["particles/ring/image/value"][...] += np.array([0, WRAP, 0], dtype=np.int32)
    resumed = config.replace(run={"orbits": 0.6, "output_interval": "0.01 orbits", "checkpoint_interval": "1 orbits",
                                  "ranks": 2})
    with Simulation(resumed, tmp_path / "run", resume=True, progress=False) as sim:
        sim.run()

    trajectory = Trajectory(tmp_path / "run" / "trajectory.h5")
    assert trajectory.n_frames == 61 and trajectory.has_image
    frames = list(trajectory)
    wrapped = np.array([frame.positions_hill for frame in frames])
    images = np.array([frame.images_hill for frame in frames])
    unwrapped = np.array([frame.unwrapped_positions_hill for frame in frames])
    assert np.count_nonzero(np.diff(images[:, :, 0], axis=0)) >= len(positions0)  # every particle crossed radially
    assert np.abs(np.diff(wrapped[:, :, 0], axis=0)).max() > 0.9 * LENGTH_X  # seen as jumps in the stored x
    assert np.abs(np.diff(-np.array([frame.box_edges_hill[0, 1] for frame in frames]))).max() > 0.5 * LENGTH_Y  # flips
    assert np.abs(np.diff(unwrapped[:, :, 0], axis=0)).max() < 2.0 * np.pi * 0.01 * AMPLITUDE * 1.01  # no jump of L_x
    expected = epicycle_unbounded(positions0, trajectory.times, omega) + [0.0, WRAP * LENGTH_Y]
    np.testing.assert_allclose(unwrapped[..., :2], expected, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(images[..., 2], 0)
