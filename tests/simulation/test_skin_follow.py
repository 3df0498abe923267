"""Under rRESPA the neighbour skin follows the layer (fix hill ... skin FLOOR CAP): the lists are built once per
gravity step, so a particle whose peculiar speed grows would outrun them within one (PPPM's 'Out of range atoms',
or a missed contact: benchmarks/RESULTS.md, issue 30). fix hill ends the run a step before, and the driver and the
deck continue it with a larger skin; a fixed skin that would be outrun stops the run with an error instead."""

from __future__ import annotations

import re
import subprocess
import sys

import h5py
import numpy as np
import pytest

from ringlmp import Simulation, from_dict
from ringlmp.engine import deck
from ringlmp.engine.runtime import lmp_executable, subprocess_environment
from ringlmp.io.dump import convert_dump
from ringlmp.lifecycle.simulation import SimulationError
from ringlmp.model.plan import make_plan
from ringlmp.physics.constants import SHEAR_RATE
from ringlmp.physics.hill import hill_box_edges

SIZE = 60.0  # m
SPEED = 0.0045  # m/s, the twins' starting peculiar speed (azimuthal): 2 x radial at a quarter orbit
HEIGHT = 30.0  # m, where they start at rest vertically: Omega HEIGHT = 0.0058 m/s at the midplane a quarter orbit on
TWINS_TAU = 0.0017454  # tau_dyn of two 1 m particles of 1000 kg m^-3 in SIZE x SIZE
# fix hill's margins (plugins/fix_hill.cpp): the growth of the fastest speed within the coming step, and the growth
# an advised skin allows
STOP_MARGIN, CHOICE_MARGIN = 1.25, 1.6
ENDS = re.compile(r"^fix hill: a particle moving \S+ m/s .* the run ends at step (\d+) for a larger one "
                  r"\((\S+) m advised\)", re.M)


def twins(state_file, frame="0.3 orbits", **run):
    """Two free particles on one epicycle, 30 m apart along the orbit (they never meet), starting at its radial
    extreme with peculiar speed SPEED along the orbit and HEIGHT above the midplane: their speed grows 2.4 x within
    a quarter orbit. 0.3 orbit in frames (and checkpoints) of `frame`, gravity on (rRESPA)."""
    probe = from_dict({"patch": {"size_m": [SIZE, SIZE], "tau_dyn": TWINS_TAU}})
    omega = probe.physics.omega_orbit
    positions = np.array([[0.0, -15.0, HEIGHT], [0.0, 15.0, HEIGHT]])
    velocities = np.array([[0.0, SPEED, 0.0]] * 2)  # x = 0: the flow is 0 there
    start = state_file(positions, velocities, hill_box_edges(SIZE, SIZE, make_plan(probe).box_height, 0.0))
    return probe.replace(patch={"initial_state": str(start)},
                         run={"orbits": 0.3, "output_interval": frame, "checkpoint_interval": frame,
                              **run}), positions, velocities, omega


def peculiar_speed(t, positions, velocities, omega):
    """Largest |v - v_flow| of the twins at times t (s) on their analytic epicycle (test_hill_integrator)."""
    from test_hill_integrator import epicycle  # same directory (pytest puts it on sys.path)
    x, v = epicycle(np.asarray(t)[:, None], *positions.T, *velocities.T, omega)
    v[..., 1] += SHEAR_RATE * omega * x[..., 0]
    return np.linalg.norm(v, axis=-1).max(axis=-1)


def predicted_ends(config, positions, velocities, omega):
    """[(step, advised skin m)] of fix hill's early ends, from its rule written out here: before every step n+1 a
    run ends if 2 STOP_MARGIN v(t_n) dt + 1.5 Omega (cut + skin) dt > skin; each run starts with the skin for
    CHOICE_MARGIN v (within the skin range), cut the force cutoff (0 before the first run's set-up)."""
    plan = make_plan(config)
    dt, frame, total = plan.schedule.lammps_dt, plan.schedule.output_every, plan.schedule.n_lammps_steps
    floor, cap = deck.skin_range(plan)
    shear = SHEAR_RATE * omega * dt
    speeds = peculiar_speed(np.arange(total + 1) * dt, positions, velocities, omega)

    def advised(n, cut):
        return min(cap, max(floor, (2.0 * CHOICE_MARGIN * speeds[n] * dt + shear * cut) / (1.0 - shear)))

    cut = max(plan.gravity.cutoff, 2.0 * config.physics.particles.radius)
    ends, skin = [], advised(0, 0.0)
    for n in range(1, total):
        if n % frame == 0:
            skin = advised(n, cut)
        elif 2.0 * STOP_MARGIN * speeds[n] * dt + shear * (cut + skin) > skin:
            skin = advised(n, cut)
            ends.append((n, skin))
    return ends


def observable(path, name):
    with h5py.File(path, "r") as h5file:
        return h5file[f"observables/{name}/value"][:]


def final_positions(path):
    with h5py.File(path, "r") as h5file:
        return h5file["particles/ring/position/value"][-1], h5file["particles/ring/position/step"][:]


def test_a_run_ends_before_a_speeding_particle_outruns_the_skin_and_goes_on_with_a_larger_one(tmp_path, state_file):
    """The twins' speed grows from 0.0045 to 0.0107 m/s; from ~0.0073 m/s the 0.5 m skin would not hold one 26 s
    gravity step, from ~0.0094 m/s neither would the skin then advised. The early ends come where fix hill's rule, applied to the analytic epicycle, puts them; they
    change no force (the run ends where one with a 4 m skin throughout does) and no frame's pressure means; the deck run alone by `lmp` takes
    the same steps and gives the same frames."""
    config, positions, velocities, omega = twins(state_file)
    followed = Simulation(config, tmp_path / "follow", progress=False).run()
    ends = [(int(step), float(skin)) for step, skin in ENDS.findall((tmp_path / "follow" / "log.lammps").read_text())]
    expected = predicted_ends(config, positions, velocities, omega)
    assert len(expected) >= 2 and len(ends) == len(expected), (ends, expected)
    for (step, skin), (step_expected, skin_expected) in zip(ends, expected):
        assert abs(step - step_expected) <= 1 and skin == pytest.approx(skin_expected, rel=2e-3), (ends, expected)

    wide = Simulation(config.replace(run={"neighbor_skin": 4.0}), tmp_path / "wide", progress=False).run()
    (ours, steps), (theirs, wide_steps) = final_positions(followed.trajectory_path), final_positions(wide.trajectory_path)
    np.testing.assert_array_equal(steps, wide_steps)
    np.testing.assert_allclose(ours, theirs, rtol=0, atol=1e-9)
    # fix ring/stress's interval means span the early ends: every contact step of the frame, as without them
    for part in ("translational", "gravitational"):
        np.testing.assert_allclose(observable(followed.trajectory_path, f"pressure_{part}"),
                                   observable(wide.trajectory_path, f"pressure_{part}"), rtol=1e-7, atol=0)
    from test_hill_integrator import epicycle
    elapsed = steps[-1] * make_plan(config).schedule.lammps_dt
    expected = epicycle(elapsed, *positions.T, *velocities.T, omega)[0]  # x: 60 m out (one radial wrap)
    radial = ours[:, 0] - expected[:, 0]
    np.testing.assert_allclose(radial - np.round(radial / SIZE) * SIZE, 0.0, atol=1e-5)  # (the twins' gravity)
    np.testing.assert_allclose(ours[:, 2], expected[:, 2], atol=1e-5)

    standalone = tmp_path / "standalone"
    deck_path = Simulation(config, standalone, progress=False).render()
    result = subprocess.run([str(lmp_executable()), "-in", deck_path.name, "-log", "log.lammps", "-screen", "none"],
                            cwd=standalone, env=subprocess_environment(), capture_output=True, text=True)
    assert result.returncode == 0, result.stdout + result.stderr
    assert ENDS.findall((standalone / "log.lammps").read_text()) == ENDS.findall(
        (tmp_path / "follow" / "log.lammps").read_text())
    plan = make_plan(config)
    converted = convert_dump(standalone / "dump.lammpstrj", standalone / "standalone.h5", omega,
                             plan.schedule.lammps_dt)
    alone, alone_steps = final_positions(converted)
    np.testing.assert_array_equal(alone_steps, steps)
    np.testing.assert_allclose(alone, ours, rtol=0, atol=1e-12)


def test_a_fixed_skin_that_would_be_outrun_stops_the_run_at_its_checkpoint_and_a_following_one_resumes_it(
        tmp_path, state_file):
    """run.neighbor_skin = 0.5 m fixed: the run stops before the step that could outrun it (at ~0.09 orbit), with
    an error naming the setting and its range, the checkpoint of 0.05 orbit kept; resumed with "auto", it ends where
    a run that followed the layer from the start does."""
    config, *_ = twins(state_file, frame="0.05 orbits")
    with pytest.raises(SimulationError, match=r"run\.neighbor_skin = 0\.5 allows fixed at 0\.5 m.*0 < skin <= 50 m"):
        Simulation(config.replace(run={"neighbor_skin": 0.5}), tmp_path / "fixed", progress=False).run()
    status = (tmp_path / "fixed" / "status.json").read_text()
    assert '"failed"' in status and "Out of range" not in status
    result = subprocess.run([sys.executable, "-m", "ringlmp.cli", "run", "--resume", str(tmp_path / "fixed"),
                             "--set", "run.neighbor_skin=auto"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    followed = Simulation(config, tmp_path / "follow", progress=False).run()
    (resumed, steps), (straight, straight_steps) = (final_positions(tmp_path / "fixed" / "trajectory.h5"),
                                                    final_positions(followed.trajectory_path))
    np.testing.assert_array_equal(steps, straight_steps)
    np.testing.assert_allclose(resumed, straight, rtol=0, atol=1e-9)
