"""The snapshot figure explains itself: title line from the run's config, overhead view coloured by speed, surface
density, an equal-aspect edge-on view; `ringlmp movie` writes MP4 and GIF. Images are checked for content."""

from __future__ import annotations

import numpy as np
import pytest
from matplotlib import image as plt_image
from PIL import Image

from ring_synthetic import OMEGA, box_edges, keplerian_velocities
from ringlmp.analysis.movie import MovieError, write_movie
from ringlmp.analysis.snapshot import plot_snapshot, run_metadata, snapshot_title, surface_density
from ringlmp.cli import main
from ringlmp.physics.lattice import ShearLattice

CONFIG_TOML = """[patch]\ntau_dyn = 1.4\n[particles]\ndensity = 500.0\n[contact]\nsoftening = 4.0
[cohesion]\nmodel = "bridge"\nstrength = 0.32\n"""


def has_content(path) -> bool:
    """A real picture: varied pixels and a fair share of dark (drawn) ones, not a blank or near-blank canvas."""
    pixels = plt_image.imread(path)[..., :3]
    return pixels.std() > 0.05 and (pixels.mean(axis=-1) < 0.5).mean() > 0.02


def wake_patch(n=600, seed=0, length=60.0):
    """Particles crowded into two trailing stripes (a caricature of wakes) in a thin layer."""
    rng = np.random.default_rng(seed)
    x = rng.uniform(-0.5, 0.5, n) * length
    stripe = rng.integers(0, 2, n) * 0.5 * length
    y = ((x * np.tan(np.radians(70)) + stripe + rng.normal(0, 2.0, n)) + 0.5 * length) % length - 0.5 * length
    positions = np.column_stack([x, y, rng.normal(0, 1.0, n)])
    velocities = keplerian_velocities(positions) + rng.normal(0, 1e-3, (n, 3))
    return positions, velocities


def test_title_line_names_time_and_physics():
    meta = run_metadata({"config_toml": CONFIG_TOML, "omega_orbit": OMEGA})
    title = snapshot_title(meta, time=1.5 * 2 * np.pi / OMEGA, n_particles=4215)
    for part in ("t = 1.50 orbits", "τ_dyn = 1.4", "ρ = 500 kg m⁻³", "c = 0.32 Pa (bridge)", "N = 4215",
                 "softening 4"):
        assert part in title
    assert snapshot_title(run_metadata({}), None, 7) == "N = 7"  # a converted dump without a config
    short = snapshot_title(meta, time=0.004 * 2 * np.pi / OMEGA, n_particles=7)  # a test run: not "t = 0.00"
    assert short.startswith("t = 0.004 orbits") and snapshot_title(meta, 0.0, 7).startswith("t = 0.00 orbits")


def test_surface_density_conserves_mass_and_finds_the_stripes():
    positions, _ = wake_patch()
    lattice = ShearLattice.from_edges(box_edges(60.0, 60.0, 5.0))
    sigma, extent = surface_density(positions, np.full(len(positions), 2.0), lattice, cell=3.0)
    cell_area = (extent[1] - extent[0]) * (extent[3] - extent[2]) / sigma.size
    assert sigma.sum() * cell_area == pytest.approx(2.0 * len(positions))
    assert sigma.max() > 4 * sigma.mean()  # the stripes stand out of the mean


def test_snapshot_has_content_in_every_panel(tmp_path):
    positions, velocities = wake_patch()
    path = tmp_path / "snapshot.png"
    plot_snapshot(positions, np.full(len(positions), 0.8), box_edges(60.0, 60.0, 5.0), path, title="a title",
                  velocities_hill=velocities, omega_orbit=OMEGA, masses=np.full(len(positions), 2e3))
    assert has_content(path)
    pixels = plt_image.imread(path)[..., :3].mean(axis=-1)
    height, width = pixels.shape
    top = pixels[int(0.1 * height):int(0.6 * height)]
    # both overhead panels are drawn: particles (dark discs, left) and the density map (grey levels, right)
    assert (top[:, : width // 2] < 0.5).mean() > 0.05 and top[:, width // 2:].std() > 0.1
    # equal aspect: the edge-on strip is thin for a 60 m patch with a ~5 m thick layer
    assert height < 1.2 * width


def test_the_old_callers_still_work(tmp_path):
    rng = np.random.default_rng(0)
    positions = (rng.random((200, 3)) - 0.5) * [50.0, 40.0, 2.0]
    plot_snapshot(positions, np.full(200, 0.5), box_edges(50.0, 40.0, 3.0), tmp_path / "a.png")
    plot_snapshot(positions, np.full(200, 0.5), box_edges(50.0, 40.0, 3.0), tmp_path / "b.png",
                  colors=positions[:, 0], color_label="v_x", cmap="coolwarm")
    assert has_content(tmp_path / "a.png") and has_content(tmp_path / "b.png")


@pytest.fixture
def run_file(write_trajectory):
    frames = np.array([wake_patch(n=300, seed=s, length=40.0)[0] for s in range(4)])
    return write_trajectory(frames, 0.6, box_edges(40.0, 40.0, 2.0, 50.0),
                            parameters={"config_toml": CONFIG_TOML})


@pytest.mark.parametrize("suffix", [".gif", ".mp4"])
def test_movie_has_every_frame_with_content(tmp_path, run_file, suffix):
    out = tmp_path / f"run{suffix}"
    assert main(["movie", str(run_file), "-o", str(out), "--dpi", "40"]) == 0
    if suffix == ".gif":
        with Image.open(out) as movie:
            assert movie.n_frames == 4
            movie.seek(2)
            frame = np.asarray(movie.convert("RGB"), dtype=float) / 255
    else:
        import imageio_ffmpeg
        reader = imageio_ffmpeg.read_frames(str(out))
        meta = next(reader)
        frames = [np.frombuffer(f, np.uint8).reshape(meta["size"][1], meta["size"][0], 3) for f in reader]
        assert len(frames) == 4
        frame = frames[2] / 255
    assert frame.std() > 0.05 and (frame.mean(axis=-1) < 0.5).mean() > 0.02


def test_movie_without_an_encoder_says_so_in_one_line(tmp_path, run_file, monkeypatch, capsys):
    import ringlmp.analysis.movie as movie
    monkeypatch.setattr(movie, "ffmpeg_executable", lambda: None)
    with pytest.raises(MovieError, match="no MP4 encoder"):
        write_movie(run_file, tmp_path / "run.mp4")
    assert main(["movie", str(run_file), "-o", str(tmp_path / "run.mp4")]) == 1
    error = capsys.readouterr().err.strip()
    assert error.count("\n") == 0 and "apt-get install ffmpeg" in error and not (tmp_path / "run.mp4").exists()


def test_smoothed_surface_density_continues_across_the_sheared_radial_boundary():
    lattice = ShearLattice.from_edges(box_edges(60.0, 60.0, 17.0))
    offset = lattice.shear_offset
    assert abs(offset) > 5.0  # the test needs a visible shift
    x0, y0 = 29.5, 0.0  # just inside the outer radial edge; its image enters at the inner edge at y0 + offset
    sigma, _ = surface_density(np.array([[x0, y0, 0.0]]), None, lattice, cell=2.0, smoothing=1.5)
    assert sigma.sum() * 4.0 == pytest.approx(1.0, rel=1e-3)  # the total is kept
    inner_column = sigma[0]
    y_cells = -30.0 + 2.0 * (np.arange(len(inner_column)) + 0.5)
    expected = float(lattice.wrap_azimuthal(np.array([y0 + offset]))[0])
    found = y_cells[np.argmax(inner_column)]
    assert abs((found - expected + 30.0) % 60.0 - 30.0) <= 2.0
