"""Stiffness study: how far k_n can be softened (`[contact] softening` s, cohesion rescaled to keep the escape
speed) before equilibrium dispersion, tau_phys and clump size move beyond their fluctuations.

Runs s = 1, 2, 4, 8 on a 0.5 x 0.5 lambda_c default-physics patch through the driver and summarises windows of
orbits with ringlmp.analysis. Called by ``python benchmarks/bench_performance.py --stiffness`` (results go into
RESULTS.json / RESULTS.md); not a test.
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the source checkout

from ringlmp.config import Config, from_dict  # noqa: E402
from ringlmp.lifecycle.simulation import Simulation  # noqa: E402
from ringlmp.model.plan import make_plan  # noqa: E402

TAU_DYN = 1.4


STIFFNESS_SOFTENINGS = (1.0, 2.0, 4.0, 8.0)


def stiffness_config(softening: float, orbits: float, size_lambda: float = 0.5) -> Config:
    """The stiffness-study patch: default physics on size_lambda x size_lambda Toomre wavelengths, softened by s.

    `[contact] softening` divides k_n by s^2 (dt grows by s) and the cohesion by s (ringlmp.config). respa M from
    gravity.py (33, 16, 8, 4 for s = 1, 2, 4, 8: the outer step stays ~2.4 s).
    """
    return from_dict({"patch": {"tau_dyn": TAU_DYN, "size_lambda": [size_lambda, size_lambda], "seed": 1},
                      "contact": {"softening": softening},
                      "cohesion": {"model": "bridge", "strength": 1.0},
                      "gravity": {"enabled": True, "accuracy": 1e-3},
                      "run": {"orbits": orbits, "output_interval": "0.02 orbits", "checkpoint_interval": "0.5 orbits"}})


def _coordination(frame, radius: float, margin: float = 3.0) -> tuple[float, float]:
    """Touching pairs per particle and mean overlap (m) of particles > margin from the box sides (no images)."""
    from scipy.spatial import cKDTree
    x = frame.positions_hill
    half = 0.5 * np.array([frame.box_edges_hill[0][0], frame.box_edges_hill[1][1]]) - margin
    pairs = cKDTree(x).query_pairs(2.0 * radius, output_type="ndarray")
    inner = (np.abs(x[:, 0]) < half[0]) & (np.abs(x[:, 1]) < half[1])
    pairs = pairs[inner[pairs[:, 0]] & inner[pairs[:, 1]]]
    if len(pairs) == 0:
        return 0.0, 0.0
    overlap = 2.0 * radius - np.linalg.norm(x[pairs[:, 0]] - x[pairs[:, 1]], axis=1)
    return 2.0 * len(pairs) / inner.sum(), float(overlap.mean())


def stiffness_statistics(run_dir: Path, window_orbits: tuple[float, float], n_sample: int = 10) -> dict:
    """Mean and standard deviation over frames in a window of orbits: KE per mass, sigma / (Omega R), tau_phys,
    clump axes, coordination number, mean overlap (ringlmp.analysis classes)."""
    from ringlmp.analysis.clumps import ClumpFinder
    from ringlmp.analysis.dispersion import VelocityDispersion
    from ringlmp.analysis.energy import KineticEnergy
    from ringlmp.analysis.optical_depth import OpticalDepth
    from ringlmp.io.h5md import Trajectory
    trajectory = Trajectory(run_dir / "trajectory.h5")
    omega = trajectory.omega_orbit
    energy = KineticEnergy(trajectory).run().results
    orbits = energy.time * omega / (2.0 * math.pi)
    sigma = VelocityDispersion(trajectory).run().results.sigma / omega  # units of Omega R (R = 1 m)
    selected = np.nonzero((orbits >= window_orbits[0] - 1e-9) & (orbits <= window_orbits[1] + 1e-9))[0]
    sample = selected[np.linspace(0, len(selected) - 1, min(n_sample, len(selected))).round().astype(int)]
    sampled = trajectory.select(sample)
    clumps = ClumpFinder(sampled).run().results
    contacts_ = [_coordination(sampled[i], 1.0) for i in range(sampled.n_frames)]

    def stat(values):
        values = np.asarray(values, dtype=float)
        return [float(values.mean()), float(values.std(ddof=1))]

    onset = orbits[np.argmax(sigma[:, 0] > 3.0)] if (sigma[:, 0] > 3.0).any() else None
    return {"window_orbits": list(window_orbits), "n_frames": int(len(selected)),
            "ke_per_mass": stat(energy.total[selected]),
            "sigma_over_omega_r": [stat(sigma[selected, k]) for k in range(3)],
            "tau_phys": stat(OpticalDepth(sampled, n_rays=200_000).run().results.tau_phys),
            "clump_semi_major_m": stat(clumps.semi_major_axis), "clump_semi_minor_m": stat(clumps.semi_minor_axis),
            "clump_at_branch_limit_fraction": float(np.mean(clumps.reached_limit)),
            "coordination": stat([c[0] for c in contacts_]), "mean_overlap_m": stat([c[1] for c in contacts_]),
            "collapse_onset_orbits": None if onset is None else float(onset)}


def stiffness_study(workdir: Path, orbits: float = 2.0, windows=((0.3, 1.0), (1.0, 2.0))) -> dict:
    """Run s = 1, 2, 4, 8 one after the other (driver, 1 rank) and compare them; ~40 core-minutes at 0.5 lambda_c."""
    study = {}
    for softening in STIFFNESS_SOFTENINGS:
        config = stiffness_config(softening, orbits)
        run_dir = workdir / f"s{softening:g}"
        started = time.time()
        Simulation(config, run_dir, progress=False).run()
        study[f"s{softening:g}"] = {"softening": softening, "k_n": config.physics.k_n, "timestep_s": config.contact_timestep,
                                    "cohesion_strength_pa": config.physics.cohesion_strength,
                                    "respa_inner": make_plan(config).respa_inner,
                                    "n_particles": config.physics.n_particles, "wall_s": time.time() - started,
                                    "windows": [stiffness_statistics(run_dir, w) for w in windows]}
    return study
