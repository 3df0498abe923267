"""The driver against a standalone `lmp -in in.lmp`, kill -9 and resume, 2 MPI ranks, shear across box flips."""

from __future__ import annotations

import json
import os
import re
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import matplotlib.image as plt_image
import numpy as np
import pytest

from ringlmp import Simulation, from_dict
from ringlmp.io.dump import convert_dump
from ringlmp.engine.runtime import lmp_executable, subprocess_environment
from ringlmp.model.plan import make_plan


def small_patch(**run):
    """A 30 m x 30 m patch, no gravity: ~260 particles in a thin, hot layer, so they collide at once."""
    return from_dict({"patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.9, "seed": 7, "initial_thickness": 6.0,
                                "velocity_dispersion": 10.0},
                      "gravity": {"enabled": False},
                      "run": {"orbits": 0.004, "output_interval": 250, "checkpoint_interval": 500, **run}})


def frames(path: Path):
    with h5py.File(path, "r") as h5file:
        ring = h5file["particles/ring"]
        return {name: ring[f"{name}/value"][:] for name in ("position", "velocity", "angular_velocity")} | {
            "step": ring["position/step"][:], "edges": ring["box/edges/value"][:]}


def run_standalone(config, directory: Path) -> Path:
    """Render `config` into `directory`, run `lmp -in in.lmp` there, return the converted dump."""
    deck_path = Simulation(config, directory, progress=False).render()
    result = subprocess.run([str(lmp_executable()), "-in", deck_path.name, "-log", "log.lammps", "-screen", "none"],
                            cwd=directory, env=subprocess_environment(), capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    timestep = float(next(line.split()[1] for line in deck_path.read_text().splitlines()
                          if line.startswith("timestep")))
    return convert_dump(directory / "dump.lammpstrj", directory / "standalone.h5", config.physics.omega_orbit, timestep)


@pytest.mark.parametrize("gravity", [False, True], ids=["verlet", "gravity-respa"])
def test_standalone_deck_gives_the_drivers_trajectory(tmp_path, gravity):
    config = small_patch()
    if gravity:
        config = config.replace(gravity={"enabled": True}, run={"orbits": 0.02, "output_interval": "0.004 orbits"})
    driven = Simulation(config, tmp_path / "driven", progress=False).run()
    converted = run_standalone(config, tmp_path / "standalone")
    assert ("respa" in (tmp_path / "standalone" / "in.lmp").read_text()) == gravity
    # the neighbor skin covers the sheared box's corner motion: no rebuild may come too late
    dangerous = re.findall(r"Dangerous builds = (\d+)", (tmp_path / "standalone" / "log.lammps").read_text())
    assert dangerous and set(dangerous) == {"0"}
    ours, theirs = frames(driven.trajectory_path), frames(converted)
    np.testing.assert_array_equal(ours["step"], theirs["step"])
    assert len(ours["step"]) >= 5
    length_y = ours["edges"][0, 1, 1]
    dy = theirs["position"][..., 1] - ours["position"][..., 1]
    theirs["position"][..., 1] -= np.round(dy / length_y) * length_y  # y = +-L_y/2 may wrap either way
    for name in ("position", "velocity", "angular_velocity", "edges"):
        np.testing.assert_allclose(ours[name], theirs[name], rtol=1e-12, atol=1e-12 * np.abs(ours[name]).max())
    # collisions happened, so the comparison is not trivially a free-streaming one
    assert np.abs(ours["angular_velocity"][-1]).max() > 0.0


def _start_cli_run(config_path: Path, out: Path) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "ringlmp.cli", "run", str(config_path), "--out", str(out)],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, start_new_session=True)


def test_resume_after_kill_minus_nine_loses_and_duplicates_no_frame(tmp_path):
    config = small_patch(orbits=0.05, output_interval=400, checkpoint_interval=2000)
    config_path = tmp_path / "config.toml"
    config_path.write_text(config.to_toml())
    out = tmp_path / "run"
    process = _start_cli_run(config_path, out)
    deadline = time.time() + 300
    while time.time() < deadline:
        status = json.loads((out / "status.json").read_text()) if (out / "status.json").is_file() else {}
        if status.get("checkpoint_step", 0) >= 4000 and status.get("step", 0) > status["checkpoint_step"]:
            break
        time.sleep(0.05)
    else:
        process.kill()
        pytest.fail("run did not reach its second checkpoint in time")
    os.killpg(process.pid, signal.SIGKILL)
    process.wait()
    killed_at = json.loads((out / "status.json").read_text())
    assert killed_at["state"] == "running" and killed_at["step"] < config.n_contact_steps
    result = subprocess.run([sys.executable, "-m", "ringlmp.cli", "run", "--resume", str(out)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    steps = frames(out / "trajectory.h5")["step"]
    expected = list(range(0, config.n_contact_steps, 400)) + [config.n_contact_steps]
    assert list(steps) == sorted(set(expected))
    assert json.loads((out / "status.json").read_text())["state"] == "done"
    # the resumed run continues the same physics: compare with an uninterrupted run at the last frame
    reference = Simulation(config, tmp_path / "reference", progress=False).run()
    resumed, uninterrupted = frames(out / "trajectory.h5"), frames(reference.trajectory_path)
    np.testing.assert_array_equal(resumed["step"], uninterrupted["step"])
    before_kill = resumed["step"] <= killed_at["checkpoint_step"]
    np.testing.assert_array_equal(resumed["position"][before_kill], uninterrupted["position"][before_kill])
    # after the restart only the order of force sums differs; colliding soft spheres amplify that round-off, so
    # compare the first frames after the restart closely and the final state statistically
    first_after = np.flatnonzero(~before_kill)[0]
    drift = np.abs(resumed["position"][first_after] - uninterrupted["position"][first_after]).max()
    assert drift < 1e-4 * config.physics.particles.radius
    energy = [np.mean(np.sum(run["velocity"][-1] ** 2, axis=1)) for run in (resumed, uninterrupted)]
    assert energy[0] == pytest.approx(energy[1], rel=0.02)


@pytest.mark.mpi
def test_two_ranks_give_the_same_physics_as_one(tmp_path, assert_same_run_on_two_ranks):
    one = Simulation(small_patch(), tmp_path / "one", progress=False).run()
    two = Simulation(small_patch(ranks=2), tmp_path / "two", progress=False).run()
    assert_same_run_on_two_ranks(tmp_path / "one", tmp_path / "two")
    a, b = frames(one.trajectory_path), frames(two.trajectory_path)
    np.testing.assert_array_equal(a["edges"], b["edges"])
    assert (tmp_path / "two" / "snapshot.png").stat().st_size > 1000
    # written by rank 0 of the workers (the parent does not redraw it): a real picture, not a blank or cut file
    pixels = plt_image.imread(tmp_path / "two" / "snapshot.png")[..., :3]
    assert pixels.std() > 0.05 and (pixels.mean(axis=-1) < 0.5).mean() > 0.01


def balance_columns(log_text: str) -> list[tuple[float, float]]:
    """(imbalance before, after) the last rebalance of each thermo row of a ringlmp deck's log (its last columns)."""
    return [tuple(float(v) for v in row.split()[-2:]) for row in
            re.findall(r"^\s*\d+\s+[\d.eE+-]+\s+\d+(?:\s+[\d.eE+-]+){5}\s*$", log_text, re.M)]


@pytest.mark.mpi
def test_two_ranks_share_a_patch_crowded_into_one_quadrant(tmp_path, state_file, assert_same_run_on_two_ranks):
    """All 128 particles in the quadrant x, y > 0 of a 40 m patch: whichever way LAMMPS halves the patch, one
    rank would own them all (imbalance 2). fix balance moves the cut until the ranks share the load, and the run
    stays the 1-rank run up to round-off."""
    lattice = np.stack(np.meshgrid(np.arange(8), np.arange(8), np.arange(2), indexing="ij"), -1).reshape(-1, 3)
    positions = lattice * 2.4 + [1.5, 1.5, -1.2]  # x, y in 1.5 .. 18.3 m
    config = from_dict({"patch": {"size_m": [40.0, 40.0], "tau_dyn": 0.25},
                        "gravity": {"enabled": False},
                        "run": {"orbits": 0.004, "output_interval": 250, "checkpoint_interval": 500}})
    velocities = np.random.default_rng(2).normal(0.0, 2e-3, positions.shape)
    velocities[:, 1] += -1.5 * config.physics.omega_orbit * positions[:, 0]
    start = state_file(positions, velocities, np.diag([40.0, 40.0, 100.0]))
    config = config.replace(patch={"initial_state": str(start)})
    Simulation(config, tmp_path / "one", progress=False).run()
    Simulation(config.replace(run={"ranks": 2}), tmp_path / "two", progress=False).run()
    assert_same_run_on_two_ranks(tmp_path / "one", tmp_path / "two")
    # a deck for one rank has no fix balance (it would force a rebuild every interval for nothing)
    assert "fix             balance" not in (tmp_path / "one" / "log.lammps").read_text()
    imbalance = balance_columns((tmp_path / "two" / "log.lammps").read_text())
    assert imbalance[0][0] == pytest.approx(2.0)  # the start: every particle on one rank
    assert imbalance and max(after for _, after in imbalance) < 1.15, imbalance


@pytest.mark.mpi
def test_extending_a_two_rank_run_reaches_the_new_length(tmp_path):
    config = small_patch(ranks=2, orbits=0.002)
    with Simulation(config, tmp_path / "r", progress=False) as sim:
        sim.run()
    result = subprocess.run([sys.executable, "-m", "ringlmp.cli", "run", "--resume", str(tmp_path / "r"),
                             "--orbits", "0.004"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    steps = frames(tmp_path / "r" / "trajectory.h5")["step"]
    assert steps[-1] == small_patch(orbits=0.004).n_contact_steps and np.all(np.diff(steps) > 0)
    with Simulation(None, tmp_path / "r", resume=True, progress=False) as sim:  # and from Python, in two calls
        sim.run(more_orbits=0.001)
        sim.run(more_orbits=0.001)
    increment = make_plan(config).schedule.steps_for(0.001)  # each call adds 0.001 orbit in whole steps
    assert frames(tmp_path / "r" / "trajectory.h5")["step"][-1] == steps[-1] + 2 * increment


def test_two_ranks_keep_every_particle_through_flips_and_the_box_drift(tmp_path):
    """A dense self-gravitating 120 m patch on 2 ranks (rRESPA) for 0.12 orbit: through a box flip and past the
    time (0.106 orbit) at which the comoving box has drifted half a period along the orbit. Every particle stays
    owned by a rank (the run stops with 'Lost atoms' otherwise) and stays in the layer."""
    config = from_dict({"patch": {"size_m": [120.0, 120.0], "tau_dyn": 1.4, "seed": 11},
                        "contact": {"softening": 4.0},
                        "run": {"orbits": 0.12, "output_interval": "0.04 orbits", "checkpoint_interval": "1.0 orbits",
                                "ranks": 2}})
    result = Simulation(config, tmp_path / "run", progress=False).run()
    data = frames(result.trajectory_path)
    assert data["position"].shape[1] == config.physics.n_particles
    assert np.any(np.abs(np.diff(data["edges"][:, 0, 1])) > 0.5 * 120.0)  # the box flipped
    assert np.abs(data["position"][-1][:, 2]).max() < 10.0  # no particle thrown out of the layer


def test_dilute_patch_keeps_the_keplerian_shear_profile_across_box_flips(tmp_path):
    config = from_dict({"patch": {"size_m": [40.0, 40.0], "tau_dyn": 0.05, "seed": 3, "velocity_dispersion": 1.0},
                        "gravity": {"enabled": False},
                        "run": {"orbits": 2.5, "output_interval": "0.1 orbits", "checkpoint_interval": "10 orbits"}})
    sim = Simulation(config, tmp_path / "dilute", progress=False).run()
    data = frames(sim.trajectory_path)
    tilts = -data["edges"][:, 0, 1]
    assert np.any(np.abs(np.diff(tilts)) > 0.5 * 40.0)  # the box flipped at least once
    x, vy = data["position"][..., 0].ravel(), data["velocity"][..., 1].ravel()
    slope, intercept = np.polyfit(x, vy, 1)
    assert slope == pytest.approx(-1.5 * config.physics.omega_orbit, rel=0.03)
    assert abs(intercept) < 0.2 * config.physics.omega_orbit * config.physics.particles.radius


def test_trajectory_opens_with_mdanalysis(tmp_path, figure_has_content):
    import MDAnalysis
    from ringlmp.analysis.universe import HillH5MDReader
    sim = Simulation(small_patch(), tmp_path / "run", progress=False).run()
    universe = MDAnalysis.Universe.empty(sim.config.physics.n_particles, trajectory=False)
    with pytest.raises(RuntimeError, match="length unit 'm' is not recognized"):  # MDAnalysis's table lacks m
        universe.load_new(str(sim.trajectory_path), format="H5MD", convert_units=False)
    universe.load_new(str(sim.trajectory_path), format=HillH5MDReader, convert_units=False)
    assert universe.atoms.n_atoms == sim.config.physics.n_particles
    assert len(universe.trajectory) == len(frames(sim.trajectory_path)["step"])
    universe.trajectory[-1]
    np.testing.assert_allclose(universe.atoms.positions, frames(sim.trajectory_path)["position"][-1], rtol=1e-6,
                               atol=1e-5)
    assert (tmp_path / "run" / "snapshot.png").stat().st_size > 1000
    figure_has_content(tmp_path / "run" / "snapshot.png")
