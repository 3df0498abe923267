"""Viscosity of a non-self-gravitating patch of identical smooth spheres with constant restitution (slow).

Compared with the dense-ring estimates Daisaka et al. (2001, Icarus 154, 296) give for the two non-gravitational
parts (docs/analysis.md, "Viscosity"): the collisional (non-local) part nu_coll ~ R^2 Omega tau, and the
translational (local) part of the kinetic theory, nu_trans = (c_x^2 / 2 Omega) 0.46 tau / (1 + tau^2) with c_x the
measured radial velocity dispersion; and with the trend of Wisdom & Tremaine (1988) and Salo (1991): the non-local
part takes over as tau grows (nu_coll / nu_trans increases with tau). Softened springs (contact.softening = 4) and
small patches (40 m x 40 m, 130-760 particles), 8 orbits, the last 5 analysed.

Run as a script to print the table of docs/records/2026-12-15_viscosity_validation.md:
    python tests/analysis/test_viscosity_validation.py OUT
"""
from __future__ import annotations

import json
import sys
from pathlib import Path

import numpy as np
import pytest

from ringlmp import Simulation, from_dict
from ringlmp.analysis.viscosity import Viscosity
from ringlmp.io.h5md import Trajectory

TAUS = (0.25, 0.5, 1.0, 1.5)
RESTITUTION = 0.5
ORBITS = 8.0
SKIP_ORBITS = 3.0


def patch(tau: float):
    return from_dict({"patch": {"size_m": [40.0, 40.0], "tau_dyn": tau, "seed": 3},
                      "contact": {"restitution_n": RESTITUTION, "restitution_t": RESTITUTION, "mu_s": 0.0,
                                  "mu_r": 0.0, "mu_t": 0.0, "softening": 4.0},
                      "gravity": {"enabled": False},
                      "run": {"orbits": ORBITS, "output_interval": "0.1 orbits", "checkpoint_interval": "2 orbits"}})


def measure(tau: float, out_dir: Path) -> dict:
    """Run (or reuse) the patch at `tau`; the viscosity parts in units of R^2 Omega and the kinetic-theory values."""
    config = patch(tau)
    trajectory_path = out_dir / "trajectory.h5"
    if not (out_dir / "status.json").is_file() or json.loads((out_dir / "status.json").read_text())["state"] != "done":
        Simulation(config, out_dir, progress=False, force=True).run().close()
    trajectory = Trajectory(trajectory_path)
    orbits = trajectory.times * config.physics.omega_orbit / (2 * np.pi)
    equilibrated = trajectory.select(np.flatnonzero(orbits >= SKIP_ORBITS))
    summary = Viscosity(equilibrated).run().summary()["in_units_r2_omega"]
    c_x = float(np.sqrt(np.nanmean(equilibrated.observable("velocity_dispersion")[:, 0] ** 2)))
    unit = config.physics.particles.radius**2 * config.physics.omega_orbit
    parts = ("translational", "collisional", "gravitational", "total")
    return {"tau": tau, "n": config.physics.n_particles, **{part: summary[part]["value"] for part in parts},
            **{f"{part}_error": summary[part]["error"] for part in parts},
            "c_x_omega_r": c_x / (config.physics.omega_orbit * config.physics.particles.radius),
            "kinetic_theory_translational": c_x**2 / (2 * config.physics.omega_orbit) * 0.46 * tau / (1 + tau**2) / unit,
            "dense_estimate_collisional": tau}


@pytest.mark.slow
def test_non_gravitating_viscosity_against_dense_ring_estimates(tmp_path):
    rows = [measure(tau, tmp_path / f"tau{tau}") for tau in TAUS]
    for row in rows:
        assert 0.5 < row["collisional"] / row["dense_estimate_collisional"] < 2.0, row
        assert 0.5 < row["translational"] / row["kinetic_theory_translational"] < 2.0, row
    ratios = [row["collisional"] / row["translational"] for row in rows]
    assert all(later > earlier for earlier, later in zip(ratios, ratios[1:])), ratios
    assert ratios[0] < 1.0 < ratios[-1], ratios


if __name__ == "__main__":
    base = Path(sys.argv[1])
    for tau in [float(t) for t in sys.argv[2:]] or TAUS:
        print(json.dumps(measure(tau, base / f"tau{tau}")), flush=True)
