"""A resume leaves no gap: frames a cut took away are recomputed from the newest kept checkpoint before them (or
from the start), the frames that survived stay as written, and the trajectory records what was recomputed; frame
times follow one rule."""

from __future__ import annotations

import os
import time

import h5py
import numpy as np
import pytest

from ringlmp import Simulation, from_dict
from ringlmp.model import plan
from ringlmp.config import run_end_step
from ringlmp.io import h5md


def patch(**run):
    """A 60 m patch without gravity (~560 particles, frames large beside the file's ~50 kB of metadata): 0.004
    orbit takes a few seconds."""
    return from_dict({"patch": {"size_m": [60.0, 60.0], "tau_dyn": 0.5, "seed": 3},
                      "gravity": {"enabled": False},
                      "run": {"orbits": 0.004, "output_interval": 50, "checkpoint_interval": 200, **run}})


def frames_of(path):
    """(steps, positions) of every frame the file holds (through the salvaging view if it needs it)."""
    trajectory = h5md.Trajectory(path)
    return trajectory.steps, np.array([frame.positions_hill for frame in trajectory])


def cut(path, fraction):
    """Cut `path` to `fraction` of its length, as a node dying mid-copy would, dated past the reader's live window."""
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * fraction)])
    then = time.time() - 2 * h5md.LIVE_WINDOW
    os.utime(path, (then, then))


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    out = tmp_path_factory.mktemp("reference") / "r"
    with Simulation(patch(), out, progress=False) as sim:
        sim.run()
    return frames_of(out / "trajectory.h5")


@pytest.mark.parametrize("fraction, retained_orbits", [(0.1, 1.0), (0.5, 0.0005), (0.9, 0.0005)])
def test_a_cut_trajectory_resumes_with_every_frame_once(tmp_path, monkeypatch, reference, fraction,
                                                        retained_orbits):
    monkeypatch.setattr(plan, "RETAINED_CHECKPOINT_ORBITS", retained_orbits)  # 1 orbit: only the newest is kept
    out = tmp_path / "r"
    with Simulation(patch(), out, progress=False) as sim:
        sim.run(more_orbits=0.003)
    path = out / "trajectory.h5"
    steps_before, positions_before = frames_of(path)
    cut(path, fraction)
    kept = len(h5md.Trajectory(path))
    assert 0 < kept < len(steps_before)
    with Simulation(None, out, resume=True, progress=False) as sim:
        sim.run()
    steps, positions = frames_of(path)
    np.testing.assert_array_equal(steps, reference[0])  # every frame, once, in order
    np.testing.assert_array_equal(positions[:kept], positions_before[:kept])  # the survivors, as written
    # the recomputed frames are the uninterrupted run's (a dilute layer: round-off only)
    np.testing.assert_allclose(positions, reference[1], rtol=0, atol=1e-6)
    with h5py.File(path, "r") as h5file:
        recomputed = h5file["particles/ring"].attrs["recomputed"]
    first, last, checkpoint = recomputed[-1]
    assert first == steps_before[kept - 1] + 1 and last == steps_before[-1]
    assert checkpoint <= steps_before[kept - 1]
    if retained_orbits < 1.0:
        assert checkpoint > 0  # resumed from a kept older checkpoint, not from the start
    else:
        assert checkpoint == 0  # no checkpoint old enough was kept: recomputed from the start


def test_older_checkpoints_are_kept_sparsely(tmp_path, monkeypatch):
    monkeypatch.setattr(plan, "RETAINED_CHECKPOINT_ORBITS", 0.001)
    out = tmp_path / "r"
    config = patch()
    with Simulation(config, out, progress=False) as sim:
        sim.run()
        final = sim.lammps_step
    # one per 0.001 orbit, in whole checkpoint intervals of 200 steps (no gravity: a LAMMPS step is a contact step)
    retained = 200 * round(0.001 * config.contact_steps_per_orbit / 200)
    kept = sorted(int(p.name.split(".")[1]) for p in out.glob("checkpoint.*.restart"))
    assert retained > 200
    assert kept == sorted({*range(retained, final + 1, retained), final})


@pytest.mark.parametrize("orbits, frames_at_end", [(0.004, 1), (0.0045, 2)])
def test_frames_fall_on_multiples_of_the_interval_and_the_end_once(tmp_path, orbits, frames_at_end):
    """0.004 orbit is 4 intervals of 0.001: the last regular frame is the end; 0.0045 adds one end frame."""
    config = patch(orbits=orbits, output_interval="0.001 orbits", checkpoint_interval="0.002 orbits")
    out = tmp_path / "r"
    with Simulation(config, out, progress=False) as sim:
        sim.run()
        every, end = sim.plan.schedule.output_every, sim.lammps_step
    steps = h5md.Trajectory(out / "trajectory.h5").steps
    regular = steps[steps % every == 0]
    np.testing.assert_array_equal(regular, np.arange(0, end + 1, every))
    assert steps[-1] == end and len(steps) == len(regular) + frames_at_end - 1
    assert len(np.unique(steps)) == len(steps)


def test_a_run_of_whole_output_intervals_ends_on_its_last_interval():
    steps_per_orbit = 435687.3  # a production run's: 0.05-orbit intervals of 21784 steps (not 21784.4)
    assert run_end_step(1.0, 0.05, steps_per_orbit) == 20 * 21784  # 7 steps short of the nearest: 1.6e-5 orbit
    assert run_end_step(1.01, 0.05, steps_per_orbit) == round(1.01 * steps_per_orbit)
    assert run_end_step(1.0, 5000, steps_per_orbit) == round(steps_per_orbit)  # an interval in steps: exact
    # coarse steps (rRESPA): 2 intervals of round(3.4) = 3 steps would cut 0.8 of 6.8 steps: the nearest step
    assert run_end_step(0.004, 0.002, 1701.9) == 7
