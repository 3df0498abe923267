"""`ringlmp convert` stamps a standalone run's frames with the times the driver gives the same config."""

from __future__ import annotations

import subprocess
import sys

import h5py
import numpy as np
import pytest

from ringlmp import Simulation, from_dict
from ringlmp.io.h5md import Trajectory
from ringlmp.engine.runtime import lmp_executable, subprocess_environment
from ringlmp.model.plan import make_plan


def test_convert_of_a_respa_deck_gives_the_drivers_times(tmp_path):
    config = from_dict({"patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.5, "seed": 2},
                        "gravity": {"enabled": True},
                        "run": {"orbits": 0.004, "output_interval": "0.002 orbits"}})
    assert make_plan(config).respa_inner > 1  # one LAMMPS step is M contact steps
    driven = Simulation(config, tmp_path / "driven", progress=False).run()
    deck = tmp_path / "deck"
    rendered = subprocess.run([sys.executable, "-m", "ringlmp.cli", "render", str(driven.out_dir / "config.toml"),
                               "-o", str(deck)], capture_output=True, text=True)
    assert rendered.returncode == 0, rendered.stderr
    ran = subprocess.run([str(lmp_executable()), "-in", "in.lmp", "-log", "log.lammps", "-screen", "none"], cwd=deck,
                         env=subprocess_environment(), capture_output=True, text=True)
    assert ran.returncode == 0, ran.stdout
    converted = subprocess.run([sys.executable, "-m", "ringlmp.cli", "convert", str(deck / "dump.lammpstrj"), "-o",
                                str(tmp_path / "t.h5"), "--config", str(driven.out_dir / "config.toml")],
                               capture_output=True, text=True)
    assert converted.returncode == 0, converted.stderr
    ours, theirs = Trajectory(driven.trajectory_path), Trajectory(tmp_path / "t.h5")
    np.testing.assert_allclose(theirs.times, ours.times, rtol=1e-12)
    with h5py.File(driven.trajectory_path, "r") as mine, h5py.File(tmp_path / "t.h5", "r") as converted_file:
        mass = converted_file["particles/ring/mass"][()]
        for name in ("surface_density", "toomre_wavelength"):  # the particles' own, as the driver records them
            assert converted_file["parameters"].attrs[name] == pytest.approx(mine["parameters"].attrs[name], rel=1e-12)
        assert converted_file["parameters"].attrs["surface_density"] == pytest.approx(np.sum(mass) / 900.0, rel=1e-12)
    orbits = theirs.times[-1] * config.physics.omega_orbit / (2 * np.pi)
    assert abs(orbits - 0.004) <= 0.5 / make_plan(config).schedule.lammps_steps_per_orbit  # whole LAMMPS steps


def test_convert_config_needs_no_start_file(tmp_path):
    """--config gives Omega and the LAMMPS timestep; the config's patch.initial_state (the dump holds the
    particles) may be gone, as after a run folder was copied elsewhere."""
    from ringlmp.cli.analysis import _config_values
    body = '[patch]\nsize_m = [30.0, 30.0]\ntau_dyn = 0.5\n[gravity]\nenabled = false\n'
    (tmp_path / "plain.toml").write_text(body)
    (tmp_path / "moved.toml").write_text(body.replace("tau_dyn = 0.5\n", 'tau_dyn = 0.5\ninitial_state = "gone.h5"\n'))
    omega, timestep, _ = _config_values(tmp_path / "moved.toml")
    assert (omega, timestep) == _config_values(tmp_path / "plain.toml")[:2]
