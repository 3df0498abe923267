"""Every analysis plot draws on an Axes it is given (or a figure, for multi-panel figures) and returns it, without
making a figure of its own; the plot_* wrappers write the same drawing to a PNG."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest
from matplotlib.figure import Figure

from ring_synthetic import OMEGA, box_edges, keplerian_velocities
from ringlmp.analysis import figures, snapshot
from ringlmp.analysis.clumps import find_clump
from ringlmp.analysis.overlaps import draw_overlaps
from ringlmp.analysis.sizes import draw_size_profiles
from ringlmp.physics.lattice import ShearLattice

RNG = np.random.default_rng(3)
POSITIONS = (RNG.random((300, 3)) - 0.5) * [60.0, 40.0, 3.0]
EDGES = box_edges(60.0, 40.0, 5.0)
TIMES = np.linspace(0.0, 2 * np.pi / OMEGA, 12)  # s: one orbit
SERIES = np.linspace(1.0, 2.0, 12)


def _results_sizes():
    edges = np.array([0.5, 1.0, 2.0])
    return SimpleNamespace(edges=edges, dispersion=np.full((3, 2, 3), 1e-3), height=np.full((3, 2), 2.0))


def _results_overlaps():
    return SimpleNamespace(time=TIMES, fraction_above_1pct=SERIES / 10, fraction_above_5pct=SERIES / 100,
                           max_overlap_diameters=SERIES / 50)


SINGLE_AXES = {
    "kinetic_energy": lambda ax: figures.draw_kinetic_energy(ax, TIMES, SERIES, 0.5 * SERIES, 0.1 * SERIES, OMEGA,
                                                             equilibrium_time=TIMES[4]),
    "viscosity": lambda ax: figures.draw_viscosity(ax, TIMES, {"translational": SERIES, "collisional": SERIES},
                                                   OMEGA),
    "clump": lambda ax: figures.draw_clump(
        ax, *(lambda c: (c["grid"], c))(find_clump(POSITIONS, ShearLattice.from_edges(EDGES), 4.0))),
    "tremaine": figures.draw_tremaine,
    "overhead": lambda ax: snapshot.draw_overhead(ax, POSITIONS, 0.6, EDGES, colors=POSITIONS[:, 2]),
    "edge_on": lambda ax: snapshot.draw_edge_on(ax, POSITIONS, 0.6, EDGES),
    "surface_density": lambda ax: snapshot.draw_surface_density(ax, POSITIONS, 0.6, EDGES),
}


@pytest.mark.parametrize("name", sorted(SINGLE_AXES))
def test_a_plot_given_an_axes_draws_on_it_and_returns_it(name, no_new_figures):
    ax = Figure().subplots()
    no_new_figures()
    assert SINGLE_AXES[name](ax) is ax
    assert ax.lines or ax.collections or ax.images


@pytest.mark.parametrize("draw, results", [(draw_size_profiles, _results_sizes), (draw_overlaps, _results_overlaps)])
def test_a_two_panel_plot_draws_on_the_axes_it_is_given(draw, results, no_new_figures):
    axes = Figure().subplots(2, 1)
    no_new_figures()
    assert draw(axes, results(), OMEGA) is axes
    assert all(ax.lines for ax in axes)


def test_the_snapshot_draws_into_a_given_subfigure(no_new_figures):
    figure = Figure(figsize=(11, 8))
    left, right = figure.subfigures(1, 2)
    no_new_figures()
    velocities = keplerian_velocities(POSITIONS)
    assert snapshot.draw_snapshot(right, POSITIONS, 0.6, EDGES, velocities_hill=velocities,
                                  omega_orbit=OMEGA, title="t") is right
    assert len(right.axes) == 5 and not left.axes  # overhead, density, edge-on and two colour bars


def test_overhead_and_edge_on_views_are_the_patch_at_equal_aspect_with_the_top_particles_drawn_last():
    ax_top, ax_edge = Figure().subplots(2, 1)
    snapshot.draw_overhead(ax_top, POSITIONS, 0.6, EDGES, colors=POSITIONS[:, 2])
    snapshot.draw_edge_on(ax_edge, POSITIONS, 0.6, EDGES, colors=POSITIONS[:, 2], z_extent=4.0)
    assert ax_top.get_xlim() == (-30.0, 30.0) and ax_top.get_ylim() == (-20.0, 20.0)
    assert ax_edge.get_ylim() == (-4.0, 4.0) and ax_top.get_aspect() == ax_edge.get_aspect() == 1.0
    drawn = ax_top.collections[0].get_array()
    assert np.all(np.diff(drawn) >= 0)  # seen from above: the highest particle covers those below it
    seen_from_minus_y = POSITIONS[np.argsort(-POSITIONS[:, 1])][:, [0, 2]]  # the nearest (lowest y) last
    assert np.allclose(ax_edge.collections[0].get_offsets(), seen_from_minus_y)


def test_the_plot_wrappers_write_what_the_draw_functions_draw(tmp_path, figure_has_content):
    figures.plot_kinetic_energy(TIMES, SERIES, SERIES / 2, SERIES / 10, OMEGA, tmp_path / "energy.png")
    figures.plot_tremaine(tmp_path / "tremaine.png")
    for name in ("energy.png", "tremaine.png"):
        figure_has_content(tmp_path / name)
