"""`ringlmp sweep report`: analyse finished runs, write summary.csv, report.md (a table per run), the paper's
sweep figures (Figs. 3-6, 8, 10), a trend figure against any further swept number (softening), and each run's
evolution with the runs side by side at equal times (report_evolution: evolution.csv, equal_time.md, evolution.png).

Per run, the equilibrium-averaged values of its analysis.json (written by ringlmp.analysis.pipeline.analyze if
missing, older than the trajectory, or made by other versions of the diagnostics) become one CSV row. With
partial=True (`sweep report --partial`) runs still running, paused, killed or failed are reported too from the
frames written so far (an interim report: column `state`, `orbits_done`); their analysis goes to
CAMPAIGN_DIR/partial/<id>/, never into a run folder another process owns; column `orbits_asked` is the
campaign's length, and a run short of it (not done) is framed red in the snapshot grids and marked red in the
figures against cohesion (the paper's red boxes: stopped early). Runs whose clump reaches the clump finder's
branch limit (a quarter of the patch side: the structure spans the patch) are flagged `spans_patch`. Every figure
gives a run the same colour (report_figures.run_colors).

A report keeps what an earlier report in its directory wrote where this machine lacks the frames: the rows of a
run whose trajectory is not here (summary.csv, evolution.csv, report.md), and a resumed run's evolution rows from
before its trajectory's first frame, its equilibrium start then found over all its rows (column equilibrium_over).
A kept run whose parked record brought its last frame (last_frame.h5) is drawn in the snapshot grids from it.

Several campaigns report together into one directory (`sweep report A.toml B.toml --out DIR`): the runs of all of
them, grouped by every physics key that differs between any two of them -- a softening-1 campaign reported with a
softening sweep draws the softenings apart, as if one campaign had swept them all.
"""

from __future__ import annotations

import ast
import csv
import json
import math
from pathlib import Path

from ringlmp.campaign import report_figures as figures_of
from ringlmp.campaign import run_states
from ringlmp.io.folder_layout import LAST_FRAME_NAME, trajectory_in
from ringlmp.campaign.report_evolution import (DEFAULT_TIMES_ORBITS, RunEvolution, equilibrium_of_rows, parsed_row,
                                               run_evolution, with_earlier_rows, first_frame_orbits,
                                               write_evolution)
from ringlmp.campaign.report_snapshots import snapshot_grids
from ringlmp.campaign.report_window import write_window
from ringlmp.campaign.report_tables import write_report_tables
from ringlmp.campaign.spec import Campaign, CampaignError
from ringlmp.physics.cohesion import escape_speed as physics_escape_speed
from ringlmp.model.statepoint import physics_dict

PAPER_K_N = 4.2e3  # kg s^-2, the paper's normal spring constant (DESIGN §2)
SPAN_FRACTION = 0.25  # the clump finder's branch limit, fraction of the smaller patch side


def escape_speed(config) -> float:
    """v_esc = F_C / sqrt(k_n m_eff) of two equal particles with the cohesion LAMMPS uses (DESIGN §2), m s^-1."""
    return physics_escape_speed(config.physics.cohesion_force, config.physics.k_n, config.physics.reduced_mass)


def paper_equivalent_cohesion(config) -> float:
    """The cohesion c giving the same v_esc at the paper's k_n (= c for runs at the paper's k_n), Pa."""
    return config.physics.cohesion_strength * math.sqrt(PAPER_K_N / config.physics.k_n)


def diagnostic_columns(analysis: dict) -> dict:
    """summary.csv columns of every registered diagnostic, read from its analysis.json entry."""
    from ringlmp.analysis.base import column_value
    from ringlmp.analysis.pipeline import discover
    row = {}
    for key, cls in discover().items():
        for column, path in cls.columns.items():
            row[column] = column_value(analysis.get(key, {}), path)
    return row


def row_for(run: run_states.RunState, analysis: dict) -> dict:
    """One CSV row: statepoint columns, then equilibrium-averaged results (SI units in the column names)."""
    config = run.statepoint.config
    lx, ly = config.physics.patch_size
    row = {"id": run.statepoint.id, "index": run.statepoint.index, "state": run.state}
    row.update({key: value for key, value in run.statepoint.values.items()})
    row.update({
        "cohesion.strength": config.physics.cohesion.strength, "patch.tau_dyn": config.physics.patch.tau_dyn,
        "particles.density": config.physics.particles.density, "contact.restitution_n": config.physics.contact.restitution_n,
        "contact.restitution_t": config.physics.contact.restitution_t, "contact.softening": config.physics.contact.softening,
        "k_n_kg_s2": config.physics.k_n, "cohesion_paper_equivalent_pa": paper_equivalent_cohesion(config),
        "v_esc_over_omega_r": escape_speed(config) / (config.physics.omega_orbit * config.physics.reference_radius),
        "n_particles": config.physics.n_particles, "patch_radial_m": lx, "patch_azimuthal_m": ly,
        "toomre_wavelength_m": config.physics.toomre_wavelength, "orbits_done": run.orbits_done,
        "orbits_asked": run.orbits_total,
        "equilibrated": analysis.get("equilibrium", {}).get("equilibrated"),
        "equilibrium_time_s": analysis.get("equilibrium", {}).get("time", {}).get("value")})
    if row["equilibrium_time_s"] is not None:
        row["equilibrium_orbits"] = row["equilibrium_time_s"] * config.physics.omega_orbit / (2 * math.pi)
    if config.physics.particles.polydisperse:  # the size fields (identical-particle reports keep their columns)
        row.update({f"particles.{name}": getattr(config.physics.particles, name)
                    for name in ("radius_min", "radius_max", "size_index")})
    row.update(diagnostic_columns(analysis))
    semi_major = row.get("clump_semi_major_axis_m")
    limit_fraction = analysis.get("clump", {}).get("reached_branch_limit_fraction", 0.0)
    row["spans_patch"] = bool(limit_fraction > 0.0 or (semi_major is not None
                                                        and semi_major >= 0.95 * SPAN_FRACTION * min(lx, ly)))
    return row


PARTIAL_STATES = ("running", "paused", "killed", "failed")  # reported by --partial from the frames written so far


def analysis_directory(run: run_states.RunState, campaign: Campaign) -> Path:
    """Where a run's analysis.json and snapshot.png are: its folder when done, else CAMPAIGN_DIR/partial/<id>."""
    return run.directory if run.state == "done" else campaign.directory / "partial" / run.statepoint.id


def _analysis(run: run_states.RunState, campaign: Campaign, n_rays: int) -> dict:
    out_dir = analysis_directory(run, campaign)
    path = out_dir / "analysis.json"
    trajectory = trajectory_in(run.directory)
    from ringlmp.analysis.pipeline import analyze, diagnostic_versions
    analysis = json.loads(path.read_text()) if path.is_file() else {}
    # stale: older than the trajectory, or made by diagnostics of other versions (or recording none)
    if not analysis or path.stat().st_mtime < trajectory.stat().st_mtime \
            or analysis.get("diagnostic_versions") != diagnostic_versions():
        analyze(run.directory, out_dir=out_dir, n_rays=n_rays)
        analysis = json.loads(path.read_text())  # as a later report reads it (JSON types)
    return analysis


def _reportable(run: run_states.RunState, partial: bool) -> bool:
    """Done (or, with partial, under way with frames written) and its trajectory on this machine."""
    under_way = partial and run.state in PARTIAL_STATES and run.orbits_done > 0
    return (run.state == "done" or under_way) and trajectory_in(run.directory).is_file()


def summary_values(row: dict) -> dict:
    """A summary.csv row as csv reads it (strings) with its values typed as report rows hold them: "" None,
    "True"/"False" bools, numbers floats, a list as csv wrote it (a swept patch.size_lambda, contact.pkdgrav_parts)
    a list, the rest text."""
    def typed(text: str):
        if text == "":
            return None
        if text in ("True", "False"):
            return text == "True"
        if text[:1] == "[":
            try:
                return list(ast.literal_eval(text))
            except (ValueError, SyntaxError):
                return text
        try:
            return float(text)
        except ValueError:
            return text
    return {key: value if key in ("id", "state") else typed(value) for key, value in row.items()}


def earlier_report(out_dir: Path) -> tuple[dict[str, dict], dict[str, list[dict]]]:
    """What a report in out_dir wrote before: its summary.csv rows by run id, its evolution.csv rows by run id (as
    csv reads them: strings); empty where it wrote none."""
    summary, evolution = {}, {}
    if (out_dir / "summary.csv").is_file():
        with open(out_dir / "summary.csv", newline="") as handle:
            summary = {row["id"]: row for row in csv.DictReader(handle)}
    if (out_dir / "evolution.csv").is_file():
        with open(out_dir / "evolution.csv", newline="") as handle:
            for row in csv.DictReader(handle):
                evolution.setdefault(row["id"], []).append(row)
    return summary, evolution


def varied_keys(campaigns: list[Campaign]) -> tuple[str, ...]:
    """The swept keys of the campaigns, then every other physics key ("section.field") whose value differs between
    any two of their statepoints (a base softening of one campaign against another's)."""
    keys = list(dict.fromkeys(key for campaign in campaigns for key in campaign.sweep_keys))
    values: dict[str, set] = {}
    for campaign in campaigns:
        for statepoint in campaign.statepoints:
            for section, fields in physics_dict(statepoint.config).items():
                for name, value in fields.items():
                    values.setdefault(f"{section}.{name}", set()).add(json.dumps(value, sort_keys=True))
    return tuple(keys + [key for key, seen in values.items() if len(seen) > 1 and key not in keys])


def physics_value(run: run_states.RunState, key: str):
    """A run's value of the physics key "section.field" (or run.timestep), as its config file holds it."""
    section, name = key.split(".")
    return run.statepoint.config.to_dict()[section][name]


def _unique_runs(campaigns: list[Campaign]) -> list[tuple[run_states.RunState, Campaign]]:
    """Each run once (two campaign files may hold the same run folder), with the campaign it was found in."""
    seen, pairs = set(), []
    for campaign in campaigns:
        for run in run_states.states(campaign):
            if run.directory.resolve() not in seen:
                seen.add(run.directory.resolve())
                pairs.append((run, campaign))
    return pairs


def report(campaigns: Campaign | list[Campaign], n_rays: int = 200_000, partial: bool = False, log=print,
           times_orbits=DEFAULT_TIMES_ORBITS, out_dir: Path | None = None,
           window: tuple[float, float] | None = None) -> dict:
    """Analyse every done run lacking analysis.json; write OUT_DIR/summary.csv and figures; return their paths.

    campaigns: one campaign (out_dir defaults to its directory) or several reported together into out_dir. Runs not
    done are left out (and listed) unless partial=True, which reports running, paused, killed and failed runs from the
    frames written so far (analysis in CAMPAIGN_DIR/partial/<id> of the run's own campaign); n_rays: Monte-Carlo rays
    per frame for tau_phys; window: (start, stop) orbits to average every run over as well (report_window)."""
    campaigns = [campaigns] if isinstance(campaigns, Campaign) else list(campaigns)
    if out_dir is None:
        if len(campaigns) != 1:
            raise CampaignError(f"a report of {len(campaigns)} campaigns needs an output directory (--out DIR)")
        out_dir = campaigns[0].directory
    out_dir = Path(out_dir)
    pairs = _unique_runs(campaigns)
    reportable = {run.statepoint.id: _reportable(run, partial) for run, _ in pairs}
    done = [(run, campaign) for run, campaign in pairs if reportable[run.statepoint.id]]
    earlier_summary, earlier_evolution = earlier_report(out_dir)
    kept = [run_id for run_id, ok in reportable.items() if not ok and run_id in earlier_summary]
    for run, _ in pairs:
        if run.statepoint.id in kept:
            log(f"ringlmp sweep report: {run.statepoint.id} is {run.state} without its trajectory here: its rows in "
                f"{out_dir} are kept as they were")
        elif not reportable[run.statepoint.id]:
            log(f"ringlmp sweep report: {run.statepoint.id} is {run.state}, left out")
        elif run.state != "done":
            log(f"ringlmp sweep report: {run.statepoint.id} is {run.state} at {run.orbits_done:.3g} orbits: "
                "reported from the frames so far")
    keys = varied_keys(campaigns)
    rows, frame_rows = [], {}
    for run, campaign in done:
        row = row_for(run, _analysis(run, campaign, n_rays))
        trajectory = trajectory_in(run.directory)
        own = run_evolution(trajectory)
        frame_rows[row["id"]] = with_earlier_rows(
            [parsed_row(frame) for frame in earlier_evolution.get(row["id"], [])], own, first_frame_orbits(trajectory))
        row["equilibrium_over"] = "trajectory"
        if len(frame_rows[row["id"]]) > len(own):  # rows from before this machine's frames: MSER over them all
            row.pop("equilibrium_orbits", None)
            row.update(equilibrium_of_rows(frame_rows[row["id"]], run.statepoint.config.physics.omega_orbit),
                       equilibrium_over="evolution rows")
        rows.append({**row, **{key: physics_value(run, key) for key in keys if key not in row}})
    name = " + ".join(campaign.name for campaign in campaigns)
    out_dir.mkdir(parents=True, exist_ok=True)
    summary = out_dir / "summary.csv"
    kept_summary = [earlier_summary[run_id] for run_id in kept]
    csv_columns = list(dict.fromkeys(key for row in rows + kept_summary for key in row)) or ["id"]
    with open(summary, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=csv_columns)
        writer.writeheader()
        writer.writerows(rows + kept_summary)
    figures = []
    kept_rows_typed = {row["id"]: summary_values(row) for row in kept_summary}
    every_row = rows + list(kept_rows_typed.values())  # the figures of summary numbers
    if every_row:  # kept rows alone (every run's frames elsewhere) still draw the figures of their numbers
        groups = figures_of.group_columns(every_row, keys)
        ordered = figures_of.in_group_order(every_row, groups)
        style = {"colors": figures_of.run_colors(row["id"] for row in ordered),  # one colour per run everywhere
                 "labels": {row["id"]: figures_of.run_label(row, keys) for row in every_row}}
        trajectories = {run.statepoint.id: trajectory_in(run.directory) for run, _ in done}
        figures.append(figures_of.versus_cohesion(
            every_row, groups, [("clump_semi_major_axis_m", "clump semi-major axis [m]"),
                                ("clump_max_number_density_m2", "max number density [m$^{-2}$]"),
                                ("largest_aggregate_share", "largest aggregate: share of particles")],
            out_dir / "fig5_clumps_vs_cohesion.png", "Fig. 5", colors=style["colors"]))
        figures.append(figures_of.versus_cohesion(
            every_row, groups, [("tau_phys", "photometric optical depth tau_phys")],
            out_dir / "fig6_tau_phys_vs_cohesion.png", "Fig. 6", tau_plateau=True, colors=style["colors"]))
        last_frames = {run.statepoint.id: run.directory / LAST_FRAME_NAME for run, _ in pairs
                       if run.statepoint.id in kept and (run.directory / LAST_FRAME_NAME).is_file()}
        framed = rows + [kept_rows_typed[run_id] for run_id in last_frames]  # a kept run's end, from its frame
        if framed:
            figures.extend(snapshot_grids(framed, groups, {**trajectories, **last_frames}, out_dir))
        if rows:
            figures.append(figures_of.kinetic_energy_figure(rows, groups, trajectories,
                                                            out_dir / "fig8_kinetic_energy.png", **style))
            figures.append(figures_of.speed_figure(rows, groups, trajectories, out_dir / "fig10_speeds.png",
                                                   **style))
        for key in groups[3:]:
            if all(isinstance(row[key], (int, float)) and row[key] > 0 for row in every_row):
                figures.append(figures_of.trend_figure(every_row, groups, key, out_dir / f"trend_{key}.png",
                                                       colors=style["colors"]))
    configs = {run.statepoint.id: run.statepoint.config for run, _ in pairs}
    if rows:  # with no run reported now, evolution.csv already holds every kept row as it was
        def evolution(values: dict, frames: list[dict]) -> RunEvolution:
            physics = configs[values["id"]].physics
            columns = {"id": values["id"], **{key: values.get(key) for key in keys}}
            return RunEvolution(style["labels"][values["id"]], columns, frames,
                                physics.omega_orbit * physics.reference_radius)

        evolutions = [evolution(row, frame_rows[row["id"]]) for row in rows]
        kept_rows = [frame for run_id in kept for frame in earlier_evolution.get(run_id, [])]
        kept_runs = [evolution(kept_rows_typed[run_id], [parsed_row(frame) for frame in earlier_evolution[run_id]])
                     for run_id in kept if earlier_evolution.get(run_id)]
        figures.append(write_evolution(evolutions, out_dir, times_orbits, colors=style["colors"],
                                       kept_rows=kept_rows, kept_runs=kept_runs)["figure"])
        if window is not None:
            figures.extend(write_window(evolutions, out_dir, window, keys, colors=style["colors"])["figures"])
    tables = write_report_tables([(row, configs[row["id"]]) for row in rows + kept_summary],
                                 out_dir / "report.md",
                                 f"Campaign {name}" + (" (interim: runs not done included)" if partial else ""),
                                 kept=kept)
    return {"summary": summary, "figures": figures, "rows": rows, "tables": tables,
            "equal_time": out_dir / "equal_time.md" if rows else None,
            "window": out_dir / "window.md" if rows and window is not None else None}
