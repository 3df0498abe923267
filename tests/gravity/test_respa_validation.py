"""Validation (slow): gravity on the outer rRESPA level leaves a self-gravitating patch's physics unchanged.

A 40 m x 40 m patch (713 particles, tau 1.4, the paper's contacts at full stiffness, gravity at 1e-3) runs half an
orbit through ringlmp's own driver with `[gravity] respa_inner = 1` (run_style verlet, gravity on every contact
step) and with the automatic M, from SEEDS initial states each. Kinetic energy per unit mass (peculiar + spin) and
the three velocity dispersions, averaged over the second half of each run, must agree between the two ensembles
within their seed-to-seed scatter. One pair of runs is not enough: the two integrators give chaotic copies, and a
half-orbit mean of one copy scatters by ~4 % (seed 1 alone differs by 12 %, while copies of the same rRESPA run
that differ only in round-off, newton on or a 1 R skin, come within 3 % of Verlet; docs/gravity.md).
Run: python -m pytest -m slow tests/gravity/test_respa_validation.py (about 45 minutes on one core), or one
integrator by hand: python tests/gravity/test_respa_validation.py verlet|respa [orbits] [out_dir] [seed]
"""

from __future__ import annotations

import sys
import tempfile
from pathlib import Path

import h5py
import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the source checkout, not a stale installed copy

SIDE = 40.0  # m
ORBITS = 0.5
SEEDS = (1, 2, 3)


def run_patch(integrator: str, orbits: float = ORBITS, out_dir: Path | None = None, seed: int = 1
              ) -> dict[str, np.ndarray]:
    """Observables (time s, kinetic energy per mass J/kg, dispersions m/s) of the patch under 'verlet' or 'respa'."""
    from ringlmp import Simulation
    from ringlmp.config import Config

    inner = 1 if integrator == "verlet" else "auto"
    config = Config().replace(patch={"size_m": [SIDE, SIDE], "seed": seed}, gravity={"respa_inner": inner},
                              run={"orbits": orbits, "output_interval": "0.005 orbits",
                                   "checkpoint_interval": "0.1 orbits"})
    out_dir = Path(out_dir or tempfile.mkdtemp()) / f"{integrator}_{seed}"
    result = Simulation(config, out_dir, progress=False).run()
    with h5py.File(result.trajectory_path, "r") as h5file:
        obs = h5file["observables"]
        return {"time": obs["kinetic_energy_per_mass/time"][:],
                "energy": obs["kinetic_energy_per_mass/value"][:],
                "dispersion": obs["velocity_dispersion/value"][:]}


def mean_and_error(series: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Mean over the second half and its error from 8 block averages."""
    half = series[len(series) // 2:]
    means = np.array([b.mean(axis=0) for b in np.array_split(half, 8)])
    return half.mean(axis=0), means.std(axis=0, ddof=1) / np.sqrt(len(means))


def ensemble(integrator: str, out_dir: Path) -> dict[str, np.ndarray]:
    """Per observable, the second-half means of the SEEDS runs, shape (seeds, ...)."""
    runs = [run_patch(integrator, out_dir=out_dir, seed=seed) for seed in SEEDS]
    return {name: np.array([mean_and_error(run[name])[0] for run in runs]) for name in ("energy", "dispersion")}


@pytest.mark.slow
def test_respa_keeps_energy_and_dispersion(tmp_path):
    verlet, respa = ensemble("verlet", tmp_path), ensemble("respa", tmp_path)
    for name in ("energy", "dispersion"):
        mean_v, mean_r = verlet[name].mean(axis=0), respa[name].mean(axis=0)
        scatter = np.hypot(verlet[name].std(axis=0, ddof=1), respa[name].std(axis=0, ddof=1)) / np.sqrt(len(SEEDS))
        # 3 standard errors of the ensemble means, or 3 %
        assert np.all(np.abs(mean_v - mean_r) < np.maximum(3.0 * scatter, 0.03 * mean_v)), (name, verlet, respa)


if __name__ == "__main__":
    which = sys.argv[1]
    orbits = float(sys.argv[2]) if len(sys.argv) > 2 else ORBITS
    out = Path(sys.argv[3]) if len(sys.argv) > 3 else Path(tempfile.mkdtemp())
    seed = int(sys.argv[4]) if len(sys.argv) > 4 else 1
    out.mkdir(parents=True, exist_ok=True)
    series = run_patch(which, orbits, out, seed)
    np.savez(out / f"series_{which}.npz", **series)
    print(which, {name: mean_and_error(series[name]) for name in ("energy", "dispersion")})
