"""Figs. 5 and 6 of issue 13's runs of record, from the summary.csv rows their reports committed (several of those
runs' trajectories were lost with their machines, so `ringlmp sweep report` cannot redraw them together), and the
softening trend over one window of orbits for every run (window.md, window_*.png) and, per cohesion run at several
softenings, the runs side by side at equal times (softening_<c>Pa/: equal_time.md, evolution.png), from their
evolution.csv rows.

Each run enters once, with the row of its longest report; the lines are split by softening. Run from the
repository root: `python docs/records/science/runs_of_record/make_figures.py` (writes next to this file).
"""
from __future__ import annotations

import csv
from pathlib import Path

from ringlmp.campaign import report_figures
from ringlmp.campaign.report_evolution import RunEvolution, read_evolution, write_evolution
from ringlmp.campaign.report_tables import OVERVIEW_NOTE, overview_table
from ringlmp.campaign.report_window import write_window
from ringlmp.config import from_dict

HERE = Path(__file__).resolve().parent
SCIENCE = HERE.parent
# (summary.csv, run id, what the row is) of every run of record, as in docs/results.md "The runs of record"
RECORDS = (("transition/summary.csv", "e5d85a06445c", "0.32 Pa, s 1 (e5d85a06445c, 12-15)"),
           ("transition_1.11Pa_2026-12-20/summary.csv", "307c741d0196", "1.11 Pa, s 1 (307c741d0196, 12-20)"),
           ("softening_2026-12-22/summary.csv", "10bc2c49cdb5", "1.11 Pa, s 2 (10bc2c49cdb5, 12-22)"),
           ("softening_2026-12-22/summary.csv", "282be79af255", "1.11 Pa, s 4 (282be79af255, 12-22)"),
           ("transition_2.05Pa_2026-12-20/summary.csv", "7668a42076f9", "2.05 Pa, s 1 (7668a42076f9, 12-20)"),
           ("c7Pa_s1_s2_s4/summary.csv", "690be7eb6463", "7 Pa, s 1 (690be7eb6463, 12-20)"),
           ("c7Pa_s1_s2_s4/summary.csv", "98c85cae90aa", "7 Pa, s 2 (98c85cae90aa, 12-19)"),
           ("c7Pa_s1_s2_s4/summary.csv", "3a6ff90b8cf2", "7 Pa, s 4 (3a6ff90b8cf2, 12-19)"))
# runs in the table only: stopped short of the others' length (1.1 and 1.5 orbits), so not in the figures
SHORT_RECORDS = (("softening/summary.csv", "20518985f8af", "2.05 Pa, s 2 (20518985f8af, 12-18)"),
                 ("softening/summary.csv", "c55b722ab2f0", "2.05 Pa, s 4 (c55b722ab2f0, 12-18)"))
RESULTS = SCIENCE.parents[1] / "results.md"  # its runs-of-record table is written between these two lines:
TABLE_START = "<!-- runs of record: written by docs/records/science/runs_of_record/make_figures.py -->"
TABLE_END = "<!-- end of the runs of record -->"
# (evolution.csv, run id) of every softening-1, 2, 4 run with frames over WINDOW_ORBITS
EVOLUTIONS = (("transition_0.32Pa_2026-12-20/evolution.csv", "e5d85a06445c"),
              ("transition_1.11Pa_2026-12-20/evolution.csv", "307c741d0196"),
              ("softening_2026-12-22/evolution.csv", "10bc2c49cdb5"),
              ("softening_2026-12-22/evolution.csv", "282be79af255"),
              ("transition_2.05Pa_2026-12-20/evolution.csv", "7668a42076f9"),
              ("c7Pa_s1_s2_s4/evolution.csv", "690be7eb6463"),
              ("c7Pa_s1_s2_s4/evolution.csv", "98c85cae90aa"),
              ("c7Pa_s1_s2_s4/evolution.csv", "3a6ff90b8cf2"))
WINDOW_ORBITS = (1.5, 3.0)  # the second half of the 3-orbit softened runs: every run averaged over the same epoch
EQUAL_TIMES_ORBITS = (0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0)  # the per-cohesion equal-time tables
WINDOW_KEYS = ("cohesion.strength", "contact.softening", "patch.seed")
DEFAULTS = from_dict({})  # the paper's B ring, as every run here
OMEGA_R = DEFAULTS.physics.omega_orbit * DEFAULTS.physics.reference_radius  # m s-1, the speed unit
NUMBERS = ("cohesion_paper_equivalent_pa", "clump_semi_major_axis_m", "clump_semi_major_axis_err_m",
           "largest_aggregate_share", "largest_aggregate_share_err",
           "clump_max_number_density_m2", "clump_max_number_density_err_m2", "tau_phys", "tau_phys_err",
           "patch.tau_dyn", "particles.density", "contact.restitution_n", "contact.softening", "orbits_done")


def record_rows(records=RECORDS) -> list[dict]:
    """The summary.csv row of each record, its numbers parsed, its label under "label"."""
    rows = []
    for path, run_id, label in records:
        with open(SCIENCE / path, newline="") as handle:
            row = next(r for r in csv.DictReader(handle) if r["id"] == run_id)
        row = {**row, **{key: float(row[key]) if row.get(key) not in (None, "") else None for key in NUMBERS}}
        row["spans_patch"] = row.get("spans_patch") == "True"
        rows.append({**row, "label": label})
    return rows


def evolution_runs() -> list[RunEvolution]:
    """The EVOLUTIONS runs' frames as report_evolution rows (numbers parsed), labelled by cohesion, softening, seed."""
    runs = []
    for path, run_id in EVOLUTIONS:
        rows = read_evolution(SCIENCE / path, run_id)
        with open((SCIENCE / path).with_name("summary.csv"), newline="") as handle:
            summary = next(r for r in csv.DictReader(handle) if r["id"] == run_id)
        # a single-run report names no seed (its campaign file, docs/campaigns/transition.toml, leaves the default);
        # the summary row has the cohesion, the softening and, where swept, the seed
        known = {"patch.seed": DEFAULTS.physics.patch.seed, **summary}
        columns = {"id": run_id, **{key: float(known[key]) for key in WINDOW_KEYS}}
        label = (f"{columns['cohesion.strength']:g} Pa, s {columns['contact.softening']:g}, "
                 f"seed {columns['patch.seed']:g} ({run_id})")
        runs.append(RunEvolution(label, columns, rows, OMEGA_R))
    return runs


def write_runs_table(rows: list[dict]) -> None:
    """runs_of_record.md, and the same table in docs/results.md between TABLE_START and TABLE_END."""
    table = "\n".join(overview_table([(row["label"], row, OMEGA_R) for row in rows]))
    (HERE / "runs_of_record.md").write_text(f"# Runs of record (issue 13)\n\n{OVERVIEW_NOTE}\n\n{table}\n")
    text = RESULTS.read_text()
    head, rest = text.split(TABLE_START + "\n")
    RESULTS.write_text(f"{head}{TABLE_START}\n{table}\n{TABLE_END}{rest.split(TABLE_END, 1)[1]}")


def main() -> None:
    rows = record_rows()
    write_runs_table(rows + record_rows(SHORT_RECORDS))
    columns = report_figures.group_columns(rows, ("contact.softening",))
    report_figures.versus_cohesion(
        rows, columns, [("clump_semi_major_axis_m", "clump semi-major axis [m]"),
                        ("clump_max_number_density_m2", "max number density [m$^{-2}$]"),
                        ("largest_aggregate_share", "largest aggregate: share of particles (from 12-20)")],
        HERE / "fig5_clumps_vs_cohesion.png", "Fig. 5, runs of record (second-half means; 5 orbits at s = 1)")
    report_figures.versus_cohesion(
        rows, columns, [("tau_phys", "photometric optical depth tau_phys")], HERE / "fig6_tau_phys_vs_cohesion.png",
        "Fig. 6, runs of record", tau_plateau=True)
    runs = evolution_runs()
    write_window(runs, HERE, WINDOW_ORBITS, WINDOW_KEYS)
    for cohesion in sorted({run.columns["cohesion.strength"] for run in runs}):
        softenings = [run for run in runs if run.columns["cohesion.strength"] == cohesion]
        if len(softenings) > 1:  # one cohesion at several softenings: side by side at equal times
            out_dir = HERE / f"softening_{cohesion:g}Pa"
            out_dir.mkdir(exist_ok=True)
            write_evolution(softenings, out_dir, EQUAL_TIMES_ORBITS)


if __name__ == "__main__":
    main()
