"""Shared test helpers: small Hill-frame H5MD starting states and synthetic trajectories, through ringlmp's writer."""

from __future__ import annotations

import numpy as np
import pytest

from ring_synthetic import OMEGA, keplerian_velocities, write_state
from ringlmp.io.h5md import H5MDWriter


@pytest.fixture
def state_file(tmp_path):
    """Factory: state_file(positions, velocities, edges, radius=1.0, density=1000.0) -> path of an H5MD start."""
    def make(positions, velocities, edges, radius=1.0, density=1000.0, name="start.h5"):
        positions = np.atleast_2d(positions)
        n = len(positions)
        radii = np.full(n, radius)
        masses = 4.0 / 3.0 * np.pi * radii**3 * density
        return write_state(tmp_path / name, positions, velocities, radii, masses, edges)
    return make


@pytest.fixture
def write_trajectory(tmp_path):
    """Factory: write frames (F, N, 3) (and image counts (F, N, 3) if given) and return the file path."""

    def write(positions, radius, edges, velocities=None, spins=None, mass=None, times=None, omega=OMEGA,
              name="trajectory.h5", parameters=None, images=None):
        positions = np.asarray(positions, dtype=float)
        if positions.ndim == 2:
            positions = positions[None]
        n_frames, n = positions.shape[:2]
        radius = np.broadcast_to(np.asarray(radius, dtype=float), (n,))
        mass = np.full(n, 1000.0) if mass is None else np.broadcast_to(mass, (n,))
        velocities = keplerian_velocities(positions, omega or OMEGA) if velocities is None else np.asarray(velocities)
        velocities = np.broadcast_to(velocities, positions.shape)
        spins = np.zeros_like(positions) if spins is None else np.broadcast_to(spins, positions.shape)
        edges = np.broadcast_to(edges, (n_frames, 3, 3))
        times = np.arange(n_frames) * 100.0 if times is None else times
        attrs = {"G": 6.674e-11, **({"omega_orbit": omega} if omega is not None else {}), **(parameters or {})}
        path = tmp_path / name
        with H5MDWriter(path, radius, mass, attrs, images=images is not None) as writer:
            for f in range(n_frames):
                writer.append(f * 10, times[f], positions[f], velocities[f], spins[f], edges[f],
                              images_hill=None if images is None else images[f])
        return path

    return write


def assert_figure_has_content(path, min_ink=0.005):
    """A PNG that shows something: not blank (pixel spread) and with ink (a fraction of non-white pixels)."""
    from matplotlib.image import imread
    pixels = imread(path)[..., :3]
    ink = (pixels.mean(axis=-1) < 0.9).mean()
    assert pixels.std() > 0.02 and ink > min_ink, f"{path} looks blank (std {pixels.std():.3g}, ink {ink:.3g})"


@pytest.fixture
def no_new_figures(monkeypatch):
    """Call it, then draw: the test fails if the drawing made a Figure (it belongs on the caller's Axes)."""
    from matplotlib.figure import Figure
    made = []
    original = Figure.__init__

    def counting(self, *args, **kwargs):
        made.append(self)
        original(self, *args, **kwargs)

    yield lambda: monkeypatch.setattr(Figure, "__init__", counting)
    assert not made, f"{len(made)} figure(s) made by a function given its Axes"


@pytest.fixture
def figure_has_content():
    """The figure-content check, as a fixture for test modules that cannot import conftest."""
    return assert_figure_has_content


@pytest.fixture
def assert_same_run_on_two_ranks():
    """Check that the 2-rank run in `two_dir` repeats the 1-rank trajectory in `one_dir` up to the round-off of
    domain decomposition (force sums in another order), and that it ran on 2 procs."""
    from pathlib import Path

    import h5py

    def check(one_dir, two_dir):
        def read(path):
            with h5py.File(Path(path) / "trajectory.h5", "r") as h5file:
                ring = h5file["particles/ring"]
                return {"step": ring["position/step"][:], "position": ring["position/value"][:],
                        "velocity": ring["velocity/value"][:]}
        a, b = read(one_dir), read(two_dir)
        np.testing.assert_array_equal(a["step"], b["step"])
        np.testing.assert_allclose(b["position"], a["position"], rtol=0, atol=1e-6)
        np.testing.assert_allclose(b["velocity"], a["velocity"], rtol=0, atol=1e-9)
        assert "on 2 procs" in (Path(two_dir) / "log.lammps").read_text()
    return check
