"""The sweep report's per-frame rows (ringlmp.campaign.report_evolution) carry the touching bodies' energy split
and mass function as new columns; rows without them (the records' format) are written and read back unchanged."""

from __future__ import annotations

import numpy as np
import pytest

from ring_synthetic import OMEGA, box_edges, keplerian_velocities
from ringlmp.campaign.report_evolution import (BODY_COLUMNS, COLUMNS, RunEvolution, read_evolution, run_evolution,
                                               write_evolution)


def test_rows_hold_the_touching_bodies_split_and_mass_function(write_trajectory, tmp_path):
    """A 10 x 6 block of touching spheres (1.9 m apart) spinning rigidly at Omega about z among 40 loners, in
    Keplerian flow: the body's energy is rotation, the loners' peculiar motion translation; the parts add up to E/M."""
    i, j = np.meshgrid(np.arange(10), np.arange(6), indexing="ij")
    offsets = np.column_stack([1.9 * (i.ravel() - 4.5), 1.9 * (j.ravel() - 2.5), np.zeros(60)])
    loners = np.column_stack([np.linspace(-140.0, 140.0, 40), np.full(40, 60.0), np.zeros(40)])
    positions = np.vstack([offsets, loners])
    velocities = keplerian_velocities(positions, OMEGA)
    velocities[:60] = np.cross([0.0, 0.0, OMEGA], offsets)  # centre at x = 0: no shear velocity there
    velocities[60:, 0] += 1e-3
    velocities[60:, 2] = 1e-4 * np.where(np.arange(40) % 2, 1.0, -1.0)
    path = write_trajectory(np.stack([positions, positions]), 1.0, box_edges(300.0, 200.0),
                            velocities=np.stack([velocities, velocities]), times=np.array([0.0, 100.0]))
    rows = run_evolution(path)
    for row in rows:
        assert set(BODY_COLUMNS) <= set(row)
        parts = [row[c] for c in ("ke_body_translation_j_kg", "ke_body_rotation_j_kg", "ke_in_bodies_j_kg",
                                  "ke_spin_j_kg")]
        assert sum(parts) == pytest.approx(row["kinetic_energy_j_kg"], rel=1e-9)
        assert row["ke_body_translation_j_kg"] == pytest.approx(0.5 * (1e-6 + 1e-8) * 40 / 100, rel=1e-9)
        assert row["ke_in_bodies_j_kg"] == pytest.approx(0.0, abs=1e-12 * row["kinetic_energy_j_kg"])
        assert row["largest_body_share"] == pytest.approx(0.6)
    paths = write_evolution([RunEvolution("run", {"id": "a"}, rows, 2e-4)], tmp_path, times_orbits=(0.0,))
    read_back = read_evolution(paths["csv"], "a")
    assert [row["structure"] for row in read_back] == [row["structure"] for row in rows]
    for got, wrote in zip(read_back, rows, strict=True):
        numbers = {key: value for key, value in wrote.items() if key != "structure"}
        assert {key: value for key, value in got.items() if key != "structure"} == pytest.approx(numbers, nan_ok=True)


def test_rows_without_the_body_columns_round_trip(tmp_path):
    row = {column: 0.5 for column in COLUMNS if column not in ("structure", "aggregates_count")}
    row.update(structure="wakes", aggregates_count=2, orbits=1.0)
    paths = write_evolution([RunEvolution("old", {"id": "b"}, [row], 2e-4)], tmp_path, times_orbits=(1.0,))
    assert not set(BODY_COLUMNS) & set(paths["csv"].read_text().splitlines()[0].split(","))
    assert read_evolution(paths["csv"], "b") == [row]
