"""The line figures of `ringlmp sweep report` from summary.csv rows: Figs. 5, 6 against cohesion, Fig. 8 (kinetic
energy), Fig. 10 (speeds), and trends against a further swept number (softening); the snapshot grids (Figs. 3-4)
are report_snapshots'.

Rows are split into figure lines and grid rows by group_columns: tau_dyn, rho, eps and every other swept key that
splits them (softening, seed, patch size); seeds are pooled in trend figures. Each run has one colour in every figure
of a report (run_colors): its curve in Figs. 8 and 10 and evolution.png, its point in the figures against cohesion
and the swept keys, where the lines through a group's points are grey. A red open square marks a run stopped
before the campaign's asked length (the paper's red boxes). Each draw_* function draws on given Axes and returns
them, its artists labelled for a legend; the other functions draw a new figure, add the legend below it and write it.
"""

from __future__ import annotations

import textwrap
from pathlib import Path

import numpy as np
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.ticker import NullFormatter

PAPER_TRANSITION_PA = 2.0  # Lu et al. 2018: wakes give way to structureless clumps near 2 Pa (tau_dyn 1.4, eps 0.8)
MAX_ENERGY_CURVES = 6  # Fig. 8 draws every run of a group up to this many, else the lowest and highest cohesion
GROUP_KEYS = ("particles.density", "contact.restitution_n")  # one figure line / snapshot grid per combination
ERROR_COLUMNS = {"clump_semi_major_axis_m": "clump_semi_major_axis_err_m",  # summary.csv column -> its error's
                 "clump_max_number_density_m2": "clump_max_number_density_err_m2", "tau_phys": "tau_phys_err",
                 "largest_aggregate_share": "largest_aggregate_share_err"}
GROUP_STYLES = ("-", "--", ":", "-.")  # the grey lines through a group's runs
GROUP_MARKERS = ("o", "s", "^", "D", "v", "P")
SHORT_NAMES = {"cohesion.strength": "c", "patch.tau_dyn": "tau", "particles.density": "rho",
               "contact.restitution_n": "eps"}  # label_text's names (else a key's last part)
LEGEND_CHARACTERS = 110  # characters of legend text a 6-inch-wide figure holds in one line at 6.5 pt


def save(figure: Figure, path: Path, dpi: int = 110) -> Path:
    """Write `figure` to `path` (PNG) through the Agg canvas; returns the path."""
    FigureCanvasAgg(figure)
    figure.savefig(path, dpi=dpi)
    return path


def run_colors(ids) -> dict[str, tuple]:
    """One colour (RGBA) per run id, in the order given: tab10's for up to 10 runs, tab20's for up to 20, else
    evenly spaced along turbo. A report computes it once and passes it to every figure, whose artists of a run
    carry its id as gid (so an SVG names them, and a test finds them)."""
    ids = list(dict.fromkeys(ids))
    if len(ids) <= 20:
        palette = colormaps["tab10" if len(ids) <= 10 else "tab20"]
        return {run_id: palette(index) for index, run_id in enumerate(ids)}
    return {run_id: colormaps["turbo"](value) for run_id, value in zip(ids, np.linspace(0.05, 0.95, len(ids)))}


def stopped_early(row: dict) -> bool:
    """Whether a run stopped before the campaign's asked length: its state is not "done" (a run done by its early
    stop at equilibrium reached what the campaign asked)."""
    return row.get("state", "done") != "done"


def legend_below(figure: Figure, axes, fontsize: float = 6.5) -> None:
    """One legend of the labelled artists of `axes` (each label once) below the figure's panels, labels wrapped to
    the figure's width, in as many columns as they fit; the figure grows by the legend's height."""
    entries = {}
    for ax in np.atleast_1d(axes):
        for handle, label in zip(*ax.get_legend_handles_labels()):
            entries.setdefault(label, handle)
    if not entries:
        return
    line = int(LEGEND_CHARACTERS * figure.get_figwidth() / 6)
    labels = {label: textwrap.fill(label, line - 6, subsequent_indent="  ") for label in entries}
    width = max(len(text_line) for text in labels.values() for text_line in text.splitlines()) + 6
    columns = max(1, min(4, len(entries), line // width))
    figure.legend(entries.values(), labels.values(), loc="outside lower center", ncols=columns, fontsize=fontsize)
    rows = sum(text.count("\n") + 1 for text in labels.values()) / columns
    figure.set_figheight(figure.get_figheight() + 1.35 * fontsize / 72 * (rows + 1))


def row_key(row, columns) -> tuple:
    """The row's values of columns, hashable (a swept list such as patch.size_lambda becomes a tuple)."""
    return tuple(tuple(v) if isinstance(v, list) else v for v in (row.get(c) for c in columns))


def label_text(name: str, value) -> str:
    """`name=value` for legends and titles: the key's last part, numbers in %g; a list of numbers joined by x
    (patch.size_lambda = 2x2), of names by + (contact.pkdgrav_parts = sliding+rolling_limit, none if empty)."""
    short = SHORT_NAMES.get(name, name.split(".")[-1])
    if isinstance(value, (list, tuple)):
        if value and all(isinstance(v, (int, float)) for v in value):
            return f"{short}={'x'.join(f'{v:g}' for v in value)}"
        return f"{short}={'+'.join(str(v) for v in value) or 'none'}"
    return f"{short}={value:g}" if isinstance(value, (int, float)) else f"{short}={value}"


def group_columns(rows, sweep_keys) -> tuple[str, ...]:
    """The columns that split runs into figure lines and snapshot-grid rows: tau_dyn, GROUP_KEYS, then every other
    swept key (but cohesion, the x axis) that does split them -- a softening or seed sweep gets a line each, a key
    walked together with another (restitution_t zipped with restitution_n) adds nothing."""
    columns = ("patch.tau_dyn",) + GROUP_KEYS
    for key in sweep_keys:
        if key in columns or key == "cohesion.strength":
            continue
        if len({row_key(r, columns + (key,)) for r in rows}) > len({row_key(r, columns) for r in rows}):
            columns += (key,)
    return columns


def _groups(rows, columns):
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(row_key(row, columns), []).append(row)
    return {key: sorted(value, key=lambda r: r["cohesion_paper_equivalent_pa"]) for key, value in sorted(groups.items())}


def in_group_order(rows, columns) -> list[dict]:
    """The rows group by group (group_columns' values), each group by cohesion: the order of legends and colours."""
    return [row for group in _groups(rows, columns).values() for row in group]


def _number(row, column) -> float:
    value = row.get(column)
    return np.nan if value in (None, "") else float(value)


def draw_runs_against(ax, lines: dict[str, list[dict]], x_key: str, column: str, colors: dict, err_column=None,
                      mean_line=None):
    """On `ax`: each run of each line (label -> its rows) a point of its run colour at (x_key, column) with its
    error bar (err_column) and its line's marker, each line grey through its points (or through
    mean_line(rows, x_key, column): (x, y)), a red open square on each run stopped early and a black open triangle
    on each whose clump spans the patch; the legend entries are the lines' style and marker, then the flags.
    Returns ax."""
    flags = {"stopped before the asked length": ("s", "red", 12, stopped_early),
             "clump spans the patch (size a lower bound)": ("^", "k", 11,
                                                            lambda r: r.get("spans_patch") in (True, "True"))}
    flagged = {label: [] for label in flags}
    for index, (label, line) in enumerate(lines.items()):
        line = sorted(line, key=lambda r: r[x_key])
        style, marker = GROUP_STYLES[index % len(GROUP_STYLES)], GROUP_MARKERS[index % len(GROUP_MARKERS)]
        x, y = (mean_line(line, x_key, column) if mean_line else
                ([r[x_key] for r in line], [_number(r, column) for r in line]))
        ax.plot(x, y, style, color="0.45", lw=1, zorder=1)
        ax.plot([], [], style, marker=marker, color="0.45", lw=1, label=label)  # the legend's entry
        for row in line:
            error = _number(row, err_column) if err_column else np.nan
            ax.errorbar(row[x_key], _number(row, column), yerr=None if np.isnan(error) else error, fmt=marker,
                        color=colors[row["id"]], capsize=3, ms=5, zorder=2, gid=row["id"])
            for flag, (_, _, _, applies) in flags.items():
                if applies(row):
                    flagged[flag].append((row[x_key], _number(row, column)))
    for flag, points in flagged.items():
        if points:
            shape, color, size, _ = flags[flag]
            ax.plot(*zip(*points), shape, mfc="none", mec=color, ms=size, ls="none", zorder=3, label=flag)
    return ax


def ticks_at_values(ax, values) -> None:
    """Log x axis with a tick labelled to 3 digits at each of the values (> 0; one of any within 5 % of each other)
    and no other labels."""
    at = []
    for value in sorted(set(values)):
        if not at or value > 1.05 * at[-1]:
            at.append(value)
    ax.set_xscale("log")
    ax.set_xticks(at, [f"{x:.3g}" for x in at])
    ax.xaxis.set_minor_formatter(NullFormatter())


def _group_labels(groups: dict, columns) -> dict:
    """A legend label per group key: the group columns whose values differ between groups (all of them for one)."""
    varying = [i for i in range(len(columns)) if len({key[i] for key in groups}) > 1] or range(len(columns))
    return {key: ", ".join(label_text(columns[i], key[i]) for i in varying) for key in groups}


def draw_versus_cohesion(axes, rows, columns, panels, colors, tau_plateau=False):
    """Columns against the paper-equivalent cohesion on `axes` (one per panel: (column, label) or (column, label,
    error column); ERROR_COLUMNS gives a 2-tuple's), one grey line per group (columns), each run a point of its
    colour (colors: id -> colour) with its error, and what the paper's text gives: the transition near 2 Pa, and
    (tau_plateau) tau_phys levelling off near tau_dyn above it; returns axes."""
    groups = _groups(rows, columns)
    labels = _group_labels(groups, columns)
    for ax, (column, label, *error) in zip(axes, panels):
        draw_runs_against(ax, {labels[key]: group for key, group in groups.items()}, "cohesion_paper_equivalent_pa",
                          column, colors, error[0] if error else ERROR_COLUMNS.get(column))
        ax.axvline(PAPER_TRANSITION_PA, color="grey", linestyle="--", linewidth=1,
                   label="paper: wakes → clumps near 2 Pa")
        if tau_plateau:
            for tau in sorted({r["patch.tau_dyn"] for r in rows}):
                ax.axhline(tau, color="grey", linestyle=":", linewidth=1,
                           label=f"paper: tau_phys plateaus near tau_dyn = {tau:g} above the transition")
        ax.set(ylabel=label)
        ticks_at_values(ax, [r["cohesion_paper_equivalent_pa"] for r in rows])
    axes[-1].set_xlabel("cohesion c (paper-equivalent, same v_esc at k_n = 4.2e3 kg s$^{-2}$) [Pa]")
    return axes


def versus_cohesion(rows, columns, panels, path, title, tau_plateau=False, colors=None) -> Path:
    """draw_versus_cohesion on a new figure with its legend below, written to `path`; colors default to
    run_colors of the rows."""
    figure = Figure(figsize=(6, 2.8 * len(panels) + 0.4), layout="constrained")
    axes = figure.subplots(len(panels), 1, squeeze=False, sharex=True)[:, 0]
    draw_versus_cohesion(axes, rows, columns, panels, colors or run_colors(r["id"] for r in rows), tau_plateau)
    axes[0].set_title(title)
    legend_below(figure, axes)
    return save(figure, path)


TREND_PANELS = (("wake_amplitude", "wake_amplitude_err", "strongest wave:\nrelative amplitude A"),
                ("kinetic_energy_total_j_kg", "kinetic_energy_total_err_j_kg", "kinetic energy\nper mass [J kg$^{-1}$]"),
                ("sigma_z_m_s", "sigma_z_err_m_s", "sigma_z [m s$^{-1}$]"),
                ("tau_phys", "tau_phys_err", "tau_phys"),
                ("clump_semi_major_axis_m", "clump_semi_major_axis_err_m", "clump semi-major\naxis [m]"))


ENSEMBLE_KEYS = ("patch.seed",)  # pooled in trend figures: realisations of one statepoint, not a trend


def _trend_groups(rows, columns, key) -> tuple[tuple[str, ...], dict[tuple, list[dict]]]:
    """The columns that name a trend line (the group columns but `key` and the seeds) and the rows per line, keyed
    by those columns' values and then the cohesion."""
    others = tuple(c for c in columns if c != key and c not in ENSEMBLE_KEYS)
    lines: dict[tuple, list[dict]] = {}
    for row in rows:
        lines.setdefault(row_key(row, others) + (row["cohesion.strength"],), []).append(row)
    return others, dict(sorted(lines.items()))


def trend_means(line: list[dict], key: str, column: str) -> tuple[np.ndarray, np.ndarray]:
    """The distinct values of `key` in one trend line and the mean of `column` over the runs (seeds) at each."""
    x = np.array([r[key] for r in line], dtype=float)
    y = np.array([np.nan if r.get(column) is None else r[column] for r in line], dtype=float)
    at = np.unique(x)
    return at, np.array([np.nanmean(y[x == xi]) if np.isfinite(y[x == xi]).any() else np.nan for xi in at])


def draw_trend(axes, rows, columns, key, colors):
    """TREND_PANELS against a swept numeric key other than cohesion (e.g. contact.softening) on `axes` (one per
    panel): one grey line per cohesion and group through the mean over seeds (trend_means), each run a point of
    its colour with its error bar (the standard deviation over its averaged frames), so the seed-to-seed spread
    shows beside it; returns axes."""
    others, lines = _trend_groups(rows, columns, key)
    groups = _group_labels({line_key[:-1]: None for line_key in lines}, others)
    labelled = {f"c={line_key[-1]:.3g} Pa, " + groups[line_key[:-1]]: line for line_key, line in lines.items()}
    for ax, (column, err_column, label) in zip(axes, TREND_PANELS):
        draw_runs_against(ax, labelled, key, column, colors, err_column, mean_line=trend_means)
        ax.set(ylabel=label)
        ax.ticklabel_format(axis="y", style="sci", scilimits=(-3, 4))
        ticks_at_values(ax, [r[key] for r in rows])
    axes[-1].set_xlabel(key + " (points: runs; lines: mean over seeds)")
    return axes


def trend_figure(rows, columns, key, path, colors=None) -> Path:
    """draw_trend on a new figure with its legend below, written to `path`; colors default to run_colors of the
    rows."""
    figure = Figure(figsize=(6, 2.3 * len(TREND_PANELS)), layout="constrained")
    axes = figure.subplots(len(TREND_PANELS), 1, squeeze=False, sharex=True)[:, 0]
    draw_trend(axes, rows, columns, key, colors or run_colors(r["id"] for r in rows))
    axes[0].set_title(f"results against {key}")
    legend_below(figure, axes)
    return save(figure, path)


def run_label(row: dict, keys=("cohesion.strength",)) -> str:
    """A run's short name in tables and legends: its id's first 6 digits and its values of keys (c for cohesion)."""
    values = ", ".join(label_text(key, row[key]) for key in keys)
    return f"{row['id'][:6]} {values}".strip()


def energy_curves_shown(rows, columns) -> list[dict]:
    """The rows Fig. 8 draws: every run of a group of up to MAX_ENERGY_CURVES, else its lowest and highest
    cohesion."""
    return [r for group in _groups(rows, columns).values()
            for r in (group if len(group) <= MAX_ENERGY_CURVES else (group[0], group[-1]))]


def draw_kinetic_energy(ax, rows, trajectory_paths: dict, colors: dict, labels: dict):
    """Fig. 8 on `ax`: each row's run's kinetic energy per mass [J kg-1] against time [orbits] in its colour,
    labelled; trajectory_paths, colors, labels: run id -> trajectory.h5, colour, legend text; returns ax."""
    from ringlmp.analysis.energy import KineticEnergy
    from ringlmp.io.h5md import Trajectory
    for row in rows:
        trajectory = Trajectory(trajectory_paths[row["id"]])
        energy = KineticEnergy(trajectory).run().results
        orbits = np.asarray(energy.time) * trajectory.omega_orbit / (2 * np.pi)
        ax.plot(orbits, energy.total, color=colors[row["id"]], label=labels[row["id"]], gid=row["id"])
    ax.set(xlabel="time [orbits]", ylabel="kinetic energy per mass [J kg$^{-1}$]", yscale="log")
    return ax


def kinetic_energy_figure(rows, columns, trajectory_paths, path, colors=None, labels=None) -> Path:
    """draw_kinetic_energy of energy_curves_shown on a new figure, its legend below, written to `path`; colors
    default to run_colors, labels to run_label of the rows."""
    shown = energy_curves_shown(rows, columns)
    figure = Figure(figsize=(6, 4), layout="constrained")
    ax = draw_kinetic_energy(figure.subplots(), shown, trajectory_paths, colors or run_colors(r["id"] for r in rows),
                             labels or {r["id"]: run_label(r) for r in rows})
    ax.set_title("Fig. 8: kinetic energy" + ("" if len(shown) == len(rows) else
                                            " (lowest and highest cohesion of each group)"))
    legend_below(figure, ax)
    return save(figure, path)


def draw_speeds(ax, rows, trajectory_paths: dict, colors: dict, labels: dict):
    """Fig. 10 on `ax`: the distribution of peculiar speeds |v - v_shear| [m s-1] of each row's run at the common
    time (report_times: the latest all reached, each run's nearest frame), in its colour, with the paper's
    observation that no particle of a low-cohesion run is faster than 0.5 cm s^-1; returns ax."""
    from ringlmp.analysis.dispersion import PAPER_FAST_SPEED
    from ringlmp.campaign.report_times import common_time, nearest_frame
    from ringlmp.io.h5md import Trajectory
    from ringlmp.physics.hill import peculiar_speed
    trajectories = [Trajectory(trajectory_paths[row["id"]]) for row in rows]
    time = common_time(trajectories)
    bins = np.logspace(-5, -1, 81)  # m s^-1
    for row, trajectory in zip(rows, trajectories):
        frame = trajectory[nearest_frame(trajectory, time)]
        speed = peculiar_speed(frame.positions_hill, frame.velocities_hill, trajectory.omega_orbit)
        ax.hist(speed, bins=bins, histtype="step", weights=np.full(len(speed), 1.0 / len(speed)),
                color=colors[row["id"]], label=labels[row["id"]], gid=row["id"])
    ax.axvline(PAPER_FAST_SPEED, color="grey", linestyle="--", linewidth=1,
               label="paper: no particle faster at low cohesion")
    ax.set(xscale="log", xlabel="peculiar speed |v - v_shear| [m s$^{-1}$]",
           ylabel="fraction of particles per bin\n(20 bins per decade)",
           title=f"Fig. 10: particle speeds, every run at t = {time:.3g} orbits")
    return ax


def speed_figure(rows, columns, trajectory_paths, path, colors=None, labels=None) -> Path:
    """draw_speeds of the rows' runs on a new figure, its legend below, written to `path`; colors default to
    run_colors, labels to run_label of the rows (columns: the group columns, for the runs' order)."""
    figure = Figure(figsize=(6, 4), layout="constrained")
    ax = draw_speeds(figure.subplots(), in_group_order(rows, columns), trajectory_paths,
                     colors or run_colors(r["id"] for r in rows), labels or {r["id"]: run_label(r) for r in rows})
    legend_below(figure, ax)
    return save(figure, path)
