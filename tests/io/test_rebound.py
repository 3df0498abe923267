"""REBOUND interchange (ringlmp.io.rebound): frames and units checked against REBOUND's own shearing sheet.

Skipped when the optional extra is not installed (pip install ".[rebound]")."""

from __future__ import annotations

import numpy as np
import pytest

rebound = pytest.importorskip("rebound")

from ringlmp import from_dict  # noqa: E402
from ringlmp.cli import main  # noqa: E402
from ringlmp.config import ConfigError  # noqa: E402
from ringlmp.initial_state import initial_particles  # noqa: E402
from ringlmp.io import rebound as rb  # noqa: E402
from ringlmp.io.h5md import H5MDWriter, Trajectory  # noqa: E402
from ringlmp.physics.constants import G  # noqa: E402
from ringlmp.physics.lattice import ShearLattice  # noqa: E402

OMEGA = 1.95e-4  # s-1
LX, LY, LZ = 20.0, 40.0, 20.0  # m


def random_frame(n=40, time=1234.5, seed=1):
    rng = np.random.default_rng(seed)
    positions = rng.uniform(-0.5, 0.5, (n, 3)) * [LX, LY, 4.0]
    velocities = rng.normal(0.0, 1e-3, (n, 3))
    velocities[:, 1] += -1.5 * OMEGA * positions[:, 0]
    s = rb.shear_offset(time, OMEGA, LX, LY)
    edges = np.array([[LX, -s, 0.0], [0.0, LY, 0.0], [0.0, 0.0, LZ]])
    return positions, velocities, np.full(n, 1.0), np.full(n, 4.2e3), edges, time


def test_round_trip_keeps_the_frame_and_units(tmp_path):
    positions, velocities, radii, masses, edges, time = random_frame()
    path = rb.write(tmp_path / "sheet.bin", positions, velocities, radii, masses, edges, time, OMEGA)
    sim = rebound.Simulation(str(path))  # REBOUND's own reader
    assert (sim.integrator, sim.boundary, sim.N) == ("sei", "shear", len(radii))
    assert sim.OMEGA == OMEGA and sim.G == G and sim.t == time
    assert (sim.root_size * sim.N_root_x, sim.root_size * sim.N_root_y) == (LX, LY)
    back = rb.read(path)
    np.testing.assert_allclose(back.positions, positions, rtol=0, atol=1e-12)
    np.testing.assert_allclose(back.velocities, velocities, rtol=0, atol=1e-15)
    np.testing.assert_array_equal(back.radii, radii)
    np.testing.assert_array_equal(back.masses, masses)
    np.testing.assert_allclose(back.box_edges[:2, :2], edges[:2, :2], rtol=0, atol=1e-9)


def test_rebounds_shear_flow_and_radial_images_are_ringlmps(tmp_path):
    """Integrated by REBOUND: a particle on the shear flow stays at its x moving at -1.5 Omega x (our velocity
    convention), and one leaving through x = +L_x/2 re-enters where our lattice (rows from rb.read) puts its image."""
    time = 5000.0
    s = rb.shear_offset(time, OMEGA, LX, LY)
    edges = np.array([[LX, -s, 0.0], [0.0, LY, 0.0], [0.0, 0.0, LZ]])
    x_flow, x_edge = -6.0, 0.5 * LX - 1e-3
    positions = np.array([[x_flow, 0.0, 0.0], [x_edge, 3.0, 0.0]])
    v_cross = 2e-3  # m/s outward: crosses the boundary within dt_total
    velocities = np.array([[0.0, -1.5 * OMEGA * x_flow, 0.0], [v_cross, -1.5 * OMEGA * x_edge, 0.0]])
    sim = rb.to_simulation(positions, velocities, [0.5, 0.5], [1.0, 1.0], edges, time, OMEGA)
    sim.dt = 0.5
    duration = 2.0  # s: short against 1 / Omega, so the epicycle barely bends the path
    sim.integrate(time + duration)
    frame = rb.frame_from_simulation(sim)
    flow = frame.positions[0]
    assert flow[0] == pytest.approx(x_flow, abs=1e-9)
    assert flow[1] == pytest.approx(-1.5 * OMEGA * x_flow * duration, abs=1e-6)
    # the unwrapped straight-line position and its image by our lattice at REBOUND's new clock
    unwrapped = positions[1] + velocities[1] * duration
    lattice = ShearLattice.from_edges(frame.box_edges)
    x, y, n_radial = lattice.wrap(np.array([unwrapped[0]]), np.array([unwrapped[1]]))
    assert n_radial[0] == 1 and frame.positions[1, 0] == pytest.approx(x[0], abs=1e-6)
    assert frame.positions[1, 1] == pytest.approx(y[0], abs=1e-5)
    # and its velocity gained the image's shear, +1.5 Omega L_x (less the Coriolis turn -2 Omega v_x t, Hill's eq.)
    expected = velocities[1, 1] + 1.5 * OMEGA * LX - 2 * OMEGA * v_cross * duration
    assert frame.velocities[1, 1] == pytest.approx(expected, abs=1e-9)


def test_a_rebound_file_starts_a_run_and_a_wrong_omega_is_refused(tmp_path):
    omega = from_dict({"patch": {"size_m": [LX, LY], "tau_dyn": 0.2}, "gravity": {"enabled": False}}).omega_orbit
    positions, velocities, radii, masses, edges, time = random_frame(n=10)
    rb.write(tmp_path / "s.bin", positions, velocities, radii, masses, edges, time, omega)
    # the file must exist before the config is read: a config's initial_state is checked when it is loaded
    config = from_dict({"patch": {"size_m": [LX, LY], "tau_dyn": 0.2, "initial_state": str(tmp_path / "s.bin")},
                        "gravity": {"enabled": False}})
    state = initial_particles(config)
    np.testing.assert_allclose(state.positions, positions, atol=1e-12)
    assert state.image_offset == pytest.approx(edges[0, 1])
    assert not state.spins.any()
    rb.write(tmp_path / "s.bin", positions, velocities, radii, masses, edges, time, 2 * config.omega_orbit)
    with pytest.raises(ConfigError, match="OMEGA"):
        initial_particles(config)


def test_convert_goes_both_ways(tmp_path):
    positions, velocities, radii, masses, edges, time = random_frame(n=12)
    with H5MDWriter(tmp_path / "t.h5", radii, masses, {"omega_orbit": OMEGA}) as writer:
        writer.append(7, time, positions, velocities, np.zeros_like(positions), edges)
    assert main(["convert", str(tmp_path / "t.h5"), "-o", str(tmp_path / "t.bin")]) == 0
    assert main(["convert", str(tmp_path / "t.bin"), "-o", str(tmp_path / "back.h5")]) == 0
    back = Trajectory(tmp_path / "back.h5")
    np.testing.assert_allclose(back[0].positions_hill, positions, atol=1e-12)
    np.testing.assert_allclose(back[0].box_edges_hill[0, 1], edges[0, 1], atol=1e-9)
    assert back.omega_orbit == OMEGA


def test_rebound_box_holds_the_vertical_swing_so_free_particles_follow_the_epicycle():
    """REBOUND's z is periodic: a box shorter than the layer's vertical swing wraps particles. to_simulation sizes it
    so REBOUND's free vertical oscillation matches the analytic z(t) = z0 cos(Omega t) + (v0 / Omega) sin(Omega t)."""
    rng = np.random.default_rng(2)
    n = 50
    positions = np.column_stack([rng.uniform(-10, 10, n), rng.uniform(-20, 20, n), rng.normal(0, 1.5, n)])
    velocities = np.column_stack([np.zeros(n), -1.5 * OMEGA * positions[:, 0], rng.normal(0, 2e-3, n)])  # 10 m swings
    edges = np.array([[LX, 0.0, 0.0], [0.0, LY, 0.0], [0.0, 0.0, LZ]])
    sim = rb.to_simulation(positions, velocities, np.full(n, 0.1), np.ones(n), edges, 0.0, OMEGA)
    assert sim.root_size * sim.N_root_z >= 2 * np.hypot(positions[:, 2], velocities[:, 2] / OMEGA).max()
    sim.dt = 1e-3 * 2 * np.pi / OMEGA
    t = 0.3 * 2 * np.pi / OMEGA
    sim.integrate(t, exact_finish_time=1)
    frame = rb.frame_from_simulation(sim)
    z = positions[:, 2] * np.cos(OMEGA * t) + velocities[:, 2] / OMEGA * np.sin(OMEGA * t)
    np.testing.assert_allclose(frame.positions[:, 2], z, rtol=0, atol=1e-6)
