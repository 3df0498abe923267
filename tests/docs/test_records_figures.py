"""docs/records/science/runs_of_record/make_figures.py (the runs of record) reads the rows it says it reads: each
record's committed summary row is there, and its cohesion, softening and run id are those its label names; the
figures and tables redraw from them, and docs/results.md holds the table they give."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
spec = importlib.util.spec_from_file_location("records_figures",
                                              ROOT / "docs" / "records" / "science" / "runs_of_record" / "make_figures.py")
records_figures = importlib.util.module_from_spec(spec)
spec.loader.exec_module(records_figures)


def test_every_record_row_is_the_run_its_label_names():
    for records, full_length in ((records_figures.RECORDS, True), (records_figures.SHORT_RECORDS, False)):
        rows = records_figures.record_rows(records)
        assert len(rows) == len(records)
        for row, (path, run_id, label) in zip(rows, records):
            cohesion, softening, labelled_id = re.fullmatch(r"([\d.]+) Pa, s (\d) \((\w{12}), 12-\d\d\)",
                                                            label).groups()
            assert row["id"] == run_id == labelled_id
            assert float(row["cohesion.strength"]) == pytest.approx(float(cohesion)), path
            assert row["contact.softening"] == pytest.approx(float(softening)), path
            assert (row["orbits_done"] >= 3.0 - 0.01) == full_length, path  # the figures' runs ran 3 orbits or more
            assert row["patch.tau_dyn"] == pytest.approx(1.4) and row["particles.density"] == pytest.approx(1000.0)


def test_figures_and_tables_redraw_from_the_records(tmp_path, monkeypatch):
    results = tmp_path / "results.md"
    results.write_text(f"before\n{records_figures.TABLE_START}\nold table\n{records_figures.TABLE_END}\nafter\n")
    monkeypatch.setattr(records_figures, "HERE", tmp_path)
    monkeypatch.setattr(records_figures, "RESULTS", results)
    records_figures.main()
    for name in ("fig5_clumps_vs_cohesion.png", "fig6_tau_phys_vs_cohesion.png", "window_contact.softening.png",
                 "window_cohesion.strength.png"):
        assert (tmp_path / name).stat().st_size > 10_000
    table = (tmp_path / "runs_of_record.md").read_text().split("\n\n")[-1].strip()
    marked = f"{records_figures.TABLE_START}\n{table}\n{records_figures.TABLE_END}"
    assert results.read_text() == f"before\n{marked}\nafter\n"
    n_runs = len(records_figures.RECORDS) + len(records_figures.SHORT_RECORDS)
    assert len(table.splitlines()) == 2 + n_runs
    # the committed docs/results.md holds the table the committed rows give (rerun the script after adding a run)
    assert marked in (ROOT / "docs" / "results.md").read_text()
