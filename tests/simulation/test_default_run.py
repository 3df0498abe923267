"""The built-in default patch grows strong trailing self-gravity wakes by its end (README, "Using it"):
rms surface-density contrast >= 0.5 on lambda_c / 8 cells (a uniform layer's Poisson floor is 0.10), pitch
trailing, wavelength a fraction of lambda_c. Slow: the full default run, ~5 CPU minutes."""

from __future__ import annotations

import pytest

from ringlmp import Simulation, load
from ringlmp.analysis import SurfaceDensityContrast, Trajectory, WakeSpectrum
from ringlmp.config import DEFAULT_CONFIG_PATH


@pytest.mark.slow
def test_the_default_patch_grows_strong_trailing_wakes(tmp_path):
    with Simulation(load(DEFAULT_CONFIG_PATH), tmp_path / "run", progress=False) as sim:
        sim.run()
    trajectory = Trajectory(tmp_path / "run" / "trajectory.h5")
    last = trajectory.select([trajectory.n_frames - 1])
    contrast = SurfaceDensityContrast(last).run().results
    wakes = WakeSpectrum(last).run().results
    assert contrast.contrast[0] >= 0.5 > 4 * contrast.poisson_contrast[0]
    assert 5.0 <= wakes.pitch_angle_deg[0] <= 40.0  # trailing
    assert 0.2 <= wakes.wavelength_over_toomre[0] <= 1.0
