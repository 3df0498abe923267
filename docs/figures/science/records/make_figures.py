"""Figs. 5 and 6 of issue 13's runs of record, from the summary.csv rows their reports committed (several of those
runs' trajectories were lost with their machines, so `ringlmp sweep report` cannot redraw them together).

Each run enters once, with the row of its longest report; the lines are split by softening. Run from the
repository root: `python docs/figures/science/records/make_figures.py` (writes next to this file).
"""
from __future__ import annotations

import csv
from pathlib import Path

from ringlmp.campaign import report_figures

HERE = Path(__file__).resolve().parent
SCIENCE = HERE.parent
# (summary.csv, run id, what the row is) of every run of record, as in docs/results.md "The runs of record"
RECORDS = (("transition/summary.csv", "e5d85a06445c", "0.32 Pa, s 1, 5 orbits"),
           ("transition_1.11Pa_2026-12-20/summary.csv", "307c741d0196", "1.11 Pa, s 1, 5 orbits"),
           ("transition_2.05Pa_2026-12-20/summary.csv", "7668a42076f9", "2.05 Pa, s 1, 5 orbits"),
           ("c7Pa_s1_s2_s4/summary.csv", "690be7eb6463", "7 Pa, s 1, 5 orbits"),
           ("c7Pa_s1_s2_s4/summary.csv", "98c85cae90aa", "7 Pa, s 2, 3 orbits"),
           ("c7Pa_s1_s2_s4/summary.csv", "3a6ff90b8cf2", "7 Pa, s 4, 3 orbits"))
NUMBERS = ("cohesion_paper_equivalent_pa", "clump_semi_major_axis_m", "clump_semi_major_axis_err_m",
           "largest_aggregate_share", "largest_aggregate_share_err",
           "clump_max_number_density_m2", "clump_max_number_density_err_m2", "tau_phys", "tau_phys_err",
           "patch.tau_dyn", "particles.density", "contact.restitution_n", "contact.softening", "orbits_done")


def record_rows() -> list[dict]:
    rows = []
    for path, run_id, _ in RECORDS:
        with open(SCIENCE / path, newline="") as handle:
            row = next(r for r in csv.DictReader(handle) if r["id"] == run_id)
        row = {**row, **{key: float(row[key]) if row.get(key) not in (None, "") else None for key in NUMBERS}}
        row["spans_patch"] = row.get("spans_patch") == "True"
        rows.append(row)
    return rows


def main() -> None:
    rows = record_rows()
    columns = report_figures.group_columns(rows, ("contact.softening",))
    report_figures.versus_cohesion(
        rows, columns, [("clump_semi_major_axis_m", "clump semi-major axis [m]"),
                        ("clump_max_number_density_m2", "max number density [m$^{-2}$]"),
                        ("largest_aggregate_share", "largest aggregate: share of particles (from 12-20)")],
        HERE / "fig5_clumps_vs_cohesion.png", "Fig. 5, runs of record (second-half means; 5 orbits at s = 1)")
    report_figures.versus_cohesion(
        rows, columns, [("tau_phys", "photometric optical depth tau_phys")], HERE / "fig6_tau_phys_vs_cohesion.png",
        "Fig. 6, runs of record", tau_plateau=True)


if __name__ == "__main__":
    main()
