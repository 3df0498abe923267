"""Reader: exact round trip, frame selection, and clear errors on malformed files."""
import h5py
import numpy as np
import pytest

from ringlmp.analysis import Trajectory, TrajectoryError

from ring_synthetic import OMEGA, box_edges


@pytest.fixture
def three_frames(write_trajectory):
    rng = np.random.default_rng(0)
    positions = (rng.random((3, 50, 3)) - 0.5) * [100.0, 80.0, 10.0]
    spins = rng.normal(size=(3, 50, 3))
    return write_trajectory(positions, 1.0, box_edges(100.0, 80.0, 12.5), spins=spins), positions, spins


def test_round_trip_and_selection(three_frames):
    path, positions, spins = three_frames
    trajectory = Trajectory(path)
    assert trajectory.n_frames == 3 and trajectory.n_particles == 50
    assert trajectory.omega_orbit == OMEGA
    frame = trajectory[1]
    np.testing.assert_array_equal(frame.positions_hill, positions[1])
    np.testing.assert_array_equal(frame.angular_velocities_hill, spins[1])
    assert frame.lattice.shear_offset == 12.5
    assert [f.index for f in Trajectory(path, frames=slice(1, None))] == [1, 2]
    assert [f.index for f in Trajectory(path, frames=[2, 0])] == [2, 0]
    assert Trajectory(path, frames=[-1])[0].index == 2
    assert trajectory.select([0, 2]).frame_indices.tolist() == [0, 2]
    with pytest.raises(TrajectoryError, match="out of range"):
        Trajectory(path, frames=[3])


def test_missing_group_names_file_and_dataset(three_frames):
    path = three_frames[0]
    with h5py.File(path, "a") as handle:
        del handle["particles/ring/velocity"]
    with pytest.raises(TrajectoryError, match=r"trajectory\.h5.*missing '/particles/ring/velocity/value'"):
        Trajectory(path)


def test_missing_radius(three_frames):
    path = three_frames[0]
    with h5py.File(path, "a") as handle:
        del handle["particles/ring/radius"]
    with pytest.raises(TrajectoryError, match="radius"):
        Trajectory(path)


def test_mismatched_shapes(three_frames):
    path = three_frames[0]
    with h5py.File(path, "a") as handle:
        del handle["particles/ring/velocity/value"]
        handle["particles/ring/velocity/value"] = np.zeros((3, 49, 3))
    with pytest.raises(TrajectoryError, match=r"velocity/value' has shape \(3, 49, 3\)"):
        Trajectory(path)


def test_zero_frames(write_trajectory, tmp_path):
    path = write_trajectory(np.zeros((1, 4, 3)), 1.0, box_edges(10.0, 10.0))
    with h5py.File(path, "a") as handle:
        for name in ["position", "velocity", "angular_velocity", "id", "box/edges"]:
            for item in ["step", "time", "value"]:
                handle[f"particles/ring/{name}/{item}"].resize(0, axis=0)
    with pytest.raises(TrajectoryError, match="zero frames"):
        Trajectory(path)


def test_nan_frame_is_reported(three_frames):
    path = three_frames[0]
    with h5py.File(path, "a") as handle:
        handle["particles/ring/position/value"][2, 7, 0] = np.nan
    trajectory = Trajectory(path)
    trajectory[1]
    with pytest.raises(TrajectoryError, match="NaN.*position/value.*frame 2"):
        trajectory[2]


def test_truncated_and_non_hdf5(three_frames, tmp_path):
    path = three_frames[0]
    data = path.read_bytes()
    truncated = tmp_path / "truncated.h5"
    truncated.write_bytes(data[: len(data) // 3])
    with pytest.raises(TrajectoryError, match="truncated.h5"):
        trajectory = Trajectory(truncated)
        for _ in trajectory:
            pass
    text = tmp_path / "notes.h5"
    text.write_text("not hdf5")
    with pytest.raises(TrajectoryError, match="cannot open as HDF5"):
        Trajectory(text)


def test_omega_required_for_foreign_file(write_trajectory):
    path = write_trajectory(np.zeros((1, 4, 3)), 1.0, box_edges(10.0, 10.0), omega=None)
    with pytest.raises(TrajectoryError, match="omega_orbit"):
        Trajectory(path).omega_orbit
    assert Trajectory(path, omega_orbit=3e-4).omega_orbit == 3e-4


def test_foreign_diagonal_box_gets_shear_from_time(tmp_path):
    """A REBOUND-like file: fixed diagonal box, no spins, no masses, radius as an H5MD time series."""
    path = tmp_path / "rebound.h5"
    n, times = 5, np.array([0.0, 1000.0])
    length_x, length_y = 40.0, 60.0
    with h5py.File(path, "w") as handle:
        group = handle.create_group("particles/sheet")
        for name in ["position", "velocity"]:
            group[f"{name}/value"] = np.zeros((2, n, 3))
            group[f"{name}/step"] = np.array([0, 1])
            group[f"{name}/time"] = times
        group["radius/value"] = np.ones((2, n))
        group["box/edges"] = np.array([length_x, length_y, 10.0])
    trajectory = Trajectory(path, omega_orbit=OMEGA)
    assert not trajectory.has_mass
    shear = 1.5 * OMEGA * length_x * times[1]  # 60 m: wraps to 0 in [-L_y/2, L_y/2)
    expected = (shear + length_y / 2) % length_y - length_y / 2
    assert trajectory[1].lattice.shear_offset == pytest.approx(expected)
    np.testing.assert_array_equal(trajectory[0].angular_velocities_hill, 0.0)


def flaky_open(monkeypatch, failures):
    """Make the reader's first `failures` opens fail as HDF5 does on metadata in flux; return the call log."""
    from ringlmp.io.h5md import access as h5md
    real_open, calls = h5md.open_file, []

    def open_file(path, mode="r"):
        calls.append(path)
        if len(calls) <= failures:
            raise OSError("Unable to synchronously open object (addr overflow, addr = 1, size = 8, eoa = 0)")
        return real_open(path, mode)

    monkeypatch.setattr(h5md, "open_file", open_file)
    monkeypatch.setattr(h5md, "LIVE_READ_WAIT", 0.01)
    return calls


def test_a_read_meeting_a_frame_in_writing_is_retried(three_frames, monkeypatch):
    path, positions, _ = three_frames
    calls = flaky_open(monkeypatch, failures=2)  # the file was just written: it counts as live
    trajectory = Trajectory(path)
    assert len(calls) == 3 and trajectory.n_frames == 3
    flaky_open(monkeypatch, failures=1)
    np.testing.assert_allclose(trajectory[2].positions_hill, positions[2])


def test_a_damaged_file_of_a_finished_run_fails_at_once(three_frames, monkeypatch):
    import os
    path, _, _ = three_frames
    os.utime(path, (1e9, 1e9))  # last written long ago
    calls = flaky_open(monkeypatch, failures=100)
    with pytest.raises(TrajectoryError, match="addr overflow"):
        Trajectory(path)
    assert len(calls) == 1
