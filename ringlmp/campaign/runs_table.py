"""The table of record (docs/results/runs.csv): a row per run, each number the mean over the run's final orbit at
the paper's sampling (three frames, t_end - 2/3, - 1/3 and t_end orbits: ringlmp.analysis.final_orbit) of the
committed per-frame rows (a report's evolution.csv), with its standard deviation (ddof = 1) in a `_sd` column.

A quantity the rows do not have (rows of a report written without its column: the bodies of touching particles,
the energy split, tau_phys) is left empty; so is a run shorter than the final-orbit sampling needs. Units:
energy per mass J/kg, sigma_z in Omega R, bodies per lambda_c^2.
"""

from __future__ import annotations

import csv
import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ringlmp.analysis.final_orbit import final_orbit_frames
from ringlmp.campaign.report_evolution import read_evolution
from ringlmp.config import Config

IDENTITY = ("run_id", "contact_law", "softening", "cohesion_pa", "patch_lambda_x", "patch_lambda_y", "n_particles",
            "start", "gravity", "restitution_n", "orbits", "equilibrium_orbit")
MEANS = ("largest_body_share", "bodies_per_lambda2", "tau_phys", "energy_per_mass", "body_rotation_share",
         "sigma_z_omega_r", "wake_frames_share")
COLUMNS = IDENTITY + tuple(name for mean in MEANS for name in (mean, f"{mean}_sd"))


@dataclass(frozen=True)
class RunRecord:
    """Where one run of record is: its config, its evolution.csv and its equilibrium start [orbits] (None: none
    found)."""

    run_id: str
    config: Config
    evolution: Path
    equilibrium_orbit: float | None = None


def start_name(config: Config) -> str:
    """The start of a fresh run, in words: "gaussian 2 OmegaR" or "uniform 1 OmegaR", "10 R", the spin frame."""
    patch = config.physics.patch
    width = patch.velocity_half_width if patch.velocity_distribution == "uniform" else patch.velocity_dispersion
    return f"{patch.velocity_distribution} {width:g} OmegaR, {patch.initial_thickness:g} R, spin {patch.initial_spin}"


def _per_frame(rows: list[dict], config: Config) -> dict[str, np.ndarray]:
    """Each MEANS quantity per row (NaN where the row lacks what it needs)."""
    def column(name):
        return np.array([row.get(name, math.nan) for row in rows], dtype=float)

    omega_r = config.physics.omega_orbit * config.physics.reference_radius
    energy = column("kinetic_energy_j_kg")
    return {"largest_body_share": column("largest_body_share"),
            "bodies_per_lambda2": column("large_bodies_per_lambda_c2"), "tau_phys": column("tau_phys"),
            "energy_per_mass": energy, "body_rotation_share": column("ke_body_rotation_j_kg") / energy,
            "sigma_z_omega_r": column("sigma_z_m_s") / omega_r,
            "wake_frames_share": np.array([row["structure"] == "wakes" for row in rows], dtype=float)}


def row_of(record: RunRecord) -> dict:
    """The table's row of one run."""
    config = record.config
    rows = sorted(read_evolution(record.evolution, record.run_id), key=lambda row: row["orbits"])
    lx, ly = config.physics.patch_size
    row = {"run_id": record.run_id, "contact_law": config.physics.contact.law, "softening": config.physics.contact.softening,
           "cohesion_pa": config.physics.cohesion.strength, "patch_lambda_x": lx / config.physics.toomre_wavelength,
           "patch_lambda_y": ly / config.physics.toomre_wavelength, "n_particles": config.physics.n_particles,
           "start": start_name(config), "gravity": "on" if config.physics.gravity.enabled else "off",
           "restitution_n": config.physics.contact.restitution_n, "orbits": rows[-1]["orbits"] if rows else math.nan,
           "equilibrium_orbit": "" if record.equilibrium_orbit is None else record.equilibrium_orbit}
    try:
        orbits = np.array([r["orbits"] for r in rows])
        chosen = final_orbit_frames(orbits * 2.0 * math.pi, 1.0)  # times in units of 1/Omega
    except ValueError:
        chosen = None
    for name, values in _per_frame(rows, config).items():
        sample = values[chosen] if chosen is not None else np.array([])
        ok = sample.size == 3 and np.all(np.isfinite(sample))
        row[name] = float(np.mean(sample)) if ok else ""
        row[f"{name}_sd"] = float(np.std(sample, ddof=1)) if ok else ""
    return row


def _text(value) -> str:
    return f"{value:.6g}" if isinstance(value, float) else str(value)


def write(records: list[RunRecord], path: Path) -> list[dict]:
    """Write the table of `records` to `path` (csv, COLUMNS); return its rows."""
    rows = [row_of(record) for record in records]
    path.parent.mkdir(parents=True, exist_ok=True)
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=COLUMNS, lineterminator="\n")
        writer.writeheader()
        writer.writerows({key: _text(value) for key, value in row.items()} for row in rows)
    return rows
