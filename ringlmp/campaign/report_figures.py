"""The figures of `ringlmp sweep report` from summary.csv rows: Figs. 5, 6 against cohesion, the snapshot grid
(Figs. 3-4), Fig. 8 (kinetic energy), Fig. 10 (speeds), and trends against a further swept number (softening).

Rows are split into figure lines and grid rows by group_columns: tau_dyn, rho, eps and every other swept key that
splits them (softening, seed, patch size); seeds are pooled in trend figures.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.image import imread
from matplotlib.ticker import NullFormatter

PAPER_TRANSITION_PA = 2.0  # Lu et al. 2018: wakes give way to structureless clumps near 2 Pa (tau_dyn 1.4, eps 0.8)
MAX_ENERGY_CURVES = 6  # Fig. 8 draws every run of a group up to this many, else the lowest and highest cohesion
GROUP_KEYS = ("particles.density", "contact.restitution_n")  # one figure line / snapshot grid per combination
ERROR_COLUMNS = {"clump_semi_major_axis_m": "clump_semi_major_axis_err_m",  # summary.csv column -> its error's
                 "clump_max_number_density_m2": "clump_max_number_density_err_m2", "tau_phys": "tau_phys_err",
                 "largest_aggregate_share": "largest_aggregate_share_err"}


def save(figure: Figure, path: Path) -> Path:
    FigureCanvasAgg(figure)
    figure.savefig(path, dpi=110)
    return path


def _key(row, columns) -> tuple:
    """The row's values of columns, hashable (a swept list such as patch.size_lambda becomes a tuple)."""
    return tuple(tuple(v) if isinstance(v, list) else v for v in (row.get(c) for c in columns))


def label_text(name: str, value) -> str:
    """`name=value` for legends and titles: the key's last part, numbers in %g; a list of numbers joined by x
    (patch.size_lambda = 2x2), of names by + (contact.pkdgrav_parts = sliding+rolling_limit, none if empty)."""
    short = {"cohesion.strength": "c"}.get(name, name.split(".")[-1])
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
        if len({_key(r, columns + (key,)) for r in rows}) > len({_key(r, columns) for r in rows}):
            columns += (key,)
    return columns


def _groups(rows, columns):
    groups: dict[tuple, list[dict]] = {}
    for row in rows:
        groups.setdefault(_key(row, columns), []).append(row)
    return {key: sorted(value, key=lambda r: r["cohesion_paper_equivalent_pa"]) for key, value in sorted(groups.items())}


def _label(key, columns):
    extra = "".join(f", {label_text(name, value)}" for name, value in zip(columns[3:], key[3:]))
    return f"tau={key[0]:g}, rho={key[1]:g}, eps={key[2]:g}{extra}"


def versus_cohesion(rows, columns, panels, path, title, tau_plateau=False):
    """Columns against the paper-equivalent cohesion, one line per (tau, rho, eps) group, with what the paper's
    text gives: the transition near 2 Pa, and (tau_plateau) tau_phys levelling off near tau_dyn above it."""
    figure = Figure(figsize=(6, 3.2 * len(panels)), layout="constrained")
    axes = figure.subplots(len(panels), 1, squeeze=False, sharex=True)[:, 0]
    for ax, (column, label) in zip(axes, panels):
        for key, group in _groups(rows, columns).items():
            x = [r["cohesion_paper_equivalent_pa"] for r in group]
            y = [np.nan if r.get(column) in (None, "") else float(r[column]) for r in group]
            err_column = ERROR_COLUMNS.get(column)
            err = [np.nan if r.get(err_column) in (None, "") else float(r[err_column]) for r in group]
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
        ax.xaxis.set_minor_formatter(NullFormatter())  # labels at the decades only: the minor ones overlap
    axes[-1].set_xlabel("cohesion c (paper-equivalent, same v_esc at k_n = 4.2e3 kg s$^{-2}$) [Pa]")
    axes[0].set_title(title)
    axes[0].legend(fontsize=7)
    return save(figure, path)


def snapshot_grids(rows, columns, snapshot_dirs, out_dir) -> list[Path]:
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
            extra = "".join(f", {label_text(c, r[c])}" for c in down_columns[1:])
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
        paths.append(save(figure, out_dir / f"snapshots_rho{key[0]:g}_eps{key[1]:g}.png"))
    return paths


TREND_PANELS = (("wake_amplitude", "wake_amplitude_err", "strongest wave: relative amplitude A"),
                ("kinetic_energy_total_j_kg", "kinetic_energy_total_err_j_kg", "kinetic energy per mass [J kg$^{-1}$]"),
                ("sigma_z_m_s", "sigma_z_err_m_s", "sigma_z [m s$^{-1}$]"),
                ("tau_phys", "tau_phys_err", "tau_phys"),
                ("clump_semi_major_axis_m", "clump_semi_major_axis_err_m", "clump semi-major axis [m]"))


ENSEMBLE_KEYS = ("patch.seed",)  # pooled in trend figures: realisations of one statepoint, not a trend


def _trend_groups(rows, columns, key) -> tuple[tuple[str, ...], dict[tuple, list[dict]]]:
    """The columns that name a trend line (the group columns but `key` and the seeds) and the rows per line, keyed
    by those columns' values and then the cohesion."""
    others = tuple(c for c in columns if c != key and c not in ENSEMBLE_KEYS)
    lines: dict[tuple, list[dict]] = {}
    for row in rows:
        lines.setdefault(_key(row, others) + (row["cohesion.strength"],), []).append(row)
    return others, dict(sorted(lines.items()))


def trend_means(line: list[dict], key: str, column: str) -> tuple[np.ndarray, np.ndarray]:
    """The distinct values of `key` in one trend line and the mean of `column` over the runs (seeds) at each."""
    x = np.array([r[key] for r in line], dtype=float)
    y = np.array([np.nan if r.get(column) is None else r[column] for r in line], dtype=float)
    at = np.unique(x)
    return at, np.array([np.nanmean(y[x == xi]) if np.isfinite(y[x == xi]).any() else np.nan for xi in at])


def trend_figure(rows, columns, key, path) -> Path:
    """The results against a swept numeric key other than cohesion (e.g. contact.softening): one line per
    cohesion and group through the mean over seeds (trend_means); each run a point with its error bar (the
    standard deviation over its averaged frames), so the seed-to-seed spread shows beside it."""
    others, lines = _trend_groups(rows, columns, key)
    figure = Figure(figsize=(6, 2.6 * len(TREND_PANELS)), layout="constrained")
    axes = figure.subplots(len(TREND_PANELS), 1, squeeze=False)[:, 0]
    for ax, (column, err_column, label) in zip(axes, TREND_PANELS):
        for index, (line_key, line) in enumerate(lines.items()):
            color = f"C{index % 10}"
            y = [np.nan if r.get(column) is None else r[column] for r in line]
            err = [np.nan if r.get(err_column) is None else r[err_column] for r in line]
            ax.errorbar([r[key] for r in line], y, yerr=err, fmt="o", color=color, capsize=3, alpha=0.8)
            ax.plot(*trend_means(line, key, column), "-", color=color,
                    label=f"c={line_key[-1]:.3g} Pa, " + _label(line_key[:-1], others))
        ax.set(ylabel=label, xscale="log")
    axes[-1].set_xlabel(key + " (points: runs; lines: mean over seeds)")
    axes[0].set_title(f"results against {key}")
    axes[0].legend(fontsize=6)
    return save(figure, path)


def kinetic_energy_figure(rows, columns, runs_by_id, path) -> Path:
    from ringlmp.analysis.energy import KineticEnergy
    from ringlmp.io.h5md import Trajectory
    figure = Figure(figsize=(6, 4), layout="constrained")
    ax = figure.subplots()
    groups = _groups(rows, columns)
    for key, group in groups.items():
        shown = group if len(group) <= MAX_ENERGY_CURVES else (group[0], group[-1])
        for r in shown:
            trajectory = Trajectory(runs_by_id[r["id"]].directory / "trajectory.h5")
            energy = KineticEnergy(trajectory).run().results
            orbits = np.asarray(energy.time) * trajectory.omega_orbit / (2 * np.pi)
            ax.plot(orbits, energy.total, label=f"{_label(key, columns)}, c={r['cohesion.strength']:.3g} Pa")
    ax.set(xlabel="time [orbits]", ylabel="kinetic energy per mass [J kg$^{-1}$]", yscale="log",
           title="kinetic energy" + ("" if all(len(g) <= MAX_ENERGY_CURVES for g in groups.values())
                                     else ", lowest and highest cohesion"))
    ax.legend(fontsize=7)
    return save(figure, path)


def speed_figure(rows, columns, runs_by_id, path) -> Path:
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
    return save(figure, path)
