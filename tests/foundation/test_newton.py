"""The decks run with `newton off` (no reverse communication of ghost forces on every contact step). LAMMPS's
newton-on path computes each pair once and sums the ghosts' forces back instead, so it is an independent answer for
the same physics."""

from __future__ import annotations

import re
import subprocess
from pathlib import Path

import h5py
import numpy as np
import pytest

from ringlmp import from_dict
from ringlmp.analysis.dump import convert_dump
from ringlmp.lammps_runtime import lmp_executable, mpiexec, subprocess_environment

from test_reneighbor import rendered


def with_newton_on(deck_text: str) -> str:
    assert re.search(r"^newton\s+off$", deck_text, flags=re.M)
    return re.sub(r"^newton\s+off$", "newton on", deck_text, flags=re.M)


def run_frames(directory: Path, deck_text: str, ranks: int, timestep: float, omega: float) -> dict[str, np.ndarray]:
    """Run `deck_text` with `lmp` on `ranks` MPI ranks in `directory`; the dumped positions and velocities."""
    (directory / "in.lmp").write_text(deck_text)
    command = [str(mpiexec()), "-n", str(ranks)] if ranks > 1 else []
    command += [str(lmp_executable()), "-in", "in.lmp", "-log", "log.lammps", "-screen", "none"]
    result = subprocess.run(command, cwd=directory, env=subprocess_environment(), capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    h5 = convert_dump(directory / "dump.lammpstrj", directory / "frames.h5", omega, timestep)
    with h5py.File(h5, "r") as h5file:
        ring = h5file["particles/ring"]
        frames = {name: ring[f"{name}/value"][:] for name in ("position", "velocity")}
        frames["length_y"] = ring["box/edges/value"][0, 1, 1]
    return frames


def assert_same_trajectory(a: dict, b: dict) -> None:
    dy = b["position"][..., 1] - a["position"][..., 1]
    b["position"][..., 1] -= np.round(dy / a["length_y"]) * a["length_y"]    # a particle wrapped differently
    np.testing.assert_allclose(b["position"], a["position"], rtol=0, atol=1e-5)
    np.testing.assert_allclose(b["velocity"], a["velocity"], rtol=0, atol=1e-7)


@pytest.mark.mpi
def test_newton_off_gives_the_newton_on_trajectory_on_one_and_two_ranks(tmp_path):
    """A hot, colliding, self-gravitating patch under rRESPA, 0.03 orbit: newton off on 1 and 2 ranks against
    newton on on 1 rank. Only the order of the force sums differs, so the trajectories agree to round-off amplified
    by the collisions (measured 3e-12 m on 1 rank; bound 1e-5 m); a pair counted twice or missed would be off by
    ~ v dt ~ 3e-4 m at once. Cohesion is left out: its constant force switches on at contact, so round-off alone
    (even a different atom sort order with newton on) moves a switch by a step and the runs part by ~1e-3 m;
    tests/contacts/test_bridge_parallel.py compares its forces under newton on and off instead."""
    config = from_dict({"patch": {"size_m": [40.0, 40.0], "tau_dyn": 0.9, "seed": 5, "initial_thickness": 6.0,
                                  "velocity_dispersion": 4.0},
                        "run": {"orbits": 0.03, "output_interval": "0.01 orbits",
                                "checkpoint_interval": "1.0 orbits"}})
    assert config.gravity.enabled
    runs = {}
    for name, newton_on, ranks in (("on", True, 1), ("off", False, 1), ("off2", False, 2)):
        deck, timestep = rendered(config, tmp_path / name)
        assert "run_style       respa" in deck
        runs[name] = run_frames(tmp_path / name, with_newton_on(deck) if newton_on else deck, ranks, timestep,
                                config.omega_orbit)
    reference = runs["on"]
    assert np.abs(reference["velocity"][-1] - reference["velocity"][0]).max() > 1e-4    # collisions happened
    assert_same_trajectory(reference, runs["off"])
    assert_same_trajectory(reference, runs["off2"])
