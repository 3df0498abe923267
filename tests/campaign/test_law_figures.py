"""docs/results/make_law_figures.py draws, as the new law, the runs it names: pkdgrav's law and start in the
2 x 2 lambda_c box, labelled with the cohesion and softening of the campaign files that define the runs, and its
verdict figure draws the table of record's numbers for both laws."""

from __future__ import annotations

import csv
import importlib.util
import math
from pathlib import Path

ROOT = Path(__file__).resolve().parents[2]


def _script(name: str):
    spec = importlib.util.spec_from_file_location(name, ROOT / "docs" / "results" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_new_law_runs_are_the_runs_it_names():
    figures = _script("make_law_figures")
    configs = figures.make_runs.configs()
    assert set(figures.NEW_RUNS) <= set(figures.make_runs.SOURCES)  # each is a run of the table of record
    for run_id in figures.NEW_RUNS:
        physics = configs[run_id].physics
        lx, ly = physics.patch_size
        assert (physics.contact.law, physics.patch.velocity_distribution) == ("pkdgrav", "uniform"), run_id
        assert physics.contact.softening in (1.0, 4.0), run_id  # the screens' and the paper's stiffness
        assert (round(lx / physics.toomre_wavelength, 6), round(ly / physics.toomre_wavelength, 6)) == (2.0, 2.0)
        assert physics.gravity.enabled and physics.contact.restitution_n == 0.8 and not physics.contact.pkdgrav_parts


def test_the_verdict_figure_draws_the_table_of_record_for_both_laws():
    figures = _script("make_law_figures")
    with open(ROOT / "docs" / "results" / "runs.csv", newline="") as handle:
        table = {row["run_id"]: row for row in csv.DictReader(handle)}
    rows = figures.sampled_rows()
    assert {row["id"] for row in rows if row["contact.law"] == "pkdgrav"} == set(figures.NEW_RUNS) & set(table)
    assert {row["id"] for row in rows if row["contact.law"] == "granular"} == {
        row["id"] for row in figures.old_summary_rows()} & set(table)
    for row in rows:
        record = table[row["id"]]
        assert row["cohesion_paper_equivalent_pa"] == float(record["cohesion_pa"])
        assert row["contact.law"] == record["contact_law"] and row["contact.softening"] == float(record["softening"])
        for column, _ in figures.SAMPLED_PANELS:
            for name in (column, f"{column}_sd"):
                assert (math.isnan(row[name]) and record[name] == "") or row[name] == float(record[name])
    # the granular 0.32 Pa rerun was lost with its machine at 2.14 of 5 orbits; the 7 Pa screen's 2.45 of 3 orbits
    # is its stop at equilibrium + 1, and every other run reached its campaign's length
    assert {row["id"] for row in rows if row["state"] == "stopped"} == {"e5d85a06445c"}
    assert {row["id"]: row["state"] for row in rows}["290f308cfecf"] == "done"
    colors = figures.group_colors(rows)
    for row in rows:  # blue (blue > red channel) for the granular law, red for pkdgrav's
        assert (colors[row["id"]][2] > colors[row["id"]][0]) == (row["contact.law"] == "granular"), row["id"]
