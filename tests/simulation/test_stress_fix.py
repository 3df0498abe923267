"""fix ring/stress's interval-averaged pressure tensors against independent numpy answers on the run's own frames.

With an output interval of one step under Verlet, an interval is one contact step: its translational part is
sum m v'_a v'_b / A of the frame's velocities, its collisional part the sum over touching pairs of x_ij,a F_ij,b / A
at the frame's positions (elastic frictionless spheres: F = k_n delta n exactly), its gravitational part the
direct-summation virial over the periodic images (tests/gravity/gravity_reference.py) at the frame's positions.
"""

from __future__ import annotations

import sys
from pathlib import Path

import h5py
import numpy as np
import pytest

from ringlmp import Simulation, from_dict
from ringlmp.io import h5md
from ringlmp.physics.constants import SHEAR_RATE

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "gravity"))
from gravity_reference import sheet_virial  # noqa: E402


def hot_patch(steps: int, **sections):
    """A 30 m x 30 m, tau 1.4 patch in a thin hot layer (400 particles at 60 Omega R, colliding after ~50 steps),
    no gravity, one frame per LAMMPS step."""
    data = {"patch": {"size_m": [30.0, 30.0], "tau_dyn": 1.4, "seed": 7, "initial_thickness": 6.7,
                      "velocity_dispersion": 60.0},
            "gravity": {"enabled": False, "respa_inner": 1},
            "run": {"orbits": 1.0, "output_interval": 1, "checkpoint_interval": 10 * steps}}
    for name, values in sections.items():
        data.setdefault(name, {}).update(values)
    config = from_dict(data)
    steps_per_orbit = config.physics.orbital_period / config.contact_timestep
    return config.replace(run={"orbits": steps / steps_per_orbit})


def run_frames(config, directory):
    sim = Simulation(config, directory, progress=False).run()
    sim.close()
    with h5py.File(sim.trajectory_path, "r") as h5file:
        frames = {name: h5file[f"particles/ring/{name}/value"][:] for name in ("position", "velocity", "box/edges")}
        frames.update({name: h5file[f"observables/{name}/value"][:] for name in h5md.OBSERVABLES})
        frames["mass"] = h5file["particles/ring/mass"][:]
        frames["radius"] = h5file["particles/ring/radius"][:]
    return frames


def minimum_image(positions, edges):
    """Pair separations x_i - x_j (N, N, 3) reduced by the sheared Hill lattice (rows of `edges`)."""
    d = positions[:, None, :] - positions[None, :, :]
    d -= np.round(d[..., 0] / edges[0, 0])[..., None] * edges[0]
    d[..., 1] -= np.round(d[..., 1] / edges[1, 1]) * edges[1, 1]
    return d


def test_translational_part_is_the_kinetic_tensor_of_the_frames_velocities(tmp_path):
    config = hot_patch(8)
    frames = run_frames(config, tmp_path / "run")
    omega = config.physics.omega_orbit
    area = 30.0 * 30.0
    assert np.all(np.isnan(frames["pressure_translational"][0])), "the first frame ends no interval"
    for index in range(1, len(frames["position"])):
        x, v, m = frames["position"][index], frames["velocity"][index], frames["mass"]
        v_off_flow = v.copy()
        v_off_flow[:, 1] += SHEAR_RATE * omega * x[:, 0]
        expected = np.einsum("i,ia,ib->ab", m, v_off_flow, v_off_flow) / area
        np.testing.assert_allclose(frames["pressure_translational"][index], expected, rtol=1e-10,
                                   atol=1e-12 * np.abs(expected).max())
        sigma = m.sum() / area
        assert frames["viscosity_translational"][index] == pytest.approx(expected[0, 1] / (1.5 * omega * sigma),
                                                                         rel=1e-10)
    assert np.all(frames["viscosity_gravitational"][1:] == 0.0)  # no gravity: exactly zero, not unknown


@pytest.mark.parametrize("law, kernel", [("pkdgrav", "fused"), ("granular", "fused"), ("granular", "granular")])
def test_collisional_part_is_the_contact_virial_of_the_frames_positions(tmp_path, law, kernel):
    # elastic, frictionless: the contact force is k_n delta n exactly, a function of the positions alone
    config = hot_patch(120, contact={"restitution_n": 1.0, "restitution_t": 1.0, "mu_s": 0.0, "mu_r": 0.0,
                                    "mu_t": 0.0, "law": law}, run={"contact_kernel": kernel})
    frames = run_frames(config, tmp_path / "run")
    area = 30.0 * 30.0
    contacts_seen = 0
    for index in range(1, len(frames["position"])):
        d = minimum_image(frames["position"][index], frames["box/edges"][index])
        r = np.linalg.norm(d, axis=-1)
        np.fill_diagonal(r, np.inf)
        i, j = np.nonzero(np.triu(r < 2.0 * frames["radius"][0], 1))
        contacts_seen += len(i)
        overlap = 2.0 * frames["radius"][0] - r[i, j]
        force_on_i = (config.physics.k_n * overlap / r[i, j])[:, None] * d[i, j]
        expected = np.einsum("pa,pb->ab", d[i, j], force_on_i) / area
        scale = max(np.abs(expected).max(), 1e-30)
        np.testing.assert_allclose(frames["pressure_collisional"][index], expected, rtol=0, atol=1e-9 * scale)
    assert contacts_seen > 20


def test_fused_and_granular_kernels_give_the_same_collisional_stress(tmp_path):
    """With friction, rolling and twisting (default contacts) the two kernels compute the same forces. The fused
    one sums all 9 components dx_a F_b itself; granular's LAMMPS virial holds 6 (xx yy zz, dX F_Y, dX F_Z, dY F_Z
    in LAMMPS axes: the upper triangle, separation first), mirrored into the lower one."""
    results = {kernel: run_frames(hot_patch(120, contact={"law": "granular"}, run={"contact_kernel": kernel}),
                                  tmp_path / kernel)
               for kernel in ("fused", "granular")}
    to_hill = np.array([[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 0.0, 1.0]])  # x = -Y, y = X, z = Z
    lammps = {kernel: to_hill.T @ frames["pressure_collisional"][1:] @ to_hill for kernel, frames in results.items()}
    upper = np.triu_indices(3)
    fused, granular = lammps["fused"][:, upper[0], upper[1]], lammps["granular"][:, upper[0], upper[1]]
    scale = np.abs(granular).max()
    assert scale > 0.0
    np.testing.assert_allclose(fused, granular, rtol=0, atol=1e-9 * scale)
    np.testing.assert_allclose(lammps["granular"], np.swapaxes(lammps["granular"], 1, 2), rtol=0, atol=1e-12 * scale)
    # the tangential forces make the fused tensor asymmetric (the spins' torque); granular's xy is fused's yx
    antisymmetric = lammps["fused"] - np.swapaxes(lammps["fused"], 1, 2)
    assert np.abs(antisymmetric).max() > 1e-6 * scale


def test_gravitational_part_is_the_direct_summation_virial(tmp_path):
    """Also the sign of the gravity-as-charge trick: with dielectric -1, LAMMPS's coul/long + PPPM virial is the
    attractive gravitational one (the reference is Newton's law, nothing else)."""
    config = hot_patch(3, gravity={"enabled": True, "accuracy": 1e-5, "respa_inner": 1})
    frames = run_frames(config, tmp_path / "run")
    area = 30.0 * 30.0
    index = len(frames["position"]) - 1
    edges = frames["box/edges"][index]
    x_hill = frames["position"][index]
    # LAMMPS axes X = y_hill, Y = -x_hill; lattice (L_X, 0), (xy, L_Y) with xy = -s (docs/design.md)
    positions = np.column_stack([x_hill[:, 1], -x_hill[:, 0], x_hill[:, 2]])
    virial = sheet_virial(positions, frames["mass"], edges[1, 1], edges[0, 0], -edges[0, 1])
    # Hill x_ij F_y = (-dY)(F_X), x_ij F_z = (-dY) F_Z
    expected_xy, expected_xz = -virial[1, 0] / area, -virial[1, 2] / area
    measured = frames["pressure_gravitational"][index]
    assert measured[0, 1] == pytest.approx(expected_xy, rel=2e-3)
    assert measured[1, 0] == pytest.approx(expected_xy, rel=2e-3)
    assert measured[0, 2] == pytest.approx(expected_xz, rel=2e-3)
    assert frames["viscosity_gravitational"][index] == pytest.approx(
        measured[0, 1] / (1.5 * config.physics.omega_orbit * frames["mass"].sum() / area))


def test_gravitational_part_sampled_every_k_steps_is_the_mean_of_those_steps(tmp_path, monkeypatch):
    """gravity_every K (the plan's ~500 samples per orbit): an interval's gravitational mean is the mean of the
    every-step values at its steps divisible by K; the other parts still average every step."""
    from ringlmp.model import plan as run_plan
    gravity = {"enabled": True, "accuracy": 1e-4, "respa_inner": 1}
    every_step = run_frames(hot_patch(24, gravity=gravity), tmp_path / "every")
    config = hot_patch(24, gravity=gravity).replace(run={"output_interval": 12})
    steps_per_orbit = config.physics.orbital_period / config.contact_timestep
    monkeypatch.setattr(run_plan, "GRAVITY_VIRIAL_SAMPLES_PER_ORBIT", steps_per_orbit / 4)
    assert run_plan.make_plan(config).schedule.gravity_virial_every == 4
    sampled = run_frames(config, tmp_path / "sampled")
    for frame, last_step in ((1, 12), (2, 24)):
        steps = np.arange(last_step - 11, last_step + 1)
        expected = every_step["pressure_gravitational"][steps[steps % 4 == 0]].mean(axis=0)
        np.testing.assert_allclose(sampled["pressure_gravitational"][frame], expected, rtol=1e-9)
        np.testing.assert_allclose(sampled["pressure_translational"][frame],
                                   every_step["pressure_translational"][steps].mean(axis=0), rtol=1e-9)


def test_contact_parts_sampled_every_j_contact_steps_are_the_mean_of_those_steps(tmp_path, monkeypatch):
    """contact_every J (the plan's ~6 samples per contact in long output intervals): an interval's translational
    and collisional means are the means of the every-step values at the 1st, (J+1)-th, ... contact steps of the run;
    the trajectory is the same as sampling every step (the fix changes no force)."""
    from ringlmp.model import plan as run_plan
    contact = {"restitution_n": 1.0, "restitution_t": 1.0, "mu_s": 0.0, "mu_r": 0.0, "mu_t": 0.0}
    every_step = run_frames(hot_patch(120, contact=contact), tmp_path / "every")
    config = hot_patch(120, contact=contact).replace(run={"output_interval": 40})
    per_contact = config.physics.contact_duration / config.contact_timestep
    monkeypatch.setattr(run_plan, "STRESS_SAMPLES_PER_CONTACT", per_contact / 4)
    monkeypatch.setattr(run_plan, "STRESS_MIN_SAMPLES", 10)
    assert run_plan.make_plan(config).schedule.stress_every == 4
    sampled = run_frames(config, tmp_path / "sampled")
    np.testing.assert_array_equal(sampled["position"][-1], every_step["position"][-1])
    collisional_seen = 0.0
    for frame, last_step in ((1, 40), (2, 80), (3, 120)):
        steps = np.arange(last_step - 39, last_step + 1)
        chosen = steps[(steps - 1) % 4 == 0]
        for part in ("pressure_translational", "pressure_collisional"):
            expected = every_step[part][chosen].mean(axis=0)
            scale = np.abs(expected).max()
            np.testing.assert_allclose(sampled[part][frame], expected, rtol=0, atol=1e-9 * scale)
        all_steps = every_step["pressure_collisional"][steps].mean(axis=0)
        if np.abs(all_steps).max() > 0.0:  # contacts in the interval: not the mean over all its steps
            collisional_seen += 1
            assert not np.allclose(sampled["pressure_collisional"][frame], all_steps, rtol=1e-6)
    assert collisional_seen >= 2


def test_a_resumed_run_samples_the_contact_steps_an_uninterrupted_one_does(tmp_path, monkeypatch):
    """The sampled contact steps follow the LAMMPS clock: stopped at a checkpoint and resumed, a run's interval
    means are those of the uninterrupted run."""
    from ringlmp.model import plan as run_plan
    config = hot_patch(120, contact={"restitution_n": 1.0, "restitution_t": 1.0, "mu_s": 0.0, "mu_r": 0.0,
                                     "mu_t": 0.0}).replace(run={"output_interval": 40, "checkpoint_interval": 40})
    monkeypatch.setattr(run_plan, "STRESS_SAMPLES_PER_CONTACT",
                        config.physics.contact_duration / config.contact_timestep / 3)
    monkeypatch.setattr(run_plan, "STRESS_MIN_SAMPLES", 10)
    assert run_plan.make_plan(config).schedule.stress_every == 3
    whole = run_frames(config, tmp_path / "whole")
    out = tmp_path / "resumed"
    with Simulation(config, out, progress=False) as sim:
        sim.run_to_step(40)
    with Simulation(None, out, resume=True, progress=False) as sim:
        sim.run()
    with h5py.File(out / "trajectory.h5", "r") as h5file:
        steps = list(h5file["observables/pressure_collisional/step"][:])
        resumed = {part: h5file[f"observables/{part}/value"][:] for part in
                   ("pressure_translational", "pressure_collisional")}
    assert steps == [0, 40, 80, 120]
    for part, values in resumed.items():
        scale = np.abs(whole[part][1:]).max()
        assert scale > 0.0
        np.testing.assert_allclose(values[1:], whole[part][1:], rtol=0, atol=1e-9 * scale)
