"""fix hill's shear-aware neighbor rebuilds (reneighbor flow) against LAMMPS's own displacement check and the
analytic rebuild interval of particles that follow the shear flow exactly."""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

from ringlmp import Simulation, from_dict
from ringlmp.io.dump import convert_dump
from ringlmp.physics.hill import hill_box_edges
from ringlmp.engine.runtime import lmp_executable, mpiexec, subprocess_environment
from ringlmp.model.plan import make_plan

LAMMPS_CHECK = "neigh_modify    delay 0 every 1 check yes"


def run_deck(directory: Path, deck_text: str, timestep: float, omega: float, ranks: int = 1):
    """Run `deck_text` with `lmp` (on `ranks` MPI ranks) in `directory`, which holds its data file; (frames,
    neighbor builds during the runs, not counting the build of each run's setup)."""
    (directory / "in.lmp").write_text(deck_text)
    command = [str(mpiexec()), "-n", str(ranks)] if ranks > 1 else []
    command += [str(lmp_executable()), "-in", "in.lmp", "-log", "log.lammps", "-screen", "none"]
    result = subprocess.run(command, cwd=directory, env=subprocess_environment(), capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    per_run = [int(n) for n in re.findall(r"Neighbor list builds = (\d+)", (directory / "log.lammps").read_text())]
    builds = sum(per_run) - len(per_run)
    h5 = convert_dump(directory / "dump.lammpstrj", directory / "frames.h5", omega, timestep)
    import h5py
    with h5py.File(h5, "r") as h5file:
        ring = h5file["particles/ring"]
        frames = {name: ring[f"{name}/value"][:] for name in ("position", "velocity")}
        frames["edges"] = ring["box/edges/value"][:]
    return frames, builds


def assert_same_trajectory(reference: dict, other: dict) -> None:
    """Positions within 1e-5 m and velocities within 1e-7 m/s at every frame (a particle wrapped across the radial
    boundary in one run and not the other is compared through the period)."""
    length_y = reference["edges"][0, 1, 1]
    dy = other["position"][..., 1] - reference["position"][..., 1]
    other["position"][..., 1] -= np.round(dy / length_y) * length_y
    np.testing.assert_allclose(other["position"], reference["position"], rtol=0, atol=1e-5)
    np.testing.assert_allclose(other["velocity"], reference["velocity"], rtol=0, atol=1e-7)


def with_lammps_check(deck_text: str) -> str:
    """The same deck with LAMMPS's displacement check (atoms and box corners) deciding the rebuilds."""
    assert "neigh_modify    once yes" in deck_text and " reneighbor flow skin " in deck_text
    return re.sub(r" reneighbor flow skin \S+ \S+", "", deck_text.replace("neigh_modify    once yes", LAMMPS_CHECK))


def rendered(config, directory: Path) -> tuple[str, float]:
    deck_path = Simulation(config, directory, progress=False).render()
    text = deck_path.read_text()
    timestep = float(next(line.split()[1] for line in text.splitlines() if line.startswith("timestep")))
    return text, timestep


@pytest.mark.parametrize("gravity", [False, True], ids=["verlet", "gravity-respa"])
def test_flow_rebuilds_give_lammps_checked_trajectory_with_fewer_builds(tmp_path, gravity):
    """A hot, colliding patch: rebuilding only when particles leave the flow changes no force. Under Verlet it
    needs several times fewer builds; under rRESPA (checks once per outer step) about as many as LAMMPS's check in
    this small hot patch, because it also looks one outer step ahead, which LAMMPS's check does not. The trajectories agree to 1e-5 m over 0.04 orbit, before chaotic collisions amplify the
    round-off of the different pair order (measured 1e-12 m after 0.01 orbit, growing ~10x per 0.01 orbit); a
    single missed contact would be off by ~ v dt ~ 3e-4 m at once."""
    config = from_dict({"patch": {"size_m": [40.0, 40.0], "tau_dyn": 0.9, "seed": 3, "initial_thickness": 6.0,
                                  "velocity_dispersion": 4.0},
                        "gravity": {"enabled": gravity},
                        "run": {"orbits": 0.04, "output_interval": "0.01 orbits",
                                "checkpoint_interval": "1.0 orbits"}})
    flow_dir, check_dir = tmp_path / "flow", tmp_path / "check"
    deck, timestep = rendered(config, flow_dir)
    rendered(config, check_dir)
    flow, flow_builds = run_deck(flow_dir, deck, timestep, config.physics.omega_orbit)
    check, check_builds = run_deck(check_dir, with_lammps_check(deck), timestep, config.physics.omega_orbit)
    assert_same_trajectory(flow, check)
    assert np.abs(flow["velocity"][-1] - flow["velocity"][0]).max() > 1e-4  # collisions changed the velocities
    if gravity:
        assert flow_builds <= 1.25 * check_builds, (flow_builds, check_builds)
    else:
        assert 3 * flow_builds <= check_builds, (flow_builds, check_builds)


def test_particles_on_the_flow_rebuild_when_the_shear_across_the_cutoff_reaches_the_skin(tmp_path, state_file):
    """Cold lattice on the Keplerian flow, far apart: displacements off the flow are zero, so rebuilds come only
    from the shear across a cutoff: every K steps, K the first k with 1.5 Omega r_neigh (k + 1) dt > skin. The
    run crosses a box flip; the particles keep x and drift with y = y0 - 1.5 Omega x t."""
    size = 60.0
    probe = from_dict({"patch": {"size_m": [size, size]}, "gravity": {"enabled": False}})
    grid = np.arange(-size / 2 + 5.0, size / 2, 10.0)
    x, y = np.meshgrid(grid, grid, indexing="ij")
    positions = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    velocities = np.column_stack([np.zeros(x.size), -1.5 * probe.physics.omega_orbit * positions[:, 0], np.zeros(x.size)])
    edges = hill_box_edges(size, size, make_plan(probe).box_height, 0.0)
    start = state_file(positions, velocities, edges)
    config = probe.replace(patch={"initial_state": str(start)},
                           run={"orbits": 0.1, "output_interval": "0.05 orbits", "checkpoint_interval": "1.0 orbits"})
    deck, timestep = rendered(config, tmp_path)
    frames, builds = run_deck(tmp_path, deck, timestep, config.physics.omega_orbit)
    skin = float(re.search(r"^neighbor\s+(\S+)", deck, re.M).group(1))
    neighbor_cutoff = 2.0 * config.physics.particles.radius + skin  # granular size list: r_i + r_j + skin
    ratio = skin / (1.5 * config.physics.omega_orbit * neighbor_cutoff * timestep)
    interval = math.floor(ratio - 1.0) + 1
    steps = make_plan(config).schedule.n_lammps_steps  # 0.1 orbit = 2 output intervals of whole steps
    assert builds == steps // interval, (builds, steps, interval)
    assert np.any(np.abs(np.diff(frames["edges"][:, 0, 1])) > 0.5 * size)  # the box flipped
    elapsed = steps * timestep
    expected_y = positions[:, 1] - 1.5 * config.physics.omega_orbit * positions[:, 0] * elapsed
    dy = frames["position"][-1][:, 1] - expected_y
    np.testing.assert_allclose(dy - np.round(dy / size) * size, 0.0, atol=1e-8)
    np.testing.assert_allclose(frames["position"][-1][:, 0], positions[:, 0], atol=1e-9)


def test_particles_crossing_the_radial_boundary_keep_their_epicycles_through_a_box_flip(tmp_path, state_file):
    """Free particles 10 m apart on small epicycles, one row astride the radial boundary, and a 20 m skin so that
    no rebuild comes between the start and the box flip at t = 1 / (3 Omega): the particles that crossed the
    radial boundary lie outside the box at the flip. Every particle must still follow the analytic epicycle, its
    peculiar velocity v - v_flow(x) unchanged by the radial image change."""
    from test_hill_integrator import epicycle  # same directory (pytest puts it on sys.path)

    size = 100.0
    probe = from_dict({"patch": {"size_m": [size, size]}, "gravity": {"enabled": False}})
    omega = probe.physics.omega_orbit
    x, y = np.meshgrid(49.8 - 10.0 * np.arange(10), -45.0 + 10.0 * np.arange(10), indexing="ij")
    positions = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)])
    rng = np.random.default_rng(5)
    peculiar = rng.normal(0.0, 2e-4, size=positions.shape)
    velocities = peculiar + np.column_stack([np.zeros(x.size), -1.5 * omega * positions[:, 0], np.zeros(x.size)])
    start = state_file(positions, velocities, hill_box_edges(size, size, make_plan(probe).box_height, 0.0))
    config = probe.replace(patch={"initial_state": str(start)},
                           run={"orbits": 0.1, "output_interval": "0.02 orbits", "checkpoint_interval": "1.0 orbits"})
    deck, timestep = rendered(config, tmp_path)
    deck = re.sub(r"^neighbor\s+\S+", "neighbor        20.0", deck, flags=re.M)
    frames, _builds = run_deck(tmp_path, deck, timestep, config.physics.omega_orbit)
    assert np.any(np.abs(np.diff(frames["edges"][:, 0, 1])) > 0.5 * size)  # the box flipped
    flip_time = 1.0 / (3.0 * omega)
    outside_at_flip = np.abs(epicycle(flip_time, *positions.T, *velocities.T, omega)[0][:, 0]) > 0.5 * size
    assert outside_at_flip.sum() >= 2
    elapsed = make_plan(config).schedule.n_lammps_steps * timestep  # 5 output intervals of whole steps
    expected_x, expected_v = epicycle(elapsed, *positions.T, *velocities.T, omega)
    crossed = np.abs(expected_x[:, 0]) > 0.5 * size
    assert crossed.any()  # some particles end beyond the radial boundary (wrapped into the patch)
    final_x, final_v = frames["position"][-1], frames["velocity"][-1]
    dx = final_x[:, 0] - expected_x[:, 0]
    np.testing.assert_allclose(dx - np.round(dx / size) * size, 0.0, atol=1e-7)
    peculiar_final = final_v + np.column_stack([np.zeros(len(final_x)), 1.5 * omega * final_x[:, 0],
                                                np.zeros(len(final_x))])
    peculiar_expected = expected_v + np.column_stack([np.zeros(len(final_x)), 1.5 * omega * expected_x[:, 0],
                                                      np.zeros(len(final_x))])
    np.testing.assert_allclose(peculiar_final, peculiar_expected, rtol=0, atol=1e-9)
