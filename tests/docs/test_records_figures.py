"""docs/figures/science/records/make_figures.py (Figs. 5 and 6 of issue 13's runs of record) reads the rows it says
it reads: each record's committed summary row is there, and its cohesion, softening and orbits are those its label
names; the figures redraw from them."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("records_figures",
                                              ROOT / "docs" / "figures" / "science" / "records" / "make_figures.py")
records_figures = importlib.util.module_from_spec(spec)
spec.loader.exec_module(records_figures)


def test_every_record_row_is_the_run_its_label_names():
    rows = records_figures.record_rows()
    assert len(rows) == len(records_figures.RECORDS)
    for row, (path, run_id, label) in zip(rows, records_figures.RECORDS):
        cohesion, softening, orbits = re.fullmatch(r"([\d.]+) Pa, s (\d), ([\d.]+) orbits", label).groups()
        assert row["id"] == run_id
        assert float(row["cohesion.strength"]) == pytest.approx(float(cohesion)), path
        assert row["contact.softening"] == pytest.approx(float(softening)), path
        assert row["orbits_done"] == pytest.approx(float(orbits), abs=0.01), path
        assert row["patch.tau_dyn"] == pytest.approx(1.4) and row["particles.density"] == pytest.approx(1000.0)


def test_figures_redraw_from_the_records(tmp_path, monkeypatch):
    monkeypatch.setattr(records_figures, "HERE", tmp_path)
    records_figures.main()
    for name in ("fig5_clumps_vs_cohesion.png", "fig6_tau_phys_vs_cohesion.png"):
        assert (tmp_path / name).stat().st_size > 10_000
