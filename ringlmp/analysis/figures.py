"""The analysis figures in the paper's styles. Each draw_* function draws on a given matplotlib Axes and returns it;
each plot_* function (what `ringlmp analyze` calls) draws on a new figure and writes it as a PNG with the Agg canvas
(no global matplotlib backend state).

Axes: Hill frame, x radial (horizontal), y orbital (vertical in top-down views), z up; lengths in m.
"""
from __future__ import annotations

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .snapshot import plot_snapshot, plot_trajectory_frame  # noqa: F401 - the snapshot figure lives in .snapshot
from .tremaine import max_structure_size


def new_axes(figsize=(6, 4)):
    """One Axes on a new constrained-layout figure of figsize inches."""
    return Figure(figsize=figsize, layout="constrained").subplots()


def save(figure, path, dpi=120):
    """Write `figure` to `path` (PNG) through the Agg canvas; returns the path."""
    FigureCanvasAgg(figure)
    figure.savefig(path, dpi=dpi)
    return path


def draw_kinetic_energy(ax, times, total, translational, rotational, omega_orbit, equilibrium_time=None):
    """Kinetic energy per unit mass [J kg-1] vs time in orbits on `ax` (Fig. 8), with the detected equilibrium
    start [s]; times [s], omega_orbit [s-1]; returns ax."""
    orbits = np.asarray(times) * omega_orbit / (2 * np.pi)
    ax.plot(orbits, total, label="total")
    ax.plot(orbits, translational, "--", label="translational (peculiar)")
    ax.plot(orbits, rotational, ":", label="rotational")
    if equilibrium_time is not None:
        ax.axvline(equilibrium_time * omega_orbit / (2 * np.pi), color="k", lw=0.8, label="equilibrium start")
    ax.set(xlabel="time [orbits]", ylabel="kinetic energy per mass [J kg$^{-1}$]", yscale="log")
    ax.legend()
    return ax


def plot_kinetic_energy(times, total, translational, rotational, omega_orbit, path, equilibrium_time=None):
    """draw_kinetic_energy written to `path`."""
    save(draw_kinetic_energy(new_axes(), times, total, translational, rotational, omega_orbit,
                             equilibrium_time).figure, path)


def draw_viscosity(ax, times, parts, omega_orbit):
    """Viscosity parts {name: (F,) m2 s-1} and their sum vs time in orbits on `ax` (NaN frames left out); times [s],
    omega_orbit [s-1]; returns ax."""
    orbits = np.asarray(times) * omega_orbit / (2 * np.pi)
    total = sum(parts.values())
    for (name, values), style in zip([*parts.items(), ("total", total)], ["-", "--", ":", "-k"]):
        finite = np.isfinite(values)
        ax.plot(orbits[finite], np.asarray(values)[finite], style, label=name)
    ax.axhline(0.0, color="0.6", lw=0.6)
    ax.set(xlabel="time [orbits]", ylabel=r"$\nu$ [m$^2$ s$^{-1}$]")
    ax.legend()
    return ax


def plot_viscosity(times, parts, omega_orbit, path):
    """draw_viscosity written to `path`."""
    save(draw_viscosity(new_axes(), times, parts, omega_orbit).figure, path)


_GRID_LABELS = {"area": "projected filling per cell (tau_dyn)", "number": "particles per m$^2$",
                "mass": "surface density [kg m$^{-2}$]"}


def draw_clump(ax, grid, clump):
    """Projected filling (or count, mass) per cell on `ax` with contours, branches and the clump outline (Fig. 1
    style), and its colour bar beside ax; returns ax.

    grid: :class:`~ringlmp.analysis.clumps.ProjectedGrid`; clump: a ``find_clump`` result.
    """
    h_x, h_y = grid.cell_size
    extent = [grid.origin_hill[0], grid.origin_hill[0] + grid.density.shape[0] * h_x,
              grid.origin_hill[1], grid.origin_hill[1] + grid.density.shape[1] * h_y]
    image = ax.imshow(grid.density.T, origin="lower", extent=extent, cmap="Greys", aspect="equal")
    ax.contour(grid.density.T, levels=6, origin="lower", extent=extent, colors="tab:blue", linewidths=0.5)
    centre, outline = clump["centre_hill"], clump["outline_hill"]
    for end in outline:
        ax.plot([centre[0], end[0]], [centre[1], end[1]], "-o", color="tab:green", ms=2, lw=0.7)
    closed = np.vstack([outline, outline[:1]])
    ax.plot(closed[:, 0], closed[:, 1], "k-", lw=1.5)
    reach = 1.5 * np.max(clump["branch_lengths"]) + 2 * max(h_x, h_y)
    ax.set(xlim=(centre[0] - reach, centre[0] + reach), ylim=(centre[1] - reach, centre[1] + reach),
           xlabel="x (radial) [m]", ylabel="y (orbital) [m]",
           title=f"a = {clump['semi_major_axis']:.3g} m, b = {clump['semi_minor_axis']:.3g} m")
    ax.figure.colorbar(image, ax=ax, label=_GRID_LABELS[grid.weighting], shrink=0.7)
    return ax


def plot_clump(grid, clump, path):
    """draw_clump written to `path`."""
    save(draw_clump(new_axes((6, 6)), grid, clump).figure, path)


def draw_tremaine(ax, bulk_densities=(300.0, 500.0, 1000.0), orbital_radius=1.0e8, explored_cohesion=(5e-2, 7.0)):
    """Maximum structure size vs cohesion (Fig. 13) on `ax`; densities [kg m-3], radius [m], explored range [Pa];
    returns ax."""
    cohesion = np.logspace(-3, 3, 121)
    for rho in bulk_densities:
        ax.loglog(cohesion, max_structure_size(cohesion, rho, orbital_radius), label=f"rho = {rho:g} kg m$^{{-3}}$")
    for c in explored_cohesion:
        ax.axvline(c, color="k", ls="--", lw=0.8)
    ax.set(xlabel="interparticle cohesion c [Pa]", ylabel="maximum structure size $\\Delta r$ [m]",
           title=f"Tremaine limit at r = {orbital_radius:.3g} m")
    ax.legend()
    return ax


def plot_tremaine(path, bulk_densities=(300.0, 500.0, 1000.0), orbital_radius=1.0e8, explored_cohesion=(5e-2, 7.0)):
    """draw_tremaine written to `path`."""
    save(draw_tremaine(new_axes((6, 4.5)), bulk_densities, orbital_radius, explored_cohesion).figure, path)
