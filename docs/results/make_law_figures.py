"""The paper's Figs. 5, 6 and 8 with the old contact law beside the new (issue 30 item 6): issue 13's runs of
record (the granular law, Gaussian start; docs/records/science/runs_of_record) and issue 30's runs of pkdgrav's law
and start in the 2 x 2 lambda_c box (the softening-4 screens and the softening-1 runs of paper_stiffness.toml), from
the rows their reports committed: summary.csv (second-half means, as the runs of record's figures) for Figs. 5 and
6, evolution.csv (the frames) for Fig. 8 and the other quantities against time; and the table of record
(runs.csv: final-orbit means at the paper's sampling, three frames over the last orbit) for the same runs against
cohesion, the verdict's figure.

Writes, next to this file: fig5_laws.png, fig6_laws.png, paper_sampling_laws.png and laws_evolution/ (evolution.png: E/M, sigma_z, wakes and
the largest aggregate against time; equal_time.md; evolution.csv). A run of NEW_RUNS that no report has rows of yet
is left out. Run from the repository root: python docs/results/make_law_figures.py
"""
from __future__ import annotations

import csv
import importlib.util
import math
from pathlib import Path

from matplotlib import colormaps
from matplotlib.figure import Figure

from ringlmp.campaign import report_figures
from ringlmp.campaign.report_evolution import RunEvolution, read_evolution, write_evolution

HERE = Path(__file__).resolve().parent
SCIENCE = HERE.parent / "records" / "science"


def _script(name: str, path: Path):
    """A script of docs/ as a module (they are not a package)."""
    spec = importlib.util.spec_from_file_location(name, path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


runs_of_record = _script("runs_of_record", SCIENCE / "runs_of_record" / "make_figures.py")
make_runs = _script("make_runs", HERE / "make_runs.py")  # which report holds each run's rows furthest in time

# issue 30's runs of pkdgrav's law and start, 2 x 2 lambda_c, gravity on, eps 0.8 (their cohesion and softening
# are their campaign files', make_runs.configs)
NEW_RUNS = ("290f308cfecf", "9d34f00929c1", "b0f4a1b83f47",  # the screens (s 4: 7, 3.82, 2.05 Pa)
            "8c77055eb4a9",  # screens_transition (s 4: 5 Pa)
            "2b7cb1365a2a", "313cabc9889a", "528db7b679d9", "25a660c27747", "f33c7cfae5d1",  # paper_stiffness (s 1)
            "b6e7aa3ffcae", "7ad3eba607eb")
# the old law's runs drawn against time: its softening-1 runs at the cohesions the new law has (its s 2 and s 4
# runs are in the runs of record's own figures)
OLD_EVOLUTIONS = ("e5d85a06445c", "7668a42076f9", "690be7eb6463")
EQUAL_TIMES_ORBITS = (0.5, 1.0, 2.0, 3.0, 4.0, 5.0)
# runs.csv columns against cohesion at the paper's sampling (each with its _sd as the error bar)
SAMPLED_PANELS = (("largest_body_share", "largest body of touching\nparticles / layer mass"),
                  ("bodies_per_lambda2", "bodies of >= 50 particles\nper lambda_c$^2$"),
                  ("tau_phys", "photometric optical\ndepth tau_phys"),
                  ("energy_per_mass", "kinetic energy\nper mass [J kg$^{-1}$]"),
                  ("sigma_z_omega_r", "sigma_z [Omega R]"),
                  ("wake_frames_share", "share of frames\nwith wakes"))


def report_folders() -> dict[str, Path]:
    """Each NEW_RUNS run that some report has rows of -> that report's folder: the one whose rows reach furthest in
    time (make_runs.report_of, as the table of record chooses)."""
    folders = [SCIENCE / "issue30", *SCIENCE.glob("issue30_*")]
    latest = {folder: make_runs.reported_orbits(folder / "evolution.csv") for folder in folders}
    chosen = {run_id: make_runs.report_of(run_id, "issue30", latest) for run_id in NEW_RUNS}
    return {run_id: folder for run_id, folder in chosen.items() if folder is not None}


def new_summary_rows() -> list[dict]:
    """The summary.csv row of each NEW_RUNS run (from report_folders' report), numbers parsed, labelled."""
    rows, configs = [], make_runs.configs()
    for run_id, folder in report_folders().items():
        with open(folder / "summary.csv", newline="") as handle:
            row = next(r for r in csv.DictReader(handle) if r["id"] == run_id)
        numbers = {key: float(row[key]) if row.get(key) not in (None, "") else None
                   for key in runs_of_record.NUMBERS}
        rows.append({**row, **numbers, "contact.law": "pkdgrav",  # a campaign that does not sweep it has no column
                     "spans_patch": row.get("spans_patch") == "True", "label": f"pkdgrav law, {new_label(run_id, configs)}"})
    return rows


def old_summary_rows() -> list[dict]:
    """The runs of record's rows, with the law they ran (the granular law: before issue 30 it was the only one)."""
    return [{**row, "contact.law": "granular"} for row in runs_of_record.record_rows()]


def sampled_rows() -> list[dict]:
    """runs.csv's rows of the runs of record (the granular law) and of NEW_RUNS, each a final-orbit mean at the
    paper's sampling with its sd, as versus_cohesion rows (grouped by law and softening, the group values from the
    campaign files; a run whose rows end before its campaign's length and not at an equilibrium stop is "stopped",
    marked red: its final orbit is an earlier epoch than the others')."""
    configs = make_runs.configs()
    old_ids = {row["id"] for row in old_summary_rows()}
    rows = []
    with open(HERE / "runs.csv", newline="") as handle:
        for record in csv.DictReader(handle):
            if record["run_id"] not in old_ids and record["run_id"] not in NEW_RUNS:
                continue
            physics = configs[record["run_id"]].physics
            numbers = {}
            for column, _ in SAMPLED_PANELS:
                for name in (column, f"{column}_sd"):
                    numbers[name] = float(record[name]) if record[name] else math.nan
            asked = configs[record["run_id"]].run.orbits
            short = float(record["orbits"]) < 0.99 * asked and not record["equilibrium_orbit"]  # not its early stop
            rows.append({"id": record["run_id"], **numbers, "cohesion_paper_equivalent_pa": physics.cohesion.strength,
                         "state": "stopped" if short else "done", "orbits_done": float(record["orbits"]),
                         "orbits_asked": asked,
                         "patch.tau_dyn": physics.patch.tau_dyn, "particles.density": physics.particles.density,
                         "contact.restitution_n": physics.contact.restitution_n, "contact.law": physics.contact.law,
                         "contact.softening": physics.contact.softening})
    return rows


def sampled_figure(rows: list[dict], columns, path: Path) -> Path:
    """SAMPLED_PANELS against cohesion (sampled_rows), one grey line per law and softening, the shares and the
    energy on log axes, tau_dyn on the tau_phys panel (the paper's plateau); written to `path`."""
    figure = Figure(figsize=(6, 2.1 * len(SAMPLED_PANELS) + 0.6), layout="constrained")
    axes = figure.subplots(len(SAMPLED_PANELS), 1, squeeze=False, sharex=True)[:, 0]
    report_figures.draw_versus_cohesion(axes, rows, columns,
                                        [(column, label, f"{column}_sd") for column, label in SAMPLED_PANELS],
                                        group_colors(rows))
    for ax, (column, _) in zip(axes, SAMPLED_PANELS):
        if column in ("largest_body_share", "energy_per_mass"):
            ax.set_yscale("log")
        if column == "tau_phys":
            ax.axhline(rows[0]["patch.tau_dyn"], color="grey", linestyle=":", linewidth=1,
                       label=f"paper: tau_phys plateaus near tau_dyn = {rows[0]['patch.tau_dyn']:g} above ~2 Pa")
    axes[0].set_title("At the paper's sampling (final orbit, 3 frames; mean ± sd):\n"
                      "the granular law (issue 13) and pkdgrav's (issue 30)")
    report_figures.legend_below(figure, axes)
    return report_figures.save(figure, path)


def group_colors(rows: list[dict]) -> dict:
    """Run id -> colour by law and softening (law_shades): darker at the stiffer (lower) softening."""
    return law_shades([(row["id"], row["contact.law"], -row["contact.softening"]) for row in rows])


def law_shades(members) -> dict:
    """Run id -> colour for members (run id, law, rank): the granular law's in blues, pkdgrav's in reds, each law's
    ranks from light to dark in their sorted order (members of one rank share a shade)."""
    colors = {}
    for law, cmap in (("granular", "Blues"), ("pkdgrav", "Reds")):
        ranks = sorted({rank for _, of, rank in members if of == law})
        for run_id, of, rank in members:
            if of == law:
                colors[run_id] = colormaps[cmap](0.35 + 0.65 * ranks.index(rank) / max(len(ranks) - 1, 1))
    return colors


def cohesion_and_softening(run_id: str, configs: dict) -> tuple[float, float]:
    """A run's paper-equivalent cohesion [Pa] and softening, from its campaign file (configs: make_runs.configs)."""
    physics = configs[run_id].physics
    return physics.cohesion.strength, physics.contact.softening


def new_label(run_id: str, configs: dict) -> str:
    """A new-law run's cohesion, softening and id, for legends."""
    cohesion, softening = cohesion_and_softening(run_id, configs)
    return f"{cohesion:g} Pa, s {softening:g} ({run_id})"


def evolutions() -> list[RunEvolution]:
    """OLD_EVOLUTIONS' and NEW_RUNS' frames (those a report has), labelled by law, cohesion and softening."""
    runs = [RunEvolution(f"granular law, {run.label}", run.columns, run.rows, run.omega_r)
            for run in runs_of_record.evolution_runs() if run.columns["id"] in OLD_EVOLUTIONS]
    configs = make_runs.configs()
    for run_id, folder in report_folders().items():
        cohesion, softening = cohesion_and_softening(run_id, configs)
        columns = {"id": run_id, "cohesion.strength": cohesion, "contact.softening": softening}
        rows = read_evolution(folder / "evolution.csv", run_id)
        runs.append(RunEvolution(f"pkdgrav law, {new_label(run_id, configs)}", columns, rows, runs_of_record.OMEGA_R))
    return runs


def main() -> None:
    rows = old_summary_rows() + new_summary_rows()
    columns = ("patch.tau_dyn", *report_figures.GROUP_KEYS, "contact.law", "contact.softening")
    report_figures.versus_cohesion(
        rows, columns, [("clump_semi_major_axis_m", "clump semi-major axis [m]"),
                        ("clump_max_number_density_m2", "max number density [m$^{-2}$]")],
        HERE / "fig5_laws.png", "Fig. 5: the granular law (issue 13) and pkdgrav's (issue 30)")
    report_figures.versus_cohesion(
        rows, columns, [("tau_phys", "photometric optical depth tau_phys")], HERE / "fig6_laws.png",
        "Fig. 6: the granular law (issue 13) and pkdgrav's (issue 30)", tau_plateau=True)
    sampled_figure(sampled_rows(), columns, HERE / "paper_sampling_laws.png")
    out_dir = HERE / "laws_evolution"
    out_dir.mkdir(exist_ok=True)
    runs = evolutions()
    write_evolution(runs, out_dir, EQUAL_TIMES_ORBITS, law_colors(runs))


def law_colors(runs: list[RunEvolution]) -> dict:
    """Run id -> colour (law_shades): darker with higher cohesion, then with the stiffer softening."""
    return law_shades([(run.columns["id"], run.label.split(" law")[0],
                        (run.columns["cohesion.strength"], -run.columns["contact.softening"])) for run in runs])


if __name__ == "__main__":
    main()
