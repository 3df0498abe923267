"""Validation run (not in the default suite): a self-gravitating patch grows self-gravity wakes.

tau_dyn = 1.4, rho = 1000 kg m^-3, R = 1 m, no cohesion, patch 2 x 2 lambda_c, ~3 orbits. Reports the dominant wake
wavelength in lambda_c and the pitch angle per frame, and how strongly the dominant mode stands above the Poisson
noise of the same grid; published local simulations (Salo 1995; Daisaka & Ida 1999) find 0.5-1 lambda_c and
10-30 degrees. Writes RUN_DIR/wakes.json and a snapshot; docs/gravity.md ("Wakes") states the outcome, and
docs/records/2026-12-14_wake_validation.md records the runs.

    python tests/gravity/test_wakes_validation.py RUN_DIR [--orbits 3] [--softening 4] [--ranks 2] [--respa auto]
"""

from __future__ import annotations

import argparse
import json
import shutil
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the source checkout, not a stale installed copy

from ringlmp import Simulation, from_dict  # noqa: E402
from ringlmp.analysis import Trajectory  # noqa: E402
from ringlmp.analysis.wakes import WakeSpectrum, surface_density_spectrum  # noqa: E402
from ringlmp.model.plan import make_plan  # noqa: E402


def wake_contrast(frame, mass, n_grid: int = 64) -> float:
    """Power of the strongest long mode (wavelength > 4 cells) over the mean power of all modes: ~1-3 for a
    Poisson field's largest of ~n_grid^2 modes would be ~log(n_grid^2) ~ 8; wakes give much more."""
    power, k_x, k_y = surface_density_spectrum(frame.positions_hill, mass, frame.lattice, n_grid)
    k = np.hypot(k_x, k_y)
    cell = max(frame.lattice.length_radial, frame.lattice.length_azimuthal) / n_grid
    allowed = (k > 0) & (k < 2 * np.pi / (4 * cell))
    return float(power[allowed].max() / power[k > 0].mean())


def main(argv=None) -> int:
    parser = argparse.ArgumentParser()
    parser.add_argument("run_dir")
    parser.add_argument("--orbits", type=float, default=3.0)
    parser.add_argument("--softening", type=float, default=4.0)
    parser.add_argument("--ranks", type=int, default=2)
    parser.add_argument("--respa", type=lambda v: v if v == "auto" else int(v), default="auto",
                        help="contact steps per gravity step (default: ringlmp.model.gravity's choice)")
    parser.add_argument("--size", type=float, default=2.0, help="patch side in Toomre wavelengths")
    parser.add_argument("--figures", help="copy the snapshot here as wakes_snapshot.png (e.g. docs/records/wakes)")
    args = parser.parse_args(argv)
    config = from_dict({"patch": {"tau_dyn": 1.4, "size_lambda": [args.size, args.size], "seed": 11},
                        "particles": {"density": 1000.0},
                        "contact": {"softening": args.softening},
                        "gravity": {"enabled": True, "accuracy": 1e-3, "respa_inner": args.respa},
                        "run": {"orbits": args.orbits, "output_interval": "0.1 orbits",
                                "checkpoint_interval": "0.5 orbits", "ranks": args.ranks}})
    run_dir = Path(args.run_dir)
    resume = (run_dir / "status.json").is_file()
    Simulation(None if resume else config, run_dir, resume=resume).run()
    trajectory = Trajectory(run_dir / "trajectory.h5")
    spectrum = WakeSpectrum(trajectory).run().results
    contrast = [wake_contrast(trajectory[i], trajectory.mass) for i in range(len(trajectory))]
    orbits = np.asarray(spectrum.time) / config.physics.orbital_period
    late = orbits >= 0.5 * orbits.max()  # the second half of the run: wakes have formed (< 1 orbit)
    summary = {
        "n_particles": config.physics.n_particles, "patch_lambda_c": args.size, "softening": args.softening,
        "respa_inner": make_plan(config).respa_inner,
        "toomre_wavelength_m": config.physics.toomre_wavelength,
        "orbits": orbits.tolist(), "wavelength_over_lambda_c": np.asarray(spectrum.wavelength_over_toomre).tolist(),
        "pitch_angle_deg": np.asarray(spectrum.pitch_angle_deg).tolist(), "wake_contrast": contrast,
        "late_mean_wavelength_over_lambda_c": float(np.mean(np.asarray(spectrum.wavelength_over_toomre)[late])),
        "late_std_wavelength_over_lambda_c": float(np.std(np.asarray(spectrum.wavelength_over_toomre)[late])),
        "late_mean_pitch_deg": float(np.mean(np.asarray(spectrum.pitch_angle_deg)[late])),
        "late_std_pitch_deg": float(np.std(np.asarray(spectrum.pitch_angle_deg)[late])),
        "initial_contrast": contrast[0], "late_mean_contrast": float(np.mean(np.asarray(contrast)[late])),
    }
    (run_dir / "wakes.json").write_text(json.dumps(summary, indent=2))
    if args.figures:
        Path(args.figures).mkdir(parents=True, exist_ok=True)
        shutil.copy(run_dir / "snapshot.png", Path(args.figures) / "wakes_snapshot.png")
    print(json.dumps({k: v for k, v in summary.items() if not isinstance(v, list)}, indent=2))
    return 0


@pytest.mark.slow
def test_self_gravity_wakes_form_with_the_published_wavelength_and_pitch(tmp_path):
    """2 lambda_c x 2 lambda_c (29,973 particles), 2 orbits at softening 4 on 2 ranks: about 30 minutes. Wakes
    (Salo 1995; Daisaka et al. 2001) have lambda ~ 0.5-1 lambda_c and trail at 15-25 degrees."""
    assert main([str(tmp_path / "wakes"), "--orbits", "2", "--size", "2"]) == 0
    summary = json.loads((tmp_path / "wakes" / "wakes.json").read_text())
    assert 0.4 < summary["late_mean_wavelength_over_lambda_c"] < 1.0
    assert 10.0 < summary["late_mean_pitch_deg"] < 30.0
    assert summary["late_mean_contrast"] > 10.0 * summary["initial_contrast"]


if __name__ == "__main__":
    raise SystemExit(main())
