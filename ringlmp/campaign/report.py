"""`ringlmp sweep report`: analyse finished runs, write summary.csv, report.md (a table per run), the paper's
sweep figures (Figs. 3-6, 8, 10), a trend figure against any further swept number (softening), and each run's
evolution with the runs side by side at equal times (report_evolution: evolution.csv, equal_time.md, evolution.png).

Per run, the equilibrium-averaged values of its analysis.json (written by ringlmp.analysis.pipeline.analyze if
missing) become one CSV row. With partial=True (`sweep report --partial`) runs still running, paused, killed or
failed are reported too from the frames written so far (an interim report: column `state`, `orbits_done`); their analysis goes
to CAMPAIGN_DIR/partial/<id>/, never into a run folder another process owns. Runs whose clump reaches the clump finder's branch limit (a quarter of the patch side:
the structure spans the patch, the paper's red boxes) are flagged `spans_patch` and outlined red in the snapshot grid.
"""

from __future__ import annotations

import csv
import json
import math
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.image import imread

from ringlmp.campaign import store
from ringlmp.campaign.report_evolution import DEFAULT_TIMES_ORBITS, RunEvolution, run_evolution, write_evolution
from ringlmp.campaign.report_tables import write_report_tables
from ringlmp.campaign.spec import Campaign
from ringlmp.physics.cohesion import escape_speed as physics_escape_speed

PAPER_K_N = 4.2e3  # kg s^-2, the paper's normal spring constant (DESIGN §2)
PAPER_TRANSITION_PA = 2.0  # Lu et al. 2018: wakes give way to structureless clumps near 2 Pa (tau_dyn 1.4, eps 0.8)
SPAN_FRACTION = 0.25  # the clump finder's branch limit, fraction of the smaller patch side
MAX_ENERGY_CURVES = 6  # Fig. 8 draws every run of a group up to this many, else the lowest and highest cohesion
GROUP_KEYS = ("particles.density", "contact.restitution_n")  # one figure line / snapshot grid per combination


def escape_speed(config) -> float:
    """v_esc = F_C / sqrt(k_n m_eff) of two equal particles with the cohesion LAMMPS uses (DESIGN §2), m s^-1."""
    return physics_escape_speed(config.cohesion_force, config.k_n, config.reduced_mass)


def paper_equivalent_cohesion(config) -> float:
    """The cohesion c giving the same v_esc at the paper's k_n (= c for runs at the paper's k_n), Pa."""
    return config.cohesion_strength * math.sqrt(PAPER_K_N / config.k_n)


def diagnostic_columns(analysis: dict) -> dict:
    """summary.csv columns of every registered diagnostic, read from its analysis.json entry."""
    from ringlmp.analysis.base import column_value
    from ringlmp.analysis.pipeline import discover
    row = {}
    for key, cls in discover().items():
        for column, path in cls.columns.items():
            row[column] = column_value(analysis.get(key, {}), path)
    return row


def row_for(run: store.RunState, analysis: dict) -> dict:
    """One CSV row: statepoint columns, then equilibrium-averaged results (SI units in the column names)."""
    config = run.statepoint.config
    lx, ly = config.patch_size
    row = {"id": run.statepoint.id, "index": run.statepoint.index, "state": run.state}
    row.update({key: value for key, value in run.statepoint.values.items()})
    row.update({
        "cohesion.strength": config.cohesion.strength, "patch.tau_dyn": config.patch.tau_dyn,
        "particles.density": config.particles.density, "contact.restitution_n": config.contact.restitution_n,
        "contact.restitution_t": config.contact.restitution_t, "contact.softening": config.contact.softening,
        "k_n_kg_s2": config.k_n, "cohesion_paper_equivalent_pa": paper_equivalent_cohesion(config),
        "v_esc_over_omega_r": escape_speed(config) / (config.omega_orbit * config.reference_radius),
        "n_particles": config.n_particles, "patch_radial_m": lx, "patch_azimuthal_m": ly,
        "toomre_wavelength_m": config.toomre_wavelength, "orbits_done": run.orbits_done,
        "equilibrated": analysis.get("equilibrium", {}).get("equilibrated"),
        "equilibrium_time_s": analysis.get("equilibrium", {}).get("time", {}).get("value")})
    if row["equilibrium_time_s"] is not None:
        row["equilibrium_orbits"] = row["equilibrium_time_s"] * config.omega_orbit / (2 * math.pi)
    if config.particles.polydisperse:  # the size fields (identical-particle reports keep their columns)
        row.update({f"particles.{name}": getattr(config.particles, name)
                    for name in ("radius_min", "radius_max", "size_index")})
    row.update(diagnostic_columns(analysis))
    semi_major = row.get("clump_semi_major_axis_m")
    limit_fraction = analysis.get("clump", {}).get("reached_branch_limit_fraction", 0.0)
    row["spans_patch"] = bool(limit_fraction > 0.0 or (semi_major is not None
                                                        and semi_major >= 0.95 * SPAN_FRACTION * min(lx, ly)))
    return row


PARTIAL_STATES = ("running", "paused", "killed", "failed")  # reported by --partial from the frames written so far


def analysis_directory(run: store.RunState, campaign: Campaign) -> Path:
    """Where a run's analysis.json and snapshot.png are: its folder when done, else CAMPAIGN_DIR/partial/<id>."""
    return run.directory if run.state == "done" else campaign.directory / "partial" / run.statepoint.id


def _analysis(run: store.RunState, campaign: Campaign, n_rays: int) -> dict:
    out_dir = analysis_directory(run, campaign)
    path = out_dir / "analysis.json"
    trajectory = run.directory / "trajectory.h5"
    if not path.is_file() or path.stat().st_mtime < trajectory.stat().st_mtime:
        from ringlmp.analysis.pipeline import analyze
        analyze(run.directory, out_dir=out_dir, n_rays=n_rays)
    return json.loads(path.read_text())


def _save(figure: Figure, path: Path) -> Path:
    FigureCanvasAgg(figure)
    figure.savefig(path, dpi=110)
    return path


def _key(row, columns) -> tuple:
    """The row's values of columns, hashable (a swept list such as patch.size_lambda becomes a tuple)."""
    return tuple(tuple(v) if isinstance(v, list) else v for v in (row.get(c) for c in columns))


def _text(name: str, value) -> str:
    """`name=value` for legends and titles: the key's last part, numbers in %g."""
    short = {"cohesion.strength": "c"}.get(name, name.split(".")[-1])
    if isinstance(value, (list, tuple)):
        return f"{short}={'x'.join(f'{v:g}' for v in value)}"
    return f"{short}={value:g}" if isinstance(value, (int, float)) else f"{short}={value}"


def group_columns(rows, sweep_keys) -> tuple[str, ...]:
    """The columns that split runs into figure lines and snapshot-grid rows: tau_dyn, GROUP_KEYS, then every other
    swept key (but cohesion, the x axis) that does split them -- a softening or seed sweep gets a line each, a key
    walked together with another (restitution_t zipped with restitution_n) adds nothing."""
    columns = ("patch.tau_dyn",) + GROUP_KEYS
    for key in sweep_keys:
        if key in columns or key == "cohesion.strength":
            continue
        if len({_key(r, columns + (key,)) for r in rows}) > len({_key(r, columns) for r in rows}):
            columns += (key,)
    return columns


def _groups(rows, columns):
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(_key(row, columns), []).append(row)
    return {key: sorted(value, key=lambda r: r["cohesion_paper_equivalent_pa"]) for key, value in sorted(groups.items())}


def _label(key, columns):
    extra = "".join(f", {_text(name, value)}" for name, value in zip(columns[3:], key[3:]))
    return f"tau={key[0]:g}, rho={key[1]:g}, eps={key[2]:g}{extra}"


def _versus_cohesion(rows, columns, panels, path, title, tau_plateau=False):
    """Columns against the paper-equivalent cohesion, one line per (tau, rho, eps) group, with what the paper's
    text gives: the transition near 2 Pa, and (tau_plateau) tau_phys levelling off near tau_dyn above it."""
    figure = Figure(figsize=(6, 3.2 * len(panels)), layout="constrained")
    axes = figure.subplots(len(panels), 1, squeeze=False)[:, 0]
    for ax, (column, label) in zip(axes, panels):
        for key, group in _groups(rows, columns).items():
            x = [r["cohesion_paper_equivalent_pa"] for r in group]
            y = [np.nan if r[column] is None else r[column] for r in group]
            err_column = column.replace("_m2", "_err_m2").replace("_axis_m", "_axis_err_m") \
                if column != "tau_phys" else "tau_phys_err"
            err = [np.nan if r.get(err_column) is None else r[err_column] for r in group]
            ax.errorbar(x, y, yerr=err, marker="o", capsize=3, label=_label(key, columns))
            flagged = [(xi, yi) for xi, yi, r in zip(x, y, group) if r["spans_patch"]]
            if flagged:
                ax.plot(*zip(*flagged), "s", mfc="none", mec="red", ms=11)
        ax.axvline(PAPER_TRANSITION_PA, color="grey", linestyle="--", linewidth=1,
                   label="paper: wakes → clumps near 2 Pa")
        if tau_plateau:
            for tau in sorted({r["patch.tau_dyn"] for r in rows}):
                ax.axhline(tau, color="grey", linestyle=":", linewidth=1,
                           label=f"paper: tau_phys plateaus near tau_dyn = {tau:g} above the transition")
        ax.set(xscale="log", ylabel=label)
    axes[-1].set_xlabel("cohesion c (paper-equivalent, same v_esc at k_n = 4.2e3 kg s$^{-2}$) [Pa]")
    axes[0].set_title(title)
    axes[0].legend(fontsize=7)
    return _save(figure, path)


def _snapshot_grids(rows, columns, snapshot_dirs, out_dir) -> list[Path]:
    """One grid per (rho, eps): cohesion across, tau_dyn (and any further group column, e.g. softening) down."""
    paths = []
    by_group: dict[tuple, list[dict]] = {}
    for row in rows:
        by_group.setdefault(tuple(row[key] for key in GROUP_KEYS), []).append(row)
    down_columns = ("patch.tau_dyn",) + columns[3:]
    for key, group in sorted(by_group.items()):
        cohesions = sorted({r["cohesion_paper_equivalent_pa"] for r in group})
        downs = sorted({_key(r, down_columns) for r in group})
        figure = Figure(figsize=(max(6.5, 3.4 * len(cohesions)), 3.2 * len(downs) + 0.6), layout="constrained")
        axes = figure.subplots(len(downs), len(cohesions), squeeze=False)
        for ax in axes.flat:
            ax.set_axis_off()
        for r in group:
            ax = axes[downs.index(_key(r, down_columns)), cohesions.index(r["cohesion_paper_equivalent_pa"])]
            snapshot = snapshot_dirs[r["id"]] / "snapshot.png"
            if snapshot.is_file():
                ax.imshow(imread(snapshot))
            done = "" if r["state"] == "done" else f", {r['orbits_done']:.2g} orb. so far"
            structure = f"\n{r['structure']}" if r.get("structure") else ""
            extra = "".join(f", {_text(c, r[c])}" for c in down_columns[1:])
            ax.set_title(f"c={r['cohesion.strength']:.3g} Pa, tau={r['patch.tau_dyn']:g}{extra}{done}{structure}",
                         fontsize=7)
            if r["spans_patch"]:
                ax.set_axis_on()
                ax.set(xticks=[], yticks=[])
                for spine in ax.spines.values():
                    spine.set(color="red", linewidth=3)
        down = ", ".join(c.split(".")[-1] for c in down_columns)
        figure.suptitle(f"rho = {key[0]:g} kg m$^{{-3}}$, eps = {key[1]:g}\n(cohesion across, {down} down; "
                        "red: structure spans the patch)", fontsize=9)
        paths.append(_save(figure, out_dir / f"snapshots_rho{key[0]:g}_eps{key[1]:g}.png"))
    return paths


TREND_PANELS = (("wake_amplitude", "wake_amplitude_err", "strongest wave: relative amplitude A"),
                ("kinetic_energy_total_j_kg", "kinetic_energy_total_err_j_kg", "kinetic energy per mass [J kg$^{-1}$]"),
                ("sigma_z_m_s", "sigma_z_err_m_s", "sigma_z [m s$^{-1}$]"),
                ("tau_phys", "tau_phys_err", "tau_phys"),
                ("clump_semi_major_axis_m", "clump_semi_major_axis_err_m", "clump semi-major axis [m]"))


ENSEMBLE_KEYS = ("patch.seed",)  # pooled in trend figures: realisations of one statepoint, not a trend


def _trend_figure(rows, columns, key, path) -> Path:
    """The results against a swept numeric key other than cohesion (e.g. contact.softening): one line per
    cohesion and group through the mean over seeds; each run a point with its error bar (the standard deviation
    over its averaged frames), so the seed-to-seed spread shows beside it."""
    others = tuple(c for c in columns if c != key and c not in ENSEMBLE_KEYS)
    lines: dict[tuple, list[dict]] = {}
    for row in rows:
        lines.setdefault(_key(row, others) + (row["cohesion.strength"],), []).append(row)
    figure = Figure(figsize=(6, 2.6 * len(TREND_PANELS)), layout="constrained")
    axes = figure.subplots(len(TREND_PANELS), 1, squeeze=False)[:, 0]
    for ax, (column, err_column, label) in zip(axes, TREND_PANELS):
        for index, (line_key, line) in enumerate(sorted(lines.items())):
            color = f"C{index % 10}"
            x = np.array([r[key] for r in line], dtype=float)
            y = np.array([np.nan if r.get(column) is None else r[column] for r in line], dtype=float)
            err = [np.nan if r.get(err_column) is None else r[err_column] for r in line]
            ax.errorbar(x, y, yerr=err, fmt="o", color=color, capsize=3, alpha=0.8)
            at = np.unique(x)
            ax.plot(at, [np.nanmean(y[x == xi]) if np.isfinite(y[x == xi]).any() else np.nan for xi in at],
                    "-", color=color, label=f"c={line_key[-1]:.3g} Pa, " + _label(line_key[:-1], others))
        ax.set(ylabel=label, xscale="log")
    axes[-1].set_xlabel(key + " (points: runs; lines: mean over seeds)")
    axes[0].set_title(f"results against {key}")
    axes[0].legend(fontsize=6)
    return _save(figure, path)


def _kinetic_energy_figure(rows, columns, runs_by_id, path) -> Path:
    from ringlmp.analysis.energy import KineticEnergy
    from ringlmp.io.h5md import Trajectory
    figure = Figure(figsize=(6, 4), layout="constrained")
    ax = figure.subplots()
    for key, group in _groups(rows, columns).items():
        shown = group if len(group) <= MAX_ENERGY_CURVES else (group[0], group[-1])
        for r in shown:
            trajectory = Trajectory(runs_by_id[r["id"]].directory / "trajectory.h5")
            energy = KineticEnergy(trajectory).run().results
            orbits = np.asarray(energy.time) * trajectory.omega_orbit / (2 * np.pi)
            ax.plot(orbits, energy.total, label=f"{_label(key, columns)}, c={r['cohesion.strength']:.3g} Pa")
    ax.set(xlabel="time [orbits]", ylabel="kinetic energy per mass [J kg$^{-1}$]", yscale="log",
           title="kinetic energy" + ("" if all(len(g) <= MAX_ENERGY_CURVES for g in _groups(rows, columns).values())
                                     else ", lowest and highest cohesion"))
    ax.legend(fontsize=7)
    return _save(figure, path)


def _speed_figure(rows, columns, runs_by_id, path) -> Path:
    """Fig. 10: the distribution of peculiar speeds |v - v_shear| in each run's last frame, with the paper's
    observation that no particle of a low-cohesion run is faster than 0.5 cm s^-1."""
    from ringlmp.analysis.dispersion import PAPER_FAST_SPEED
    from ringlmp.io.h5md import Trajectory
    from ringlmp.physics.hill import peculiar_velocities
    figure = Figure(figsize=(6, 4), layout="constrained")
    ax = figure.subplots()
    bins = np.logspace(-5, -1, 81)  # m s^-1
    for key, group in _groups(rows, columns).items():
        for r in group:
            trajectory = Trajectory(runs_by_id[r["id"]].directory / "trajectory.h5")
            last = trajectory[trajectory.n_frames - 1]
            speed = np.linalg.norm(peculiar_velocities(last.positions_hill, last.velocities_hill,
                                                       trajectory.omega_orbit), axis=1)
            orbits = last.time * trajectory.omega_orbit / (2 * np.pi)
            ax.hist(speed, bins=bins, histtype="step", weights=np.full(len(speed), 1.0 / len(speed)),
                    label=f"{_label(key, columns)}, c={r['cohesion.strength']:.3g} Pa, {orbits:.2g} orbits")
    ax.axvline(PAPER_FAST_SPEED, color="grey", linestyle="--", linewidth=1,
               label="paper: no particle faster at low cohesion")
    ax.set(xscale="log", xlabel="peculiar speed |v - v_shear| [m s$^{-1}$]",
           ylabel="fraction of particles per bin (20 per decade)",
           title="Fig. 10: particle speeds in the last frame")
    ax.legend(fontsize=6)
    return _save(figure, path)


def _reportable(run: store.RunState, partial: bool) -> bool:
    if run.state == "done":
        return True
    return partial and run.state in PARTIAL_STATES and run.orbits_done > 0 and \
        (run.directory / "trajectory.h5").is_file()


def _run_label(run: store.RunState) -> str:
    """A run's short name in tables and legends: its id's first 6 digits and swept values (c for cohesion)."""
    values = ", ".join(_text(key, value) for key, value in run.statepoint.values.items())
    return f"{run.statepoint.id[:6]} {values}".strip()


def report(campaign: Campaign, n_rays: int = 200_000, partial: bool = False, log=print,
           times_orbits=DEFAULT_TIMES_ORBITS) -> dict:
    """Analyse every done run lacking analysis.json; write CAMPAIGN_DIR/summary.csv and figures; return their paths.

    Runs not done are left out (and listed) unless partial=True, which reports running, paused, killed and failed
    runs from the frames written so far (analysis in CAMPAIGN_DIR/partial/<id>); n_rays: Monte-Carlo rays per frame for
    tau_phys."""
    runs = store.states(campaign)
    done = [run for run in runs if _reportable(run, partial)]
    for run in runs:
        if run not in done:
            log(f"ringlmp sweep report: {run.statepoint.id} is {run.state}, left out")
        elif run.state != "done":
            log(f"ringlmp sweep report: {run.statepoint.id} is {run.state} at {run.orbits_done:.3g} orbits: "
                "reported from the frames so far")
    rows = [row_for(run, _analysis(run, campaign, n_rays)) for run in done]
    campaign.directory.mkdir(parents=True, exist_ok=True)
    summary = campaign.directory / "summary.csv"
    columns = list(dict.fromkeys(key for row in rows for key in row)) or ["id"]
    with open(summary, "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=columns)
        writer.writeheader()
        writer.writerows(rows)
    figures = []
    if rows:
        by_id = {run.statepoint.id: run for run in done}
        columns = group_columns(rows, campaign.sweep_keys)
        figures.append(_versus_cohesion(rows, columns, [("clump_semi_major_axis_m", "clump semi-major axis [m]"),
                                                        ("clump_max_number_density_m2", "max number density [m$^{-2}$]")],
                                        campaign.directory / "fig5_clumps_vs_cohesion.png", "Fig. 5"))
        figures.append(_versus_cohesion(rows, columns, [("tau_phys", "photometric optical depth tau_phys")],
                                        campaign.directory / "fig6_tau_phys_vs_cohesion.png", "Fig. 6",
                                        tau_plateau=True))
        figures.extend(_snapshot_grids(rows, columns, {key: analysis_directory(run, campaign)
                                                       for key, run in by_id.items()}, campaign.directory))
        figures.append(_kinetic_energy_figure(rows, columns, by_id, campaign.directory / "fig8_kinetic_energy.png"))
        figures.append(_speed_figure(rows, columns, by_id, campaign.directory / "fig10_speeds.png"))
        for key in columns[3:]:
            if all(isinstance(row[key], (int, float)) and row[key] > 0 for row in rows):
                figures.append(_trend_figure(rows, columns, key, campaign.directory / f"trend_{key}.png"))
        evolutions = [RunEvolution(_run_label(run), {"id": run.statepoint.id, **run.statepoint.values},
                                   run_evolution(run.directory / "trajectory.h5"),
                                   run.statepoint.config.omega_orbit * run.statepoint.config.reference_radius)
                      for run in done]
        evolution = write_evolution(evolutions, campaign.directory, times_orbits)
        figures.append(evolution["figure"])
    tables = write_report_tables([(row, run.statepoint.config) for row, run in zip(rows, done)],
                                 campaign.directory / "report.md",
                                 f"Campaign {campaign.name}" + (" (interim: runs not done included)" if partial else ""))
    return {"summary": summary, "figures": figures, "rows": rows, "tables": tables,
            "equal_time": campaign.directory / "equal_time.md" if rows else None}
