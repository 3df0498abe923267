"""How each run of a campaign evolves, frame by frame, and the runs compared at equal times (`sweep report`).

A campaign's runs are rarely at the same time: a cheap wake run has done 5 orbits while a clumpy one is at 1.3, so
their averages over "the second half of the frames" compare different epochs. Per run, every k-th frame gives one
row of single-frame quantities: kinetic energy per mass [J kg-1], the peculiar-velocity dispersion sigma_x, y, z
[m s-1], the rms height z_rms about the mean [m], the fraction of particles faster than the paper's 5 mm s-1 and the
fastest peculiar speed [m s-1], the strongest wave of the surface density (relative amplitude A, wavelength [m],
pitch [deg from +y, positive trailing] and the structure label, ringlmp.analysis.wakes) and the bodies of touching
particles (ringlmp.analysis.aggregates): the largest's share of the particles, its radial width and azimuthal length
[m] and the shear across it [Omega], and the count and particle share of the bodies of at least its MIN_MEMBERS
particles, all of bodies "linked" within 1.02 (R_i + R_j) as every record's; then (BODY_COLUMNS, which a record's
evolution.csv may lack) of bodies of overlapping particles ("touching"): the kinetic energy per mass split into
the bodies' translation and rotation, the motion inside them and the particles' spin (ringlmp.analysis.body_energy;
the four add up to the kinetic energy), the largest body's share of the particles, the bodies of >= MIN_MEMBERS
particles per lambda_c^2 and the largest body's radial width / L_x (ringlmp.analysis.body_mass). Written as
evolution.csv, equal_time.md (the runs side by side at chosen times, each at its nearest frame) and evolution.png
(A, the pitch, sigma_z, E/M, the fast fraction, the largest aggregate's and the largest touching body's share
and tau_phys against time; a record's rows without a column are gaps).
"""

from __future__ import annotations

import csv
import math
from pathlib import Path

from dataclasses import dataclass

import numpy as np
from matplotlib.figure import Figure

from ringlmp.campaign.report_figures import legend_below, run_colors, save

MAX_FRAMES = 60  # frames analysed per run (every k-th of its frames, the last always among them)
DEFAULT_TIMES_ORBITS = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0)  # equal_time.md rows, where runs have frames near them

COLUMNS = ("orbits", "kinetic_energy_j_kg", "sigma_x_m_s", "sigma_y_m_s", "sigma_z_m_s", "z_rms_m",
           "fraction_faster_5mm_s", "fastest_m_s", "wake_amplitude", "wake_wavelength_m", "wake_pitch_deg", "structure",
           "largest_aggregate_share",
           "largest_aggregate_width_m", "largest_aggregate_length_m", "largest_aggregate_shear_omega",
           "aggregates_count", "share_in_aggregates")
BODY_COLUMNS = ("ke_body_translation_j_kg", "ke_body_rotation_j_kg", "ke_in_bodies_j_kg", "ke_spin_j_kg",
                "largest_body_share", "large_bodies_per_lambda_c2", "largest_body_width_lx",  # touching bodies
                "tau_phys")  # normal-incidence photometric optical depth (TAU_RAYS rays per frame)
TAU_RAYS = 200_000  # rays per frame for tau_phys: binomial error ~3e-3 at tau ~ 1


@dataclass
class RunEvolution:
    """One run's evolution: its label, its identifying csv columns (id, swept values), rows, speed unit [m s-1]."""

    label: str
    columns: dict
    rows: list[dict]
    omega_r: float


def run_evolution(trajectory_path: Path, max_frames: int = MAX_FRAMES) -> list[dict]:
    """Rows of single-frame quantities (COLUMNS and BODY_COLUMNS) for up to max_frames evenly spaced frames of one
    trajectory, from the analyses that define them (kinetic energy, velocity dispersion, vertical structure, wake
    spectrum, aggregates, body energy, body mass function)."""
    from ringlmp.analysis.aggregates import Aggregates
    from ringlmp.analysis.body_energy import BodyEnergy
    from ringlmp.analysis.body_mass import BodyMassFunction
    from ringlmp.analysis.dispersion import VelocityDispersion
    from ringlmp.analysis.energy import KineticEnergy
    from ringlmp.analysis.optical_depth import OpticalDepth
    from ringlmp.analysis.vertical import VerticalStructure
    from ringlmp.analysis.wakes import WakeSpectrum
    from ringlmp.io.h5md import Trajectory

    trajectory = Trajectory(trajectory_path)
    n = trajectory.n_frames
    every = max(1, math.ceil(n / max_frames))
    selected = trajectory.select(sorted(set(range(n - 1, -1, -every))))
    energy = KineticEnergy(selected).run().results.total
    dispersion = VelocityDispersion(selected).run().results
    heights = VerticalStructure(selected).run().results.scale_height
    wakes = WakeSpectrum(selected).run().results
    bodies = Aggregates(selected).run().results
    energy_split = BodyEnergy(selected).run().results
    touching = BodyMassFunction(selected).run().results
    tau_phys = OpticalDepth(selected, n_rays=TAU_RAYS).run().results.tau_phys
    orbits = selected.times * trajectory.omega_orbit / (2 * math.pi)
    return [{"orbits": float(orbits[i]), "kinetic_energy_j_kg": float(energy[i]),
             **{f"sigma_{axis}_m_s": float(dispersion.sigma[i][k]) for k, axis in enumerate("xyz")},
             "z_rms_m": float(heights[i]), "fraction_faster_5mm_s": float(dispersion.fast_fraction[i]),
             "fastest_m_s": float(dispersion.fastest[i]), "wake_amplitude": float(wakes.amplitude[i]),
             "wake_wavelength_m": float(wakes.wavelength[i]), "wake_pitch_deg": float(wakes.pitch_angle_deg[i]),
             "structure": wakes.structure[i], "largest_aggregate_share": float(bodies.largest_share[i]),
             "largest_aggregate_width_m": float(bodies.largest_width[i]),
             "largest_aggregate_length_m": float(bodies.largest_length[i]),
             "largest_aggregate_shear_omega": float(bodies.largest_shear[i]),
             "aggregates_count": int(bodies.count[i]), "share_in_aggregates": float(bodies.share_in_aggregates[i]),
             "ke_body_translation_j_kg": float(energy_split.translation[i]),
             "ke_body_rotation_j_kg": float(energy_split.rotation[i]),
             "ke_in_bodies_j_kg": float(energy_split.internal[i]), "ke_spin_j_kg": float(energy_split.spin[i]),
             "largest_body_share": float(touching.largest_share[i]),
             "large_bodies_per_lambda_c2": float(touching.large_per_toomre_area[i]),
             "largest_body_width_lx": float(touching.largest_width_share[i]), "tau_phys": float(tau_phys[i])}
            for i in range(len(selected))]


def read_evolution(path: Path, run_id: str) -> list[dict]:
    """One run's rows of an evolution.csv that write_evolution wrote, its numbers parsed (COLUMNS, and the
    BODY_COLUMNS the file has)."""
    with open(path, newline="") as handle:
        return [parsed_row(frame) for frame in csv.DictReader(handle) if frame["id"] == run_id]


def parsed_row(frame: dict) -> dict:
    """An evolution.csv row as csv reads it (strings) with its numbers parsed: COLUMNS and the BODY_COLUMNS it has."""
    return {**{column: frame[column] if column == "structure" else
               int(frame[column]) if column == "aggregates_count" else float(frame[column]) for column in COLUMNS},
            **{column: float(frame[column]) for column in BODY_COLUMNS if frame.get(column, "") != ""}}


def equilibrium_of_rows(rows: list[dict], omega_orbit: float) -> dict:
    """summary.csv's equilibrium columns (equilibrated, equilibrium_time_s, equilibrium_orbits) from MSER on the
    rows' kinetic energy (ringlmp.analysis.equilibrium): for a run whose trajectory here lacks its earlier frames,
    whose own analysis sees only the frames since its resume. omega_orbit in s^-1."""
    from ringlmp.analysis.equilibrium import EquilibriumDetector
    orbits = np.array([row["orbits"] for row in rows])
    found = EquilibriumDetector(orbits * 2.0 * math.pi / omega_orbit,
                                [row["kinetic_energy_j_kg"] for row in rows]).run().results
    start = float(orbits[found.index])
    return {"equilibrated": found.equilibrated, "equilibrium_time_s": found.time,
            **({"equilibrium_orbits": start} if found.equilibrated else {})}


def with_earlier_rows(earlier: list[dict], rows: list[dict], first_frame_orbits: float) -> list[dict]:
    """A run's rows from its trajectory (parsed, in time order) after those of `earlier` (an earlier report's,
    parsed) from before the trajectory's first frame at `first_frame_orbits`: a run resumed on a machine that lacks
    its earlier frames keeps them. (The rows thin the frames from the last one back, so the first row can come
    after the first frame: an earlier report's row between the two is of frames this trajectory has.)"""
    if not rows:
        return list(earlier)
    return [row for row in earlier if row["orbits"] < first_frame_orbits - 1e-9] + rows


def first_frame_orbits(trajectory_path: Path) -> float:
    """The time of a trajectory's first frame [orbits]."""
    from ringlmp.campaign.report_times import orbits_of
    from ringlmp.io.h5md import Trajectory
    return float(orbits_of(Trajectory(trajectory_path))[0])


def nearest(rows: list[dict], orbits: float, spacing: float) -> dict | None:
    """The row nearest in time to `orbits`, if within half the rows' spacing [orbits] of it."""
    if not rows:
        return None
    row = min(rows, key=lambda r: abs(r["orbits"] - orbits))
    return row if abs(row["orbits"] - orbits) <= 0.5 * spacing + 1e-9 else None


def frame_spacing(rows: list[dict]) -> float:
    """The median time between a run's rows [orbits] (0 for one row)."""
    times = [r["orbits"] for r in rows]
    return float(np.median(np.diff(times))) if len(times) > 1 else 0.0


def write_evolution(runs: list[RunEvolution], out_dir: Path, times_orbits=DEFAULT_TIMES_ORBITS,
                    colors: dict | None = None, kept_rows: list[dict] = (),
                    kept_runs: list[RunEvolution] = ()) -> dict[str, Path]:
    """evolution.csv, equal_time.md and evolution.png (draw_evolution, its legend below) of the runs; times_orbits:
    the equal-time table's times; colors: run id -> colour (default report_figures.run_colors of the runs);
    kept_rows: an earlier evolution.csv's rows (as csv reads them) of runs not reported now, written back as they
    were (in the csv); kept_runs: those runs made from them (parsed_row), drawn and tabled after `runs`."""
    from ringlmp.analysis.aggregates import MIN_MEMBERS

    paths = {"csv": out_dir / "evolution.csv", "table": out_dir / "equal_time.md", "figure": out_dir / "evolution.png"}
    run_columns = list(dict.fromkeys(key for run in runs for key in run.columns))
    with open(paths["csv"], "w", newline="") as handle:
        body_columns = [column for column in BODY_COLUMNS if any(column in row for run in runs for row in run.rows)
                        or any(row.get(column, "") != "" for row in kept_rows)]
        fields = run_columns + list(COLUMNS) + body_columns
        fields += list(dict.fromkeys(key for row in kept_rows for key in row if key not in fields))
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        for run in runs:
            writer.writerows({**run.columns, **row} for row in run.rows)
        writer.writerows(kept_rows)
    lines = ["# Runs at equal times", "",
             "Each run at its frame nearest to the time (single frames: no average). σ in ΩR (each run's own; "
             f"{runs[0].omega_r * 1e3:.3g} mm s⁻¹ for the first), z_rms about the mean height, A the relative "
             "amplitude and the pitch (deg from +y, positive trailing) of the strongest "
             "surface-density wave and the frame's structure label (docs/analysis.md \"Wakes\"); the bodies of "
             "touching particles (docs/analysis.md \"Aggregates\"): the largest's share of the particles and its "
             f"radial width x azimuthal length, and how many bodies of >= {MIN_MEMBERS} particles hold what share.", ""]
    shown = [*runs, *kept_runs]
    for orbits in times_orbits:
        present = [(run, nearest(run.rows, orbits, frame_spacing(run.rows))) for run in shown]
        present = [(run, row) for run, row in present if row is not None]
        if not present:
            continue
        lines += [f"## {orbits:g} orbits", "",
                  "| run | orbits | E/M (J/kg) | σ_x, σ_y, σ_z (ΩR) | z_rms (m) | > 5 mm/s | fastest (mm/s) "
                  "| structure (A, pitch) "
                  f"| largest aggregate (share; m x m) | bodies >= {MIN_MEMBERS} (count; share) |",
                  "|---|---|---|---|---|---|---|---|---|---|"]
        for run, row in present:
            sigma = ", ".join(f"{row[f'sigma_{axis}_m_s'] / run.omega_r:.3g}" for axis in "xyz")
            lines.append(f"| {run.label} | {row['orbits']:.3g} | {row['kinetic_energy_j_kg']:.3g} | {sigma} | "
                         f"{row['z_rms_m']:.3g} | {row['fraction_faster_5mm_s']:.2g} | "
                         f"{row['fastest_m_s'] * 1e3:.3g} | "
                         f"{row['structure']} ({row['wake_amplitude']:.2g}, {row['wake_pitch_deg']:.0f}°) | "
                         f"{row['largest_aggregate_share']:.2g}; "
                         f"{row['largest_aggregate_width_m']:.0f} x {row['largest_aggregate_length_m']:.0f} | "
                         f"{row['aggregates_count']:d}; {row['share_in_aggregates']:.2g} |")
        lines.append("")
    paths["table"].write_text("\n".join(lines))
    figure = Figure(figsize=(7, 2.1 * len(EVOLUTION_PANELS) + 1.5), layout="constrained")
    axes = figure.subplots(len(EVOLUTION_PANELS), 1, sharex=True)
    draw_evolution(axes, shown, colors or run_colors(run.columns["id"] for run in shown))
    axes[0].set_title("evolution of each run (single frames)")
    legend_below(figure, axes)
    save(figure, paths["figure"])
    return paths


EVOLUTION_PANELS = (("wake_amplitude", "strongest wave:\nrelative amplitude A", "linear"),
                    ("wake_pitch_deg", "strongest wave: pitch\n[deg, trailing > 0]", "linear"),
                    ("sigma_z_m_s", "sigma_z [m s$^{-1}$]", "log"),
                    ("kinetic_energy_j_kg", "kinetic energy\nper mass [J kg$^{-1}$]", "log"),
                    ("fraction_faster_5mm_s", "fraction faster\nthan 5 mm s$^{-1}$", "linear"),
                    ("largest_aggregate_share", "largest aggregate:\nshare of particles", "linear"),
                    ("largest_body_share", "largest body of touching\nparticles: share", "log"),
                    ("tau_phys", "photometric optical\ndepth tau_phys", "linear"))


def draw_evolution(axes, runs: list[RunEvolution], colors: dict):
    """EVOLUTION_PANELS against time [orbits] on `axes` (one per panel), each run a line of its colour (colors:
    run id -> colour) labelled by its label; returns axes."""
    for ax, (column, label, scale) in zip(axes, EVOLUTION_PANELS):
        for run in runs:  # a row without the column (written before its diagnostic existed) is a gap
            values = [np.nan if r.get(column) is None else r[column] for r in run.rows]
            ax.plot([r["orbits"] for r in run.rows], values, marker=".",
                    color=colors[run.columns["id"]], label=run.label, gid=run.columns["id"])
        ax.set(ylabel=label, yscale=scale)
    axes[-1].set_xlabel("time [orbits]")
    return axes
