"""docs/results/runs.csv (ringlmp.campaign.runs_table): final-orbit means at the paper's sampling from per-frame
rows, and the committed table is what the committed rows give."""

from __future__ import annotations

import csv
import importlib.util
from pathlib import Path

import numpy as np
import pytest

from ringlmp import from_dict
from ringlmp.campaign.report_evolution import BODY_COLUMNS, COLUMNS
from ringlmp.campaign.runs_table import COLUMNS as TABLE_COLUMNS
from ringlmp.campaign.runs_table import RunRecord, row_of, write

ROOT = Path(__file__).resolve().parents[2]


def planted(path: Path, orbits: np.ndarray, energy, with_bodies: bool = True) -> None:
    """An evolution.csv of one run 'abc' with the energy and structure given per frame, the rest constant."""
    columns = ["id", *COLUMNS, *(BODY_COLUMNS if with_bodies else ())]
    with open(path, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        for k, (t, e) in enumerate(zip(orbits, energy)):
            row = {column: 1.0 for column in columns}
            row.update(id="abc", orbits=t, kinetic_energy_j_kg=e, structure="wakes" if k % 2 else "aggregates",
                       sigma_z_m_s=2e-4, aggregates_count=1)
            if with_bodies:
                row.update(ke_body_rotation_j_kg=0.25 * e, largest_body_share=t / 10, tau_phys=0.5)
            writer.writerow(row)


def test_the_final_orbit_frames_give_the_means_and_their_spread(tmp_path):
    config = from_dict({"gravity": {"enabled": False}, "patch": {"size_m": [40.0, 40.0]}})
    orbits = np.arange(0.0, 3.0001, 0.05)
    energy = 1e-6 * (1.0 + orbits)
    planted(tmp_path / "evolution.csv", orbits, energy)
    row = row_of(RunRecord("abc", config, tmp_path / "evolution.csv", 2.0))
    final = np.array([3.0 - 2.0 / 3.0, 3.0 - 1.0 / 3.0, 3.0])
    nearest = np.array([orbits[np.abs(orbits - t).argmin()] for t in final])
    assert row["energy_per_mass"] == pytest.approx(np.mean(1e-6 * (1 + nearest)), rel=1e-12)
    assert row["energy_per_mass_sd"] == pytest.approx(np.std(1e-6 * (1 + nearest), ddof=1), rel=1e-12)
    assert row["largest_body_share"] == pytest.approx(np.mean(nearest / 10), rel=1e-12)
    assert row["body_rotation_share"] == pytest.approx(0.25, rel=1e-12)
    assert row["sigma_z_omega_r"] == pytest.approx(2e-4 / (config.physics.omega_orbit * config.physics.reference_radius))
    wakes = [np.argmin(np.abs(orbits - t)) % 2 for t in final]
    assert row["wake_frames_share"] == pytest.approx(np.mean(wakes))
    assert row["equilibrium_orbit"] == 2.0 and row["orbits"] == pytest.approx(3.0)
    assert row["contact_law"] == "pkdgrav" and row["start"] == "gaussian 2 OmegaR, 10 R, spin hill"
    assert row["gravity"] == "off" and row["restitution_n"] == config.physics.contact.restitution_n


def test_rows_without_a_quantity_or_a_final_orbit_leave_it_empty(tmp_path):
    config = from_dict({"gravity": {"enabled": False}, "patch": {"size_m": [40.0, 40.0]}})
    orbits = np.arange(0.0, 3.0001, 0.05)
    planted(tmp_path / "old.csv", orbits, np.full(len(orbits), 1e-6), with_bodies=False)
    old = row_of(RunRecord("abc", config, tmp_path / "old.csv"))
    assert old["largest_body_share"] == "" and old["tau_phys"] == "" and old["energy_per_mass"] == 1e-6
    planted(tmp_path / "short.csv", orbits[:10], np.full(10, 1e-6))
    short = row_of(RunRecord("abc", config, tmp_path / "short.csv"))
    assert short["energy_per_mass"] == "" and short["equilibrium_orbit"] == ""
    rows = write([RunRecord("abc", config, tmp_path / "old.csv")], tmp_path / "runs.csv")
    with open(tmp_path / "runs.csv", newline="") as handle:
        reader = csv.DictReader(handle)
        assert tuple(reader.fieldnames) == TABLE_COLUMNS and len(list(reader)) == len(rows) == 1


def test_the_committed_table_is_what_the_committed_rows_give(tmp_path):
    spec = importlib.util.spec_from_file_location("make_runs", ROOT / "docs" / "results" / "make_runs.py")
    make_runs = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(make_runs)
    write(make_runs.records(), tmp_path / "runs.csv")
    assert (tmp_path / "runs.csv").read_text() == (ROOT / "docs" / "results" / "runs.csv").read_text()
    with open(tmp_path / "runs.csv", newline="") as handle:
        ids = [row["run_id"] for row in csv.DictReader(handle)]
    assert len(ids) == len(set(ids)) >= 8
