"""fix hill against the analytic solution of Hill's equations (epicycles with guiding-centre drift)."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from ringlmp import Simulation, from_dict

LENGTH = 40.0  # m, patch side of the single-particle tests


def epicycle(t, x0, y0, z0, vx0, vy0, vz0, omega):
    """Unwrapped analytic solution of x'' = 3W^2 x + 2W y', y'' = -2W x', z'' = -W^2 z (Hill frame)."""
    a_const = vy0 + 2.0 * omega * x0
    x_centre = 2.0 * a_const / omega
    c, s = np.cos(omega * t), np.sin(omega * t)
    x = x_centre + (x0 - x_centre) * c + vx0 / omega * s
    y = y0 - 3.0 * a_const * t - 2.0 * ((x0 - x_centre) * s + vx0 / omega * (1.0 - c))
    z = z0 * c + vz0 / omega * s
    vx = -omega * (x0 - x_centre) * s + vx0 * c
    vy = a_const - 2.0 * omega * x
    vz = -omega * z0 * s + vz0 * c
    return np.stack([x, y, z], axis=-1), np.stack([vx, vy, vz], axis=-1)


def single_particle_run(tmp_path, state_file, position, velocity, orbits, output="1 orbits"):
    edges = np.diag([LENGTH, LENGTH, 100.0])
    start = state_file(np.array([position]), np.array([velocity]), edges)
    config = from_dict({"patch": {"size_m": [LENGTH, LENGTH], "initial_state": str(start), "tau_dyn": 0.01},
                        "gravity": {"enabled": False},
                        "run": {"orbits": orbits, "output_interval": output, "checkpoint_interval": "100 orbits"}})
    Simulation(config, tmp_path / "run", progress=False).run()
    with h5py.File(tmp_path / "run" / "trajectory.h5", "r") as h5file:
        ring = h5file["particles/ring"]
        return (config, ring["position/time"][:], ring["position/value"][:, 0], ring["velocity/value"][:, 0],
                ring["box/edges/value"][:])


def jacobi(position, velocity, omega):
    """Jacobi constant per unit mass of Hill's problem, J/kg."""
    return (0.5 * np.sum(velocity**2, axis=-1) - 1.5 * omega**2 * position[..., 0] ** 2
            + 0.5 * omega**2 * position[..., 2] ** 2)


def test_epicycle_ten_orbits_at_paper_timestep(tmp_path, state_file):
    omega = from_dict({}).physics.omega_orbit
    amplitude = 5.0  # m, radial epicycle amplitude
    position = np.array([10.0, 0.0, 0.5])
    # guiding centre at x = 10 m minus the amplitude: v_y = -1.5 W x_c - ..., built from epicycle elements
    x_centre = position[0] - amplitude
    velocity = np.array([0.0, -1.5 * omega * x_centre - 2.0 * omega * amplitude, 0.3 * omega])
    config, times, pos, vel, _ = single_particle_run(tmp_path, state_file, position, velocity, orbits=10.0)
    assert config.contact_timestep == pytest.approx(0.074, rel=2e-3)
    expected_pos, expected_vel = epicycle(times, *position, *velocity, omega)
    # compare modulo the azimuthal period (the drift wraps around the patch)
    dy = (pos[:, 1] - expected_pos[:, 1] + 0.5 * LENGTH) % LENGTH - 0.5 * LENGTH
    errors = np.hypot(pos[:, 0] - expected_pos[:, 0], dy)
    errors = np.hypot(errors, pos[:, 2] - expected_pos[:, 2])
    assert len(times) >= 11 and times[-1] >= 10.0 * 2.0 * np.pi / omega * (1.0 - 1e-6)
    assert errors.max() < 1e-6 * amplitude
    np.testing.assert_allclose(vel, expected_vel, atol=1e-9 * omega * amplitude)
    e_j = jacobi(pos, vel, omega)
    assert np.max(np.abs(e_j / e_j[0] - 1.0)) < 1e-9


def test_circular_orbit_stays_put(tmp_path, state_file):
    omega = from_dict({}).physics.omega_orbit
    position = np.array([17.0, -12.0, 0.0])
    velocity = np.array([0.0, -1.5 * omega * position[0], 0.0])
    _, times, pos, vel, _ = single_particle_run(tmp_path, state_file, position, velocity, orbits=2.0,
                                               output="0.25 orbits")
    drift_y = -1.5 * omega * position[0] * times
    expected_y = (position[1] + drift_y + 0.5 * LENGTH) % LENGTH - 0.5 * LENGTH
    np.testing.assert_allclose(pos[:, 0], position[0], atol=1e-9)
    np.testing.assert_allclose((pos[:, 1] - expected_y + 0.5 * LENGTH) % LENGTH - 0.5 * LENGTH, 0.0, atol=1e-8)
    np.testing.assert_allclose(vel[:, 0], 0.0, atol=1e-12)


def test_radial_boundary_crossings_follow_unwrapped_solution(tmp_path, state_file):
    omega = from_dict({}).physics.omega_orbit
    amplitude = 30.0  # m: the epicycle spans more than the 40 m patch, so it crosses both radial edges
    position = np.array([0.0, 10.0, 0.0])
    velocity = np.array([omega * amplitude, 0.0, 0.0])  # guiding centre at x = 0: v_y = 0 at x = 0
    config, times, pos, vel, edges = single_particle_run(tmp_path, state_file, position, velocity, orbits=3.0,
                                                         output="0.01 orbits")
    expected_pos, expected_vel = epicycle(times, *position, *velocity, omega)
    images = np.round((expected_pos[:, 0] - pos[:, 0]) / LENGTH)
    assert np.count_nonzero(np.diff(images)) >= 6  # crossed the radial boundaries many times
    # the simulated particle is the analytic one shifted by k radial lattice vectors (L_x, -s(t), 0)
    shifted = expected_pos - images[:, None] * edges[:, 0, :]
    dy = (pos[:, 1] - shifted[:, 1] + 0.5 * LENGTH) % LENGTH - 0.5 * LENGTH
    np.testing.assert_allclose(pos[:, 0], shifted[:, 0], atol=1e-6)
    np.testing.assert_allclose(dy, 0.0, atol=1e-6)
    # velocity of the image: the shear flow differs by -1.5 W k L_x in v_y
    expected_vy = expected_vel[:, 1] + 1.5 * omega * images * LENGTH
    np.testing.assert_allclose(vel[:, 1], expected_vy, atol=1e-9)
    np.testing.assert_allclose(vel[:, 0], expected_vel[:, 0], atol=1e-9)
