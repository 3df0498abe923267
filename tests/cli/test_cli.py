"""The ringlmp command: exit codes and messages, info, render, and lost atoms stopping a run."""

from __future__ import annotations

import math
import subprocess
import sys

import numpy as np
import pytest

from ringlmp import Simulation, from_dict
from ringlmp.lifecycle.simulation import SimulationError
from ringlmp.model import gravity


def ringlmp_cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ringlmp.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_bad_config_exits_nonzero_with_one_line_naming_the_field(tmp_path):
    bad = tmp_path / "bad.toml"
    bad.write_text("[contact]\nrestitution_n = 1.5\n")
    result = ringlmp_cli("run", str(bad), "--out", str(tmp_path / "out"))
    assert result.returncode != 0
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and "contact.restitution_n" in lines[0] and "(0, 1]" in lines[0]
    assert not (tmp_path / "out").exists()  # rejected before anything ran


def test_resume_of_a_directory_without_a_run_is_refused(tmp_path):
    result = ringlmp_cli("run", "--resume", str(tmp_path))
    assert result.returncode != 0 and "cannot resume" in result.stderr


def test_info_lists_versions_plugin_and_styles():
    result = ringlmp_cli("info")
    assert result.returncode == 0, result.stderr
    assert "22 Jul 2025" in result.stdout or "20250722" in result.stdout
    assert "ringlmpplugin.so" in result.stdout
    for style in ("hill", "cohesion/bridge", "granular", "pppm"):
        assert f"{style}" in result.stdout
    assert "MISSING" not in result.stdout


def test_version_is_the_package_version_and_the_one_every_run_file_records(tmp_path):
    import h5py

    from ringlmp import __version__
    result = ringlmp_cli("--version")
    assert result.returncode == 0 and result.stdout.strip() == f"ringlmp {__version__}"
    out = tmp_path / "run"
    config = from_dict({"patch": {"size_m": [30.0, 30.0]}, "gravity": {"enabled": False}, "run": {"orbits": 1e-4}})
    Simulation(config, out, progress=False).run().close()
    assert (out / "in.lmp").read_text().startswith(f"# ringlmp {__version__} deck")
    with h5py.File(out / "trajectory.h5", "r") as h5file:
        assert h5file["h5md/creator"].attrs["version"] in (__version__, __version__.encode())


def test_render_writes_a_deck_and_data_file(tmp_path):
    config = tmp_path / "c.toml"
    config.write_text(from_dict({"patch": {"size_m": [30.0, 30.0]}, "gravity": {"enabled": False}}).to_toml())
    result = ringlmp_cli("render", str(config), "-o", str(tmp_path / "deck"))
    assert result.returncode == 0, result.stderr
    deck = (tmp_path / "deck" / "in.lmp").read_text()
    assert "fix             hill all hill" in deck and "read_data       initial.data" in deck
    data = (tmp_path / "deck" / "initial.data").read_text()
    assert f"{from_dict({'patch': {'size_m': [30.0, 30.0]}}).physics.n_particles} atoms" in data


def test_every_cli_command_has_help():
    for command in ("run", "render", "info", "analyze", "convert"):
        result = ringlmp_cli(command, "--help")
        assert result.returncode == 0 and "usage" in result.stdout


def test_a_particle_too_fast_for_any_skin_stops_the_run_before_an_atom_is_lost(tmp_path, state_file):
    """5e4 m/s jumps boxes per step (LAMMPS would lose the atom): fix hill stops the run at its set-up, and the error
    gives the speed and points at the start or the step, since no allowed skin holds it."""
    edges = np.diag([30.0, 30.0, 100.0])
    start = state_file(np.array([[0.0, 0.0, 0.0], [5.0, 5.0, 0.0]]),
                       np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 5.0e4]]), edges)
    config = from_dict({"patch": {"size_m": [30.0, 30.0], "initial_state": str(start), "tau_dyn": 0.01},
                        "gravity": {"enabled": False}, "run": {"orbits": 0.001, "output_interval": 10}})
    with pytest.raises(SimulationError, match=r"(?s)particle moving 5e\+04 m/s.*wrong start \(patch.initial_state\)"):
        Simulation(config, tmp_path / "run", progress=False).run()


def test_a_particle_outrunning_the_largest_skin_stops_the_run_with_the_reason(tmp_path, state_file):
    """A particle at 0.5 m/s moves 6 m per 12 s gravity step, more than half the largest skin "auto" allows (4 m):
    fix hill stops the run before it could leave PPPM's range ('Out of range atoms', as the 4 x 4 lambda_c candidate
    ended: docs/results.md), and the error names the setting and its range."""
    # tau_dyn of two spheres of R = 1 m on 30 m x 30 m: 2 pi R^2 / A
    config = from_dict({"patch": {"size_m": [30.0, 30.0], "tau_dyn": 2.0 * math.pi / 900.0}, "run": {"orbits": 0.002}})
    top = 0.5 * gravity.box_lammps(config)[2]
    edges = np.diag([30.0, 30.0, 2.0 * top])
    start = state_file(np.array([[0.0, 0.0, 0.0], [5.0, 5.0, top - 0.3]]),
                       np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 0.5]]), edges)  # 0.5 m/s: metres per gravity step
    config = config.replace(patch={"initial_state": str(start)})
    with pytest.raises(SimulationError, match=r"(?s)stopped before a particle could outrun.*moving 0\.5 m/s.*"
                                              r"allows 0\.5-4 m, following the layer.*0 < skin <= 50 m"):
        Simulation(config, tmp_path / "run", progress=False).run()
