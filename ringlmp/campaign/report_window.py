"""Every run of a report averaged over one common window of orbits (`sweep report --window T0,T1`).

The summary averages each run over the second half of its own frames, so a 5-orbit run and a 3-orbit run are
averaged over 2.5-5 and 1.5-3 orbits: different epochs of a layer that is still heating. Here every run is averaged
over the same window [T0, T1] orbits, from its evolution rows (report_evolution): the mean and standard deviation
(ddof=1, as the summary's errors) over the frames in the window of each single-frame quantity, the share of those
frames whose strongest wave trails (the label "wakes"), and the frames used. Written as window.csv, window.md and
window_<key>.png (the means against cohesion and against each further numeric swept key, one line per value of
the others, seeds pooled as in the trend figures).
"""

from __future__ import annotations

import csv
from pathlib import Path

import numpy as np
from matplotlib.figure import Figure

from ringlmp.campaign.report_evolution import COLUMNS, RunEvolution, frame_spacing
from ringlmp.campaign.report_figures import (ENSEMBLE_KEYS, GROUP_MARKERS, GROUP_STYLES, label_text, legend_below,
                                            run_colors, save, ticks_at_values, trend_means)

WINDOW_SLACK = 0.01  # frames this share of the run's frame spacing outside the window still belong to it
QUANTITIES = tuple(c for c in COLUMNS if c not in ("orbits", "structure"))  # averaged single-frame columns
PANELS = (("wake_amplitude", "wave amplitude A", "linear"),
          ("wake_frames_share", "frames labelled wakes", "linear"),
          ("sigma_z_m_s", "sigma_z [m s$^{-1}$]", "log"),
          ("kinetic_energy_j_kg", "E/M [J kg$^{-1}$]", "log"),
          ("z_rms_m", "z_rms [m]", "linear"),
          ("largest_aggregate_share", "largest body: share", "linear"))


def window_means(rows: list[dict], start: float, stop: float) -> dict | None:
    """One run's means over its frames with start <= orbits <= stop: each QUANTITY and its standard deviation
    (`<column>_err`, None for one frame; NaN frames, e.g. the shear of a one-particle body, left out), the share of
    frames labelled wakes, the frame count, the first and last frame's time [orbits], and whether the frames cover
    the window (no frame of the run's spacing missing at either end). None if no frame lies in the window."""
    spacing = frame_spacing(rows)
    slack = WINDOW_SLACK * spacing + 1e-9  # a frame written a time step after the window's end is the end's frame
    inside = [r for r in rows if start - slack <= r["orbits"] <= stop + slack]
    if not inside:
        return None
    means = {"frames": len(inside), "first_orbits": inside[0]["orbits"], "last_orbits": inside[-1]["orbits"],
             "covers_window": max(inside[0]["orbits"] - start, stop - inside[-1]["orbits"]) <= spacing + slack,
             "wake_frames_share": float(np.mean([r["structure"] == "wakes" for r in inside]))}
    for column in QUANTITIES:
        values = np.array([float(r[column]) for r in inside])
        values = values[np.isfinite(values)]
        means[column] = float(values.mean()) if values.size else float("nan")
        means[column + "_err"] = float(values.std(ddof=1)) if values.size > 1 else None
    return means


def window_rows(runs: list[RunEvolution], start: float, stop: float) -> list[dict]:
    """Each run's identifying columns, speed unit (omega_r [m s-1]) and window_means, for the runs with frames in
    the window."""
    rows = []
    for run in runs:
        means = window_means(run.rows, start, stop)
        if means is not None:
            rows.append({**run.columns, "label": run.label, "omega_r": run.omega_r, **means})
    return rows


def _plus_minus(row: dict, column: str, scale: float = 1.0, digits: str = ".3g") -> str:
    error = row[column + "_err"]
    value = format(row[column] / scale, digits)
    return value if error is None else f"{value} ± {format(error / scale, '.2g')}"


def write_window(runs: list[RunEvolution], out_dir: Path, window: tuple[float, float],
                 swept_keys: tuple[str, ...], colors: dict | None = None) -> dict[str, Path | list[Path]]:
    """window.csv, window.md and the window figures (window_figure against each numeric swept key with more than
    one value) of the runs over window = (start, stop) [orbits]; swept_keys: the report's varied keys; colors: run
    id -> colour (default report_figures.run_colors of the runs)."""
    from ringlmp.analysis.aggregates import MIN_MEMBERS

    start, stop = window
    rows = window_rows(runs, start, stop)
    paths = {"csv": out_dir / "window.csv", "table": out_dir / "window.md", "figures": []}
    fields = list(dict.fromkeys(key for row in rows for key in row)) or ["id"]
    with open(paths["csv"], "w", newline="") as handle:
        writer = csv.DictWriter(handle, fieldnames=fields)
        writer.writeheader()
        writer.writerows(rows)
    lines = [f"# Runs averaged over {start:g}–{stop:g} orbits", "",
             "Each run's mean ± standard deviation over its frames in the window (the frames used and their times; "
             "⚠: the run's frames do not cover the window). σ in ΩR (each run's own), z_rms about the mean height, "
             "A the relative amplitude of the strongest surface-density wave and the share of frames labelled "
             "wakes (trailing; docs/analysis.md \"Wakes\"), the bodies of touching particles (docs/analysis.md "
             f"\"Aggregates\"): the largest's share and the count of bodies of >= {MIN_MEMBERS} particles.", "",
             "| run | frames (orbits) | E/M (J/kg) | σ_x, σ_y, σ_z (ΩR) | z_rms (m) | > 5 mm/s | A | wakes "
             "| largest aggregate | bodies |", "|---|---|---|---|---|---|---|---|---|---|"]
    for row in rows:
        sigma = ", ".join(_plus_minus(row, f"sigma_{axis}_m_s", row["omega_r"]) for axis in "xyz")
        flag = "" if row["covers_window"] else " ⚠"
        lines.append(f"| {row['label']} | {row['frames']} ({row['first_orbits']:.3g}–{row['last_orbits']:.3g}){flag} "
                     f"| {_plus_minus(row, 'kinetic_energy_j_kg')} | {sigma} | {_plus_minus(row, 'z_rms_m')} "
                     f"| {_plus_minus(row, 'fraction_faster_5mm_s', digits='.2g')} "
                     f"| {_plus_minus(row, 'wake_amplitude', digits='.2g')} | {row['wake_frames_share']:.0%} "
                     f"| {_plus_minus(row, 'largest_aggregate_share', digits='.2g')} "
                     f"| {_plus_minus(row, 'aggregates_count', digits='.2g')} |")
    paths["table"].write_text("\n".join(lines) + "\n")
    for key in ("cohesion.strength",) + tuple(k for k in swept_keys if k != "cohesion.strength"):
        values = {row.get(key) for row in rows}
        if key in ENSEMBLE_KEYS or len(values) < 2 or not all(isinstance(v, (int, float)) for v in values):
            continue
        line_keys = tuple(k for k in swept_keys if k != key and k not in ENSEMBLE_KEYS)
        paths["figures"].append(window_figure(rows, key, line_keys, out_dir / f"window_{key}.png",
                                              f"means over {start:g}–{stop:g} orbits", colors))
    return paths


def draw_window(axes, rows: list[dict], x_key: str, line_keys: tuple[str, ...], colors: dict):
    """The window means (PANELS) against x_key on `axes` (one per panel): each run a point of its colour (colors:
    run id -> colour) with its standard deviation over the window's frames as error bar (open: its frames do not
    cover the window), one grey line per value of line_keys through the mean over seeds (ENSEMBLE_KEYS) at each x;
    returns axes."""
    lines: dict[tuple, list[dict]] = {}
    for row in rows:
        lines.setdefault(tuple(row.get(k) for k in line_keys), []).append(row)
    for ax, (column, label, scale) in zip(axes, PANELS):
        for index, (line_key, line) in enumerate(sorted(lines.items(), key=lambda item: str(item[0]))):
            line = sorted(line, key=lambda r: r[x_key])
            for row in line:
                error, color = row.get(column + "_err"), colors[row["id"]]
                ax.errorbar(row[x_key], row[column], yerr=error, fmt=GROUP_MARKERS[index % len(GROUP_MARKERS)],
                            color=color, mfc=color if row["covers_window"] else "none", capsize=3, zorder=2,
                            gid=row["id"])
            style, marker = GROUP_STYLES[index % len(GROUP_STYLES)], GROUP_MARKERS[index % len(GROUP_MARKERS)]
            ax.plot(*trend_means(line, x_key, column), style, color="0.45", lw=1, zorder=1)
            ax.plot([], [], style, marker=marker, color="0.45", lw=1,  # the legend's entry
                    label=", ".join(label_text(k, v) for k, v in zip(line_keys, line_key)) or None)
        ax.set(ylabel=label, yscale=scale)
    if all(row[x_key] > 0 for row in rows):
        ticks_at_values(axes[-1], [row[x_key] for row in rows])
    axes[-1].set_xlabel(x_key)
    return axes


def window_figure(rows: list[dict], x_key: str, line_keys: tuple[str, ...], path: Path, title: str,
                  colors: dict | None = None) -> Path:
    """draw_window on a new figure with its legend below, written to `path`; colors default to run_colors of the
    rows."""
    figure = Figure(figsize=(6.5, 2.0 * len(PANELS) + 0.8), layout="constrained")
    axes = figure.subplots(len(PANELS), 1, sharex=True, squeeze=False)[:, 0]
    draw_window(axes, rows, x_key, line_keys, colors or run_colors(row["id"] for row in rows))
    axes[0].set_title(f"{title}\n(points: runs, error bars: spread over the frames,\nopen: frames do not cover the "
                      "window; lines: mean over seeds)", fontsize=8)
    legend_below(figure, axes)
    return save(figure, path)
