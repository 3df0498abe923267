"""REBOUND interchange (ringlmp.io.rebound): frames and units checked against REBOUND's own shearing sheet.

Skipped when the optional extra is not installed (pip install ".[rebound]")."""

from __future__ import annotations

import numpy as np
import pytest

rebound = pytest.importorskip("rebound")

from ringlmp import from_dict  # noqa: E402
from ringlmp.cli import main  # noqa: E402
from ringlmp.config import ConfigError  # noqa: E402
from ringlmp.model.initial_state import initial_particles  # noqa: E402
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
    omega = from_dict({"patch": {"size_m": [LX, LY], "tau_dyn": 0.2}, "gravity": {"enabled": False}}).physics.omega_orbit
    positions, velocities, radii, masses, edges, time = random_frame(n=10)
    rb.write(tmp_path / "s.bin", positions, velocities, radii, masses, edges, time, omega)
    # the file must exist before the config is read: a config's initial_state is checked when it is loaded
    config = from_dict({"patch": {"size_m": [LX, LY], "tau_dyn": 0.2, "initial_state": str(tmp_path / "s.bin")},
                        "gravity": {"enabled": False}})
    state = initial_particles(config)
    np.testing.assert_allclose(state.positions, positions, atol=1e-12)
    assert state.image_offset == pytest.approx(edges[0, 1])
    assert not state.spins.any()
    rb.write(tmp_path / "s.bin", positions, velocities, radii, masses, edges, time, 2 * config.physics.omega_orbit)
    with pytest.raises(ConfigError, match="OMEGA"):
        initial_particles(config)


def ringlmp_trajectory(path, n_frames=5, n=40, clock_lag=0.0):
    """A ringlmp trajectory of a polydisperse spinning patch; frame k at t = 600 k s with the shear offset of a run
    whose clock is `clock_lag` s ahead of its time (0 for a fresh run)."""
    rng = np.random.default_rng(4)
    radii = rng.uniform(0.5, 1.5, n)
    masses = 4.0 / 3.0 * np.pi * radii**3 * rng.uniform(300.0, 900.0, n)
    with H5MDWriter(path, radii, masses, {"omega_orbit": OMEGA, "G": G, "timestep": 0.3}) as writer:
        for k in range(n_frames):
            positions, velocities, _radii, _masses, _edges, _time = random_frame(n=n, seed=10 + k)
            time = 600.0 * k
            s = rb.shear_offset(time + clock_lag, OMEGA, LX, LY)
            edges = np.array([[LX, -s, 0.0], [0.0, LY, 0.0], [0.0, 0.0, LZ]])
            writer.append(10 * k, time, positions, velocities, rng.normal(0.0, 1e-3, (n, 3)), edges)
    return Trajectory(path)


@pytest.mark.parametrize("clock_lag", [0.0, 1234.5])
def test_a_trajectory_round_trips_through_a_simulationarchive_spins_and_times_included(tmp_path, clock_lag):
    trajectory = ringlmp_trajectory(tmp_path / "t.h5", clock_lag=clock_lag)
    path = rb.write_archive(tmp_path / "sheet.bin", trajectory)
    archive = rebound.Simulationarchive(str(path))  # REBOUND's own reader: one snapshot per frame
    assert len(archive) == trajectory.n_frames
    for frame, sim in zip(trajectory, archive):
        assert (sim.integrator, sim.boundary, sim.N, sim.dt, sim.OMEGA) == ("sei", "shear", 40, 0.3, OMEGA)
        assert sim.t == pytest.approx(frame.time + clock_lag, abs=1e-6)  # REBOUND's t is the shear clock
    back = rb.read_archive(path)
    assert [frame.time for frame in back] == trajectory.times.tolist()
    for frame, got in zip(trajectory, back):
        np.testing.assert_allclose(got.positions, frame.positions_hill, rtol=0, atol=1e-12)
        np.testing.assert_array_equal(got.velocities, frame.velocities_hill)
        np.testing.assert_array_equal(got.spins, frame.angular_velocities_hill)
        np.testing.assert_array_equal(got.radii, trajectory.radius)
        np.testing.assert_array_equal(got.masses, trajectory.mass)
        np.testing.assert_allclose(got.box_edges[:2, :2], frame.box_edges_hill[:2, :2], rtol=0, atol=1e-9)
    assert rb.read(path, 2).time == trajectory.times[2]


def test_an_archive_without_its_side_file_has_zero_spins_and_a_foreign_side_file_is_refused(tmp_path):
    trajectory = ringlmp_trajectory(tmp_path / "t.h5")
    path = rb.write_archive(tmp_path / "sheet.bin", trajectory)
    side = rb.spins_path(path)
    assert side.name == "sheet.spins.npz"
    other = rb.write_archive(tmp_path / "other.bin", trajectory, frames=slice(0, 3))
    side.rename(tmp_path / "kept.npz")
    frames = rb.read_archive(path)
    assert not np.any([frame.spins for frame in frames]) and frames[1].time == trajectory.times[1]
    rb.spins_path(other).rename(side)  # another archive's spins
    with pytest.raises(rb.ReboundError, match="sheet.spins.npz.*3 frames of spins.*5 snapshots"):
        rb.read_archive(path)


def test_convert_goes_both_ways(tmp_path):
    trajectory = ringlmp_trajectory(tmp_path / "t.h5")
    assert main(["convert", str(tmp_path / "t.h5"), "-o", str(tmp_path / "t.bin")]) == 0
    assert rb.spins_path(tmp_path / "t.bin").is_file()
    assert main(["convert", str(tmp_path / "t.bin"), "-o", str(tmp_path / "back.h5")]) == 0
    back = Trajectory(tmp_path / "back.h5")
    assert back.n_frames == trajectory.n_frames and back.omega_orbit == OMEGA
    np.testing.assert_array_equal(back.times, trajectory.times)
    np.testing.assert_allclose(back[-1].positions_hill, trajectory[-1].positions_hill, atol=1e-12)
    np.testing.assert_array_equal(back[-1].angular_velocities_hill, trajectory[-1].angular_velocities_hill)
    np.testing.assert_allclose(back[-1].box_edges_hill[0, 1], trajectory[-1].box_edges_hill[0, 1], atol=1e-9)
    assert main(["convert", str(tmp_path / "t.h5"), "-o", str(tmp_path / "last.bin"), "--frames", "-1"]) == 0
    assert rb.count_snapshots(tmp_path / "last.bin") == 1
    assert rb.read(tmp_path / "last.bin").time == trajectory.times[-1]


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
