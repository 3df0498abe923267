"""analyze(): analysis.json keys, units and values on a synthetic run; figures; CLI."""
import json

import numpy as np
import pytest

from ring_synthetic import box_edges, keplerian_velocities
from ringlmp.analysis import analyze, plot_snapshot
from ringlmp.cli import main


@pytest.fixture
def run_dir(write_trajectory, tmp_path):
    """20 frames of a Poisson layer whose peculiar velocities decay onto a plateau after frame 8."""
    rng = np.random.default_rng(9)
    n, length, n_frames = 3000, 100.0, 20
    positions = np.stack([np.column_stack([(rng.random(n) - 0.5) * length, (rng.random(n) - 0.5) * length,
                                           rng.normal(0.0, 1.0, n)]) for _ in range(n_frames)])
    amplitude = 1e-3 * (1 + 9 * np.clip(1 - np.arange(n_frames) / 8, 0, None))
    v_peculiar = rng.normal(size=(n_frames, n, 3)) * amplitude[:, None, None]
    velocities = keplerian_velocities(positions) + v_peculiar
    times = np.arange(n_frames) * 300.0
    write_trajectory(positions, 0.8, box_edges(length, length, 21.0), velocities=velocities, times=times)
    return tmp_path, positions, v_peculiar


def test_analyze_writes_json_and_figures(run_dir, figure_has_content):
    directory, positions, v_peculiar = run_dir
    analysis = analyze(directory, n_rays=200_000, n_sample_frames=4)
    on_disk = json.loads((directory / "analysis.json").read_text())
    assert on_disk["clump"]["semi_major_axis"]["unit"] == "m"
    for name in analysis["figures"].values():
        figure_has_content(directory / name)
    start = 20 - analysis["frames"]["n_equilibrated"]
    assert 6 <= start <= 10  # the planted decay ends at frame 8
    expected_energy = np.mean(0.5 * np.sum(v_peculiar[start:] ** 2, axis=2))
    assert on_disk["kinetic_energy_per_mass"]["total"]["value"] == pytest.approx(expected_energy, rel=1e-10)
    tau = on_disk["optical_depth"]["tau_phys"]
    tau_dyn = 3000 * np.pi * 0.8**2 / 100.0**2
    assert abs(tau["value"] - tau_dyn) < 5 * max(tau["error"], tau["mc_error"]) + 0.03
    sigma = np.array(on_disk["velocity_dispersion"]["sigma"]["value"])
    np.testing.assert_allclose(sigma, 1e-3, rtol=0.05)
    assert set(on_disk) >= {"clump", "wakes", "toomre", "vertical", "tremaine", "equilibrium", "optical_depth"}
    assert on_disk["optical_depth"]["oblique"][0]["elevation_deg"] == 30.0


def test_cli_analyze_with_frames(run_dir, tmp_path):
    directory = run_dir[0]
    out = tmp_path / "out"
    assert main(["analyze", str(directory / "trajectory.h5"), "--frames", "10:20:2", "--out", str(out),
                 "--rays", "50000"]) == 0
    written = json.loads((out / "analysis.json").read_text())
    assert written["frames"]["n_selected"] == 5


def test_plot_snapshot(tmp_path, figure_has_content):
    rng = np.random.default_rng(0)
    positions = (rng.random((200, 3)) - 0.5) * [50.0, 40.0, 2.0]
    plot_snapshot(positions, np.full(200, 0.5), box_edges(50.0, 40.0, 3.0), tmp_path / "snapshot.png")
    assert (tmp_path / "snapshot.png").read_bytes()[:4] == b"\x89PNG"
    figure_has_content(tmp_path / "snapshot.png")


def test_analyze_names_and_skips_a_damaged_frame(run_dir, tmp_path, capsys):
    """A frame whose chunk fails its Fletcher32 checksum is named on stderr and in analysis.json, and left out."""
    import os
    import time

    import h5py
    directory = run_dir[0]
    path = directory / "trajectory.h5"
    with h5py.File(path, "r") as h5file:
        info = h5file["particles/ring/position/value"].id.get_chunk_info_by_coord((14, 0, 0))
    data = bytearray(path.read_bytes())
    data[info.byte_offset + 100: info.byte_offset + 300] = bytes(200)
    path.write_bytes(bytes(data))
    then = time.time() - 120  # a damaged file at rest, not one being written
    os.utime(path, (then, then))
    out = tmp_path / "out"
    assert main(["analyze", str(path), "--frames", "10:20:2", "--out", str(out), "--rays", "50000"]) == 0
    assert "frame 14 (step 140): /particles/ring/position/value is damaged" in capsys.readouterr().err
    written = json.loads((out / "analysis.json").read_text())
    assert written["frames"]["n_selected"] == 4
    assert written["frames"]["damaged_left_out"] == ["frame 14 (step 140): /particles/ring/position/value"]
