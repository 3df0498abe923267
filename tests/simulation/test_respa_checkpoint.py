"""A checkpoint under rRESPA holds every particle inside the box with its velocity for where it is: the lists (and
the wrap into the box) come at the start of a gravity step, so a particle crossing the radial boundary within the
checkpoint's step lies outside the box when LAMMPS writes it, and read_restart maps it back without the shear
velocity change of remap v (1.5 Omega L_Y: a resumed 2 x 2 lambda_c patch had one particle at 0.075 m/s off the
flow). fix hill wraps the atoms itself at such a step."""

from __future__ import annotations

import subprocess
import sys

import h5py
import numpy as np
import pytest
from ring_synthetic import write_state

from ringlmp import Simulation, from_dict
from ringlmp.engine import deck
from ringlmp.engine.runtime import new_lammps
from ringlmp.model.plan import make_plan
from ringlmp.physics.hill import (hill_box_edges, image_velocity_shift, radial_image_slips,
                                  unremapped_radial_crossings)

SIZE = 60.0  # m
RADIAL_SPEED = 0.002  # m/s outward: 0.05 m per 26 s gravity step
PER_PARTICLE_TAU = 0.0008727  # tau_dyn of one 1 m particle of 1000 kg m^-3 in SIZE x SIZE


def last_frame(path):
    with h5py.File(path, "r") as h5file:
        ring = h5file["particles/ring"]
        return ring["position/step"][-1], ring["position/value"][-1], ring["velocity/value"][-1]


def crossing_patch(directory, checkpoint_step=40, n=6):
    """Free particles 10 m apart along the orbit, moving outward at 2 mm/s, one crossing x = L/2 halfway through the
    gravity step that ends at `checkpoint_step`, the others 3 steps apart before and after it; 2 checkpoints'
    worth of steps, a checkpoint (and frame) every `checkpoint_step`; the start in `directory`."""
    probe = from_dict({"patch": {"size_m": [SIZE, SIZE], "tau_dyn": n * PER_PARTICLE_TAU}})
    omega, plan = probe.physics.omega_orbit, make_plan(probe)
    dt = plan.schedule.lammps_dt
    # particle k crosses x = L/2 at (K - 0.5 + 3 (k - 1)) gravity steps (the radial epicycle's slowing is < 1e-3)
    crossing = (checkpoint_step - 0.5 + 3.0 * (np.arange(n) - 1)) * dt
    x = SIZE / 2 - RADIAL_SPEED * crossing
    positions = np.column_stack([x, -25.0 + 10.0 * np.arange(n), np.zeros(n)])
    velocities = np.column_stack([np.full(n, RADIAL_SPEED), -1.5 * omega * x, np.zeros(n)])
    directory.mkdir(parents=True, exist_ok=True)
    radii = np.ones(n)
    start = write_state(directory / "start.h5", positions, velocities, radii, 4.0 / 3.0 * np.pi * radii**3 * 1000.0,
                        hill_box_edges(SIZE, SIZE, plan.box_height, 0.0))
    config = probe.replace(patch={"initial_state": str(start)},
                           run={"orbits": 2 * checkpoint_step / plan.schedule.lammps_steps_per_orbit,
                                "output_interval": checkpoint_step, "checkpoint_interval": checkpoint_step})
    assert make_plan(config).respa_inner > 1 and make_plan(config).schedule.n_lammps_steps == 2 * checkpoint_step
    return config


@pytest.fixture(scope="module")
def crossing(tmp_path_factory):
    """(config, last frame of its straight run) of crossing_patch, shared by the resume tests."""
    directory = tmp_path_factory.mktemp("crossing")
    config = crossing_patch(directory)
    straight = Simulation(config, directory / "straight", progress=False).run()
    return config, last_frame(straight.trajectory_path)


def half_run_and_resume(config, directory, between=None):
    """Run `config` to its first checkpoint in `directory`, call between(checkpoint path), resume to the end with
    `ringlmp run --resume`; its stderr."""
    with Simulation(config, directory, progress=False) as sim:
        sim.run(to_orbits=config.run.orbits / 2)
    if between is not None:
        between(next(directory.glob("checkpoint.*.restart")))
    result = subprocess.run([sys.executable, "-m", "ringlmp.cli", "run", "--resume", str(directory)],
                            capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    return result.stderr


def test_a_particle_crossing_the_radial_boundary_in_the_checkpoint_step_resumes_on_its_orbit(tmp_path, crossing):
    """A particle crosses x = L/2 within the first checkpoint's gravity step (step K): a run stopped at K and
    resumed ends where a straight run does (1e-9 m, 1e-12 m/s); with the crossing particle's velocity 1.5 Omega
    L_Y off it would be metres away (57 m before fix hill wrapped the atoms at checkpoints)."""
    config, (step, x_straight, v_straight) = crossing
    half_run_and_resume(config, tmp_path / "resumed")
    step_resumed, x_resumed, v_resumed = last_frame(tmp_path / "resumed" / "trajectory.h5")
    assert step == step_resumed
    assert np.sum(x_straight[:, 0] < 0.0) >= 3  # the crossers were wrapped to the inner edge
    np.testing.assert_allclose(x_resumed, x_straight, rtol=0, atol=1e-9)
    np.testing.assert_allclose(v_resumed, v_straight, rtol=0, atol=1e-12)


def shear_one_particle(config, checkpoint, shift_y):
    """Rewrite `checkpoint` with particle 2's Hill v_y (LAMMPS v_X) changed by shift_y m/s."""
    lmp = new_lammps(["-log", "none", "-screen", "none"])
    lmp.commands_string(deck.render_deck(make_plan(config), standalone=False, restart_file=str(checkpoint)))
    lmp.commands_string(f"variable sheared equal vx[2]+{shift_y!r}\nset atom 2 vx ${{sheared}}\n"
                        f"write_restart {checkpoint}")
    lmp.close()


def test_a_checkpoint_written_before_the_wrap_is_mended_from_the_frame_at_its_step(tmp_path, crossing):
    """Such a checkpoint (as written before 2026-12-24) holds the crossing particle with its velocity one radial
    image's shear velocity off: made here by shifting a particle's v_X (LAMMPS X = Hill y) in a good checkpoint. The
    resume sets it back from the trajectory's frame at the checkpoint's step, says so, and the run ends where a
    straight one does."""
    config, (_, x_straight, _) = crossing
    shift = image_velocity_shift(config.physics.omega_orbit, SIZE)
    told = half_run_and_resume(config, tmp_path / "mended",
                               between=lambda checkpoint: shear_one_particle(config, checkpoint, shift))
    assert "1 particle(s) across the radial boundary" in told and "off the frame at step" in told
    _, x_mended, _ = last_frame(tmp_path / "mended" / "trajectory.h5")
    np.testing.assert_allclose(x_mended, x_straight, rtol=0, atol=1e-9)


def test_without_its_frame_such_a_checkpoint_is_mended_from_the_shear_flow(tmp_path, crossing):
    """A parked state resumed on a fresh machine has no trajectory frame at its step. The crossing particle (just
    inside x = -L/2, moving inward) as read_restart left it, with the velocity of the image at +L/2 (v_y one shift
    below the flow where it sits), is read off the shear flow, set back, and the run ends where a straight one
    does; a shift of the other sign (not what read_restart makes) is left alone and the run ends elsewhere."""
    config, (_, x_straight, _) = crossing
    shift = image_velocity_shift(config.physics.omega_orbit, SIZE)

    def as_parked(shift_y):
        def between(checkpoint):
            shear_one_particle(config, checkpoint, shift_y)
            (checkpoint.parent / "trajectory.h5").unlink()
        return between

    told = half_run_and_resume(config, tmp_path / "mended", between=as_parked(-shift))
    assert "1 particle(s) across the radial boundary" in told and "off the shear flow" in told
    _, x_mended, _ = last_frame(tmp_path / "mended" / "trajectory.h5")
    np.testing.assert_allclose(x_mended, x_straight, rtol=0, atol=1e-9)
    told = half_run_and_resume(config, tmp_path / "kept", between=as_parked(+shift))
    assert "across the radial boundary" not in told
    _, x_kept, _ = last_frame(tmp_path / "kept" / "trajectory.h5")
    assert np.abs(x_kept - x_straight).max() > 1.0


def test_unremapped_crossings_are_inward_movers_at_the_edge_one_shift_off_the_flow():
    """Written out in numpy for a 200 m patch: only a particle inside the edge by less than two steps' radial
    travel, moving inward, whose velocity is the flow of the image it came from (to a quarter shift) is flagged,
    with the sign of its side."""
    omega, length, dt = 2.0e-4, 200.0, 10.0
    shift = 1.5 * omega * length  # 0.06 m/s
    flow = lambda x: -1.5 * omega * x  # noqa: E731
    # (x, u_x, u_y): u peculiar, at x = -99.99 the image of +L/2 gives u_y = -shift
    cases = [(-99.99, 0.002, -shift, -1), (99.995, -0.001, shift + 0.003, 1), (-99.99, -0.002, -shift, 0),
             (-99.0, 0.002, -shift, 0), (-99.99, 0.002, shift, 0), (-99.99, 0.002, -0.5 * shift, 0),
             (10.0, 0.002, -shift, 0), (99.999, -0.0005, 0.001, 0)]
    positions = np.array([[x, 0.0, 0.0] for x, _, _, _ in cases])
    velocities = np.array([[ux, flow(x) + uy, 0.0] for x, ux, uy, _ in cases])
    np.testing.assert_array_equal(unremapped_radial_crossings(positions, velocities, omega, length, dt),
                                  [k for *_, k in cases])


def test_radial_image_slips_are_whole_shifts_of_y_alone():
    recorded = np.array([[1e-3, 2e-3, 0.0], [0.0, -0.01, 1e-4], [5e-4, 0.0, 0.0], [0.0, 0.0, 0.0]])
    shift = 0.0758
    velocities = recorded + np.array([[0.0, shift, 0.0], [0.0, -2 * shift, 0.0], [1e-6, shift, 0.0],
                                      [0.0, 0.5 * shift, 0.0]])
    np.testing.assert_array_equal(radial_image_slips(velocities, recorded, shift), [1, -2, 0, 0])
