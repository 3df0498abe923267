"""`sweep report` from tiny runs: CSV columns and values consistent with each run's analysis.json, figures."""

from __future__ import annotations

import csv
import json
import math

import numpy as np
import pytest
from matplotlib.colors import to_hex

from ringlmp.campaign import load_campaign, report, run_local
from ringlmp.campaign.report import escape_speed
from ringlmp.campaign.report_tables import OVERVIEW_HEADER
from ringlmp.io import h5md
from ringlmp.io.h5md import Trajectory

QUIET = dict(log=lambda *_: None)


def _drawn_figures(monkeypatch) -> dict:
    """Every figure a report writes, by file name (the save of each figure module recorded)."""
    from ringlmp.campaign import report_evolution, report_figures, report_snapshots, report_window
    drawn, original = {}, report_figures.save

    def recording(figure, path, **options):
        drawn[path.name] = figure
        return original(figure, path, **options)

    for module in (report_figures, report_evolution, report_snapshots, report_window):
        monkeypatch.setattr(module, "save", recording)
    return drawn


def _run_colours(figure) -> dict[str, set]:
    """The colours of the artists of each run (gid = its id) in a figure."""
    colours: dict[str, set] = {}
    for ax in figure.axes:
        for artist in [*ax.lines, *ax.patches]:
            if artist.get_gid():
                colour = artist.get_color() if hasattr(artist, "get_color") else artist.get_edgecolor()
                colours.setdefault(artist.get_gid(), set()).add(to_hex(colour))
    return colours


def test_report_summary_and_figures(tiny_campaign, figure_has_content, monkeypatch):
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05, 2.0]\n"patch.tau_dyn" = [0.4, 0.5]'))
    assert [run.state for run in run_local(campaign, max_cores=2, **QUIET)] == ["done"] * 4
    drawn = _drawn_figures(monkeypatch)
    result = report(campaign, n_rays=20_000, **QUIET)
    with open(result["summary"]) as handle:
        rows = list(csv.DictReader(handle))
    assert len(rows) == 4
    for column in ("id", "cohesion.strength", "patch.tau_dyn", "particles.density", "contact.restitution_n",
                   "clump_semi_major_axis_m", "clump_max_number_density_m2", "tau_phys", "sigma_x_m_s",
                   "sigma_z_m_s", "kinetic_energy_total_j_kg", "wake_wavelength_m", "wake_pitch_angle_deg",
                   "spans_patch", "v_esc_over_omega_r", "orbits_asked"):
        assert column in rows[0]
    for row, sp in zip(rows, campaign.statepoints):
        analysis = json.loads((campaign.run_directory(sp) / "analysis.json").read_text())
        assert row["id"] == sp.id
        assert float(row["clump_semi_major_axis_m"]) == pytest.approx(analysis["clump"]["semi_major_axis"]["value"])
        assert float(row["tau_phys"]) == pytest.approx(analysis["optical_depth"]["tau_phys"]["value"])
        assert float(row["sigma_z_m_s"]) == pytest.approx(analysis["velocity_dispersion"]["sigma"]["value"][2])
        assert float(row["kinetic_energy_total_j_kg"]) == pytest.approx(
            analysis["kinetic_energy_per_mass"]["total"]["value"])
        assert float(row["wake_pitch_angle_deg"]) == pytest.approx(analysis["wakes"]["pitch_angle_deg"]["value"])
        side = min(sp.config.physics.patch_size)
        spans = analysis["clump"]["reached_branch_limit_fraction"] > 0 or \
            analysis["clump"]["semi_major_axis"]["value"] >= 0.95 * 0.25 * side
        assert row["spans_patch"] == str(spans)
        assert float(row["v_esc_over_omega_r"]) == pytest.approx(
            escape_speed(sp.config) / (sp.config.physics.omega_orbit * sp.config.physics.particles.radius))
    tables = result["tables"].read_text()
    for row, sp in zip(rows, campaign.statepoints):  # a table per run, in the units ring papers quote
        section = tables.split(f"### {sp.id}:")[1].split("###")[0]
        omega_r = sp.config.physics.omega_orbit * sp.config.physics.particles.radius
        sigma = ", ".join(f"{float(row[f'sigma_{axis}_m_s']) / omega_r:.3g}" for axis in "xyz")
        assert f"| σ_x, σ_y, σ_z | {sigma} ΩR" in section
        assert f"| τ_phys (photometric) | {float(row['tau_phys']):.3g} ± {float(row['tau_phys_err']):.2g} |" in section
        assert f"{sp.config.physics.n_particles} particles" in section
    overview = tables.split("## All runs")[1].split("## Each run")[0]
    for row, sp in zip(rows, campaign.statepoints):  # and a line each in the overview of all runs
        (line,) = [text for text in overview.splitlines() if text.startswith(f"| {sp.id} |")]
        cells = [cell.strip() for cell in line.strip("|").split("|")]
        assert len(cells) == OVERVIEW_HEADER.count("|") - 1
        omega_r = sp.config.physics.omega_orbit * sp.config.physics.particles.radius
        lx, ly = (side / sp.config.physics.toomre_wavelength for side in sp.config.physics.patch_size)
        assert cells[1:5] == [f"{sp.config.physics.cohesion.strength:g}", "1", f"{lx:.2g} × {ly:.2g}",
                              f"{sp.config.run.orbits:g}"]
        equilibrium = float(row["equilibrium_time_s"]) * sp.config.physics.omega_orbit / (2 * math.pi) \
            if row["equilibrated"] == "True" else None
        assert cells[5] == ("none" if equilibrium is None else f"{equilibrium:.2g}")
        assert cells[9] == f"{float(row['tau_phys']):.2g} ± {float(row['tau_phys_err']):.2g}"
        assert cells[10] == ", ".join(f"{float(row[f'sigma_{axis}_m_s']) / omega_r:.3g}" for axis in "xyz")
        wavelength = float(row["wake_wavelength_m"]) / sp.config.physics.toomre_wavelength
        assert cells[13] == f"{wavelength:.2g}, {float(row['wake_pitch_angle_deg']):.2g}°"
        assert cells[7].endswith("⚑") == (row["spans_patch"] == "True")
    names = sorted(path.name for path in result["figures"])
    assert names == ["evolution.png", "fig10_speeds.png", "fig5_clumps_vs_cohesion.png",
                     "fig6_tau_phys_vs_cohesion.png", "fig8_kinetic_energy.png", "snapshots_rho1000_eps0.8.png"]
    with open(campaign.directory / "evolution.csv") as handle:  # every run's frames, its last one included
        evolution = list(csv.DictReader(handle))
    for row, sp in zip(rows, campaign.statepoints):
        last = max((r for r in evolution if r["id"] == sp.id), key=lambda r: float(r["orbits"]))
        assert float(last["orbits"]) == pytest.approx(sp.config.run.orbits, rel=1e-3)
    assert result["equal_time"].read_text().startswith("# Runs at equal times")
    for path in result["figures"]:
        figure_has_content(path)
    colours = {}  # one colour per run in every line figure of the report
    for name in ("fig5_clumps_vs_cohesion.png", "fig6_tau_phys_vs_cohesion.png", "fig8_kinetic_energy.png",
                 "fig10_speeds.png", "evolution.png"):
        in_figure = _run_colours(drawn[name])
        assert set(in_figure) == {sp.id for sp in campaign.statepoints}, name
        for run_id, seen in in_figure.items():
            colours.setdefault(run_id, set()).update(seen)
    assert all(len(seen) == 1 for seen in colours.values()) and len(set.union(*colours.values())) == 4


def test_escape_speed_matches_design_note():
    """DESIGN §2: at the paper's k_n, v_esc ~ Omega R near c ~ 2 Pa."""
    from ringlmp.config import from_dict
    config = from_dict({"cohesion": {"model": "bridge", "strength": 2.0}, "gravity": {"enabled": False},
                        "patch": {"size_m": [30.0, 30.0]}})
    ratio = escape_speed(config) / (config.physics.omega_orbit * config.physics.particles.radius)
    assert 0.5 < ratio < 2.0


def test_partial_report_covers_unfinished_runs_without_writing_into_their_folders(tiny_campaign, figure_has_content):
    from ringlmp import Simulation
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05, 2.0]'))
    assert [run.state for run in run_local(campaign, max_cores=2, **QUIET)] == ["done"] * 2
    unfinished = campaign.statepoints[1]
    directory = campaign.run_directory(unfinished)
    with Simulation(unfinished.config.replace(run={"orbits": 0.5 * unfinished.config.run.orbits}), directory,
                    force=True, progress=False) as sim:
        sim.run()  # the folder now holds half the campaign's orbits: a killed run to resume
    assert report(campaign, n_rays=20_000, **QUIET)["rows"][0]["id"] == campaign.statepoints[0].id
    assert len(report(campaign, n_rays=20_000, **QUIET)["rows"]) == 1  # by default only finished runs
    result = report(campaign, n_rays=20_000, partial=True, **QUIET)
    rows = {row["id"]: row for row in result["rows"]}
    assert rows[unfinished.id]["state"] != "done" and rows[campaign.statepoints[0].id]["state"] == "done"
    interim = json.loads((campaign.directory / "partial" / unfinished.id / "analysis.json").read_text())
    assert rows[unfinished.id]["tau_phys"] == pytest.approx(interim["optical_depth"]["tau_phys"]["value"])
    assert not (directory / "analysis.json").exists()
    for path in result["figures"]:
        figure_has_content(path)


def test_report_reanalyses_a_run_whose_analysis_other_diagnostic_versions_made(tiny_campaign, monkeypatch):
    """analysis.json records each diagnostic's version: a report keeps an analysis of the current versions and
    redoes one made by another version of a diagnostic (a summary field added since), so no column reads empty."""
    from ringlmp.analysis.wakes import WakeSpectrum
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]'))
    assert [run.state for run in run_local(campaign, max_cores=1, **QUIET)] == ["done"]
    path = campaign.run_directory(campaign.statepoints[0]) / "analysis.json"
    row = report(campaign, n_rays=20_000, **QUIET)["rows"][0]
    assert 0.0 <= row["wake_frames_share"] <= 1.0
    assert json.loads(path.read_text())["diagnostic_versions"]["wakes"] == WakeSpectrum.version
    made = path.stat().st_mtime_ns
    assert report(campaign, n_rays=20_000, **QUIET)["rows"][0]["wake_frames_share"] == row["wake_frames_share"]
    assert path.stat().st_mtime_ns == made  # current: kept
    monkeypatch.setattr(WakeSpectrum, "version", WakeSpectrum.version + 1)  # as if the summary changed since
    assert report(campaign, n_rays=20_000, **QUIET)["rows"][0]["wake_frames_share"] == row["wake_frames_share"]
    assert json.loads(path.read_text())["diagnostic_versions"]["wakes"] == WakeSpectrum.version
    assert path.stat().st_mtime_ns > made

def test_group_columns_split_on_swept_keys_that_split_runs():
    """A softening sweep gets a figure line per softening; a key zipped with a group key adds nothing."""
    from ringlmp.campaign.report_figures import group_columns
    base = {"patch.tau_dyn": 1.4, "particles.density": 1000.0, "cohesion.strength": 1.0}
    zipped = [dict(base, **{"contact.restitution_n": e, "contact.restitution_t": e}) for e in (0.8, 0.55)]
    assert group_columns(zipped, ("cohesion.strength", "contact.restitution_n", "contact.restitution_t")) == \
        ("patch.tau_dyn", "particles.density", "contact.restitution_n")
    softened = [dict(base, **{"contact.restitution_n": 0.8, "contact.softening": s}) for s in (2.0, 4.0)]
    assert group_columns(softened, ("cohesion.strength", "contact.softening"))[-1] == "contact.softening"


def _grid_rows(rows, run_directories: dict, png) -> int:
    """The rows of snapshot cells of the report's grid (one softening each), checked against the written PNG's
    shape; run_directories: run id -> its folder."""
    from matplotlib.image import imread
    from ringlmp.campaign.report_snapshots import grid_cells, grid_layout
    _, cells = grid_cells(rows, {row["id"]: run_directories[row["id"]] / "trajectory.h5" for row in rows})
    layout = grid_layout(cells, ("patch.tau_dyn", "contact.softening"))
    height, width = imread(png).shape[:2]
    assert height / width == pytest.approx(layout.size()[1] / layout.size()[0], rel=0.01)
    return layout.n_rows


def test_softening_sweep_report_keeps_softenings_apart(tiny_campaign, figure_has_content):
    """Two softenings at each cohesion: two rows of snapshots (not one drawn over the other), a trend figure; with
    a window, every run averaged over it (the runs end before its end: flagged) and drawn against both keys."""
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05, 2.0]\n'
                                           '"contact.softening" = [1.0, 2.0]'))
    assert [run.state for run in run_local(campaign, max_cores=2, **QUIET)] == ["done"] * 4
    result = report(campaign, n_rays=20_000, window=(0.0, 1e3), **QUIET)
    names = {path.name: path for path in result["figures"]}
    assert {"trend_contact.softening.png", "window_contact.softening.png", "window_cohesion.strength.png"} <= set(names)
    assert result["window"].read_text().count(" ⚠ |") == 4
    runs = {row["id"]: campaign.runs_directory / row["id"] for row in result["rows"]}
    assert _grid_rows(result["rows"], runs, names["snapshots_rho1000_eps0.8.png"]) == 2
    for path in result["figures"]:
        figure_has_content(path)
    assert {(row["cohesion.strength"], row["contact.softening"]) for row in result["rows"]} == \
        {(c, s) for c in (0.05, 2.0) for s in (1.0, 2.0)}


def test_campaigns_reported_together_are_grouped_by_what_differs_between_them(tiny_campaign, tmp_path,
                                                                              figure_has_content):
    """A softening-1 campaign and a softening-2 one, reported together: the base softening splits them as if swept,
    evolution.csv names each run's softening, and a run two campaign files share is reported once."""
    sweep = '[sweep]\n"cohesion.strength" = [0.05, 2.0]'
    soft1 = tiny_campaign(sweep, name="soft1")
    soft2 = tiny_campaign(sweep, name="soft2", extra="[base.contact]\nsoftening = 2.0\n")
    alias = tmp_path / "alias.toml"  # soft1's runs again, e.g. a file that runs one of them on more ranks
    alias.write_text(soft1.read_text().replace('name = "soft1"', 'name = "soft1"\ndirectory = "soft1"'))
    campaigns = [load_campaign(path) for path in (soft1, soft2, alias)]
    for campaign in campaigns[:2]:
        assert [run.state for run in run_local(campaign, max_cores=2, **QUIET)] == ["done"] * 2
    with pytest.raises(Exception, match="output directory"):
        report(campaigns[:2], n_rays=20_000, **QUIET)
    result = report(campaigns, n_rays=20_000, out_dir=tmp_path / "together", **QUIET)
    assert sorted((row["cohesion.strength"], row["contact.softening"]) for row in result["rows"]) == \
        [(0.05, 1.0), (0.05, 2.0), (2.0, 1.0), (2.0, 2.0)]
    names = {path.name: path for path in result["figures"]}
    assert "trend_contact.softening.png" in names
    runs = {row["id"]: directory for campaign in campaigns[:2] for row in result["rows"]
            if (directory := campaign.runs_directory / row["id"]).is_dir()}
    assert _grid_rows(result["rows"], runs, names["snapshots_rho1000_eps0.8.png"]) == 2  # a row per softening
    for path in result["figures"]:
        figure_has_content(path)
    with open(tmp_path / "together" / "evolution.csv") as handle:
        evolution = list(csv.DictReader(handle))
    assert {(row["id"], float(row["contact.softening"])) for row in evolution} == \
        {(row["id"], row["contact.softening"]) for row in result["rows"]}
    assert not (campaigns[0].directory / "summary.csv").exists()  # nothing written into the campaigns' folders


def test_a_swept_list_such_as_the_patch_size_groups_and_labels():
    """patch.size_lambda zipped with tau_dyn is a list per run: hashable in groups, printed as 2x2."""
    from ringlmp.campaign.report_figures import _group_labels, _groups, group_columns
    rows = [{"patch.tau_dyn": tau, "particles.density": 1000.0, "contact.restitution_n": 0.8,
             "patch.size_lambda": size, "cohesion.strength": c, "cohesion_paper_equivalent_pa": c}
            for tau, size in ((0.8, [2.0, 2.0]), (1.8, [1.5, 1.5])) for c in (1.11, 2.05)]
    for row in rows[:2]:  # one more size at tau 0.8: the size now splits a group
        rows.append(dict(row, **{"patch.size_lambda": [3.0, 3.0]}))
    columns = group_columns(rows, ("cohesion.strength", "patch.tau_dyn", "patch.size_lambda"))
    assert columns[-1] == "patch.size_lambda"
    groups = _groups(rows, columns)
    assert len(groups) == 3 and all(len(group) == 2 for group in groups.values())
    assert _group_labels(groups, columns)[(0.8, 1000.0, 0.8, (3.0, 3.0))] == "tau=0.8, size_lambda=3x3"


def test_a_swept_list_of_names_labels_with_plus():
    """contact.pkdgrav_parts, a list of names (empty for none), labels as sliding+rolling_limit or none."""
    from ringlmp.campaign.report_figures import label_text
    assert label_text("contact.pkdgrav_parts", ("sliding", "rolling_limit")) == "pkdgrav_parts=sliding+rolling_limit"
    assert label_text("contact.pkdgrav_parts", ()) == "pkdgrav_parts=none"
    assert label_text("patch.size_lambda", (2.0, 2.0)) == "size_lambda=2x2"


def test_trend_figure_pools_seeds_into_one_line(tmp_path, figure_has_content):
    """Two seeds at softening 4 are two points of one line whose value there is their mean."""
    from ringlmp.campaign import report_figures
    rows = [{"id": f"run{s:g}{seed}", "patch.tau_dyn": 1.4, "particles.density": 1000.0, "contact.restitution_n": 0.8,
             "contact.softening": s, "patch.seed": seed, "cohesion.strength": 2.05, "wake_amplitude": a,
             "wake_amplitude_err": 0.05} for s, seed, a in ((2.0, 1, 0.4), (4.0, 1, 0.2), (4.0, 2, 0.3))]
    columns = report_figures.group_columns(rows, ("cohesion.strength", "contact.softening", "patch.seed"))
    assert columns[-2:] == ("contact.softening", "patch.seed")
    (line,) = report_figures._trend_groups(rows, columns, "contact.softening")[1].values()  # seeds share a line
    softenings, means = report_figures.trend_means(line, "contact.softening", "wake_amplitude")
    assert list(softenings) == [2.0, 4.0]
    assert list(means) == pytest.approx([0.4, 0.25])
    figure_has_content(report_figures.trend_figure(rows, columns, "contact.softening", tmp_path / "trend.png"))


def _csv_rows(path, run_id):
    """A run's rows of a csv file as text, without the empty cells."""
    with open(path) as handle:
        return [{key: value for key, value in row.items() if value != ""} for row in csv.DictReader(handle)
                if row["id"] == run_id]


def _same(rows, others) -> bool:
    """Parsed evolution rows equal, NaN equal to NaN."""
    def key(value):
        return "nan" if isinstance(value, float) and math.isnan(value) else value
    return [{k: key(v) for k, v in row.items()} for row in rows] == [{k: key(v) for k, v in row.items()} for row in others]


def test_a_report_on_another_machine_keeps_the_rows_the_earlier_report_wrote(tiny_campaign, tmp_path, monkeypatch):
    """A campaign reported into a folder, then taken to a machine that has neither a done run's trajectory (its
    parked record only) nor a resumed run's frames from before the resume: the new report keeps the done run's
    summary and evolution rows as they were, and the resumed run's rows from before its resume ahead of those of
    its new frames, so its evolution still starts at orbit 0."""
    from ringlmp import Simulation
    from ringlmp.campaign.report_evolution import read_evolution
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05, 2.0]'))
    assert [run.state for run in run_local(campaign, max_cores=2, **QUIET)] == ["done"] * 2
    finished, resumed = campaign.statepoints
    half = 0.5 * resumed.config.run.orbits
    with Simulation(resumed.config.replace(run={"orbits": half}), campaign.run_directory(resumed), force=True,
                    progress=False) as sim:
        sim.run()
    out = tmp_path / "record"
    report(campaign, n_rays=20_000, partial=True, out_dir=out, **QUIET)
    with open(out / "summary.csv") as handle:
        earlier_summary = {row["id"]: row for row in csv.DictReader(handle)}
    earlier = {sp.id: read_evolution(out / "evolution.csv", sp.id) for sp in campaign.statepoints}
    earlier_text = _csv_rows(out / "evolution.csv", finished.id)
    assert earlier[resumed.id][-1]["orbits"] == pytest.approx(half, rel=0.01)  # whole steps

    finished_dir = campaign.run_directory(finished)
    h5md.last_frame(finished_dir / "trajectory.h5", finished_dir / "last_frame.h5")  # what its parked record brings
    end = Trajectory(finished_dir / "last_frame.h5")[0].positions_hill
    for name in ("trajectory.h5", "analysis.json"):  # the other machine: a parked record, a parked checkpoint
        (finished_dir / name).unlink()
    (campaign.run_directory(resumed) / "trajectory.h5").unlink()
    assert [run.state for run in run_local(campaign, max_cores=2, **QUIET)][1] == "done"
    told, drawn = [], _drawn_figures(monkeypatch)
    result = report(campaign, n_rays=20_000, out_dir=out, log=told.append)
    for name in ("fig5_clumps_vs_cohesion.png", "fig6_tau_phys_vs_cohesion.png"):  # its summary numbers are drawn
        assert set(_run_colours(drawn[name])) == {finished.id, resumed.id}, name
    assert set(_run_colours(drawn["fig8_kinetic_energy.png"])) == {resumed.id}  # what frames are here
    (grid,) = [figure for name, figure in drawn.items() if name.startswith("snapshots_")]
    seen_from_above = end[np.lexsort(end[:, 1::-1].T), :2]  # the overhead view's disc centres (x, y), sorted
    drawn_xy = [np.asarray(collection.get_offsets()) for ax in grid.axes for collection in ax.collections]
    assert any(xy.shape == seen_from_above.shape and np.array_equal(xy[np.lexsort(xy.T[::-1])], seen_from_above)
               for xy in drawn_xy)  # the kept run's end is drawn, from its last frame
    assert any(finished.id in line and "kept" in line for line in told)
    with open(out / "summary.csv") as handle:
        summary = {row["id"]: row for row in csv.DictReader(handle)}
    assert {key: value for key, value in summary[finished.id].items() if value != ""} == \
        {key: value for key, value in earlier_summary[finished.id].items() if value != ""}
    assert summary[resumed.id]["state"] == "done" and summary[resumed.id]["equilibrium_over"] == "evolution rows"
    assert _csv_rows(out / "evolution.csv", finished.id) == earlier_text
    # the kept run stays in the evolution figure (and equal-time table), from its kept rows
    assert set(_run_colours(drawn["evolution.png"])) == {finished.id, resumed.id}
    rows = read_evolution(out / "evolution.csv", resumed.id)
    times = [row["orbits"] for row in rows]
    assert times == sorted(times) and len(set(times)) == len(times)
    assert times[0] == pytest.approx(0.0) and times[-1] == pytest.approx(resumed.config.run.orbits, rel=0.01)
    before = [row for row in rows if row["orbits"] < half - 1e-9]
    assert before and _same(before, [row for row in earlier[resumed.id] if row["orbits"] < half - 1e-9])
    assert finished.id in (out / "report.md").read_text() and len(result["rows"]) == 1

    # a third machine has no run's trajectory: every row is kept, the figures of summary numbers and the kept
    # run's end are still drawn, and evolution.csv stays as the second report wrote it
    evolution_text = (out / "evolution.csv").read_text()
    (campaign.run_directory(resumed) / "trajectory.h5").unlink()
    drawn.clear()
    result = report(campaign, n_rays=20_000, out_dir=out, **QUIET)
    assert result["rows"] == [] and (out / "evolution.csv").read_text() == evolution_text
    assert set(_run_colours(drawn["fig6_tau_phys_vs_cohesion.png"])) == {finished.id, resumed.id}
    assert "fig8_kinetic_energy.png" not in drawn and any(name.startswith("snapshots_") for name in drawn)


def test_a_kept_summary_row_reads_back_as_the_report_held_it():
    """summary.csv's text typed back (summary_values) is the row the report wrote, lists included, so kept rows
    group and sort with the rows reported now (a swept list once made the groups' keys text against tuples)."""
    import io
    from ringlmp.campaign import report_figures
    from ringlmp.campaign.report import summary_values
    held = {"id": "0123456789ab", "state": "done", "cohesion_paper_equivalent_pa": 7.0, "patch.tau_dyn": 1.4,
            "patch.size_lambda": [2.0, 2.0], "contact.pkdgrav_parts": ["sliding", "limit_springs"],
            "tau_phys": 1.16, "spans_patch": False, "equilibrium_orbits": None, "structure": "wakes"}
    text = io.StringIO()
    writer = csv.DictWriter(text, fieldnames=list(held))
    writer.writeheader()
    writer.writerow(held)
    (read,) = csv.DictReader(io.StringIO(text.getvalue()))
    assert summary_values(read) == held
    now = {**held, "id": "ba9876543210", "contact.pkdgrav_parts": []}
    columns = ("patch.tau_dyn", "patch.size_lambda", "contact.pkdgrav_parts")
    assert [row["id"] for row in report_figures.in_group_order([now, summary_values(read)], columns)] == \
        ["ba9876543210", "0123456789ab"]
