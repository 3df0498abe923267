"""The snapshot grids (the paper's Figs. 3-4) from small synthetic trajectories written by ringlmp's own writer:
one time, one colour scale and one z-range for the whole grid, labels on the outer edges, red frames exactly around
the runs stopped before the campaign's length."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.figure import Figure

from ring_synthetic import OMEGA, box_edges
from ringlmp.campaign.report_snapshots import (draw_snapshot_grid, grid_cells, grid_layout, height_norm,
                                               snapshot_grids)
from ringlmp.campaign.report_times import common_time

ORBIT = 2 * math.pi / OMEGA  # s
COHESIONS = (0.1, 1.0, 5.0)  # Pa, across
TAUS = (0.8, 1.4)  # down
SHORT = (5.0, 1.4)  # (c, tau) of the run stopped early: its frames end at 0.2 orbits, the others' at 0.4


def _run(write_trajectory, name, n_frames, thickness, seed):
    """A 40 m x 40 m layer of 150 particles of thickness [m], one frame per 0.1 orbit."""
    rng = np.random.default_rng(seed)
    frames = (rng.random((n_frames, 150, 3)) - 0.5) * [40.0, 40.0, 2 * thickness]
    return write_trajectory(frames, 0.5, box_edges(40.0, 40.0, 3.0), times=np.arange(n_frames) * 0.1 * ORBIT,
                            name=name)


@pytest.fixture
def campaign_rows(write_trajectory):
    """(rows, trajectory paths) of six runs: cohesion across, tau_dyn down, each layer thicker with cohesion, and
    the SHORT run killed at 0.2 of 0.4 orbits."""
    rows, paths = [], {}
    for index, (c, tau) in enumerate((c, tau) for tau in TAUS for c in COHESIONS):
        run_id = f"run{index:02d}" + "0" * 7
        short = (c, tau) == SHORT
        paths[run_id] = _run(write_trajectory, f"{run_id}.h5", 3 if short else 5, 1.0 + c, index)
        rows.append({"id": run_id, "state": "killed" if short else "done", "orbits_done": 0.2 if short else 0.4,
                     "orbits_asked": 0.4, "cohesion.strength": c, "cohesion_paper_equivalent_pa": c,
                     "patch.tau_dyn": tau, "particles.density": 900.0, "contact.restitution_n": 0.8})
    return rows, paths


@pytest.fixture
def grid(campaign_rows):
    rows, paths = campaign_rows
    time, cells = grid_cells(rows, paths)
    figure = Figure(figsize=grid_layout(cells).size())
    draw_snapshot_grid(figure, cells, time, title="a test grid")
    return figure, time, cells


def test_every_cell_is_drawn_at_the_latest_time_the_finished_runs_reached(campaign_rows, grid):
    """The killed run (0.2 of 0.4 orbits) does not pull the grid back: the others are drawn at 0.4, it at its end."""
    from ringlmp.io.h5md import Trajectory
    rows, paths = campaign_rows
    _, time, cells = grid
    finished = [paths[row["id"]] for row in rows if row["state"] == "done"]
    assert time == pytest.approx(0.4) == pytest.approx(common_time([Trajectory(path) for path in finished]))
    for cell in cells:
        expected = 0.2 if cell.row["state"] == "killed" else time
        assert cell.time_orbits == pytest.approx(expected)
        assert cell.frame.time * OMEGA / (2 * math.pi) == pytest.approx(expected)


def test_the_grid_shares_one_colour_scale_and_one_z_range(grid):
    _, _, cells = grid
    panels = [ax for c in cells for ax in (c.overhead, c.edge_on)]
    norms = {id(ax.collections[0].norm) for ax in panels}
    limits = {(ax.collections[0].norm.vmin, ax.collections[0].norm.vmax) for ax in panels}
    assert len(norms) == 1 and len(limits) == 1
    expected = height_norm(cells)
    assert limits == {(expected.vmin, expected.vmax)}
    heights = np.concatenate([np.abs(c.frame.positions_hill[:, 2]) for c in cells])
    assert expected.vmax == pytest.approx(np.percentile(heights, 99.0))
    z_ranges = {c.edge_on.get_ylim() for c in cells}
    top = max(float(np.abs(c.frame.positions_hill[:, 2]).max()) for c in cells) + 0.5
    assert z_ranges == {(-top, top)}  # the thickest layer's top, the same strip for every run
    assert {c.overhead.get_xlim() for c in cells} == {c.edge_on.get_xlim() for c in cells} == {(-20.0, 20.0)}


def test_each_strip_is_beneath_its_overhead_view_at_the_same_scale(grid):
    figure, _, cells = grid
    for cell in cells:
        top, strip = cell.overhead.get_position(), cell.edge_on.get_position()
        width, height = figure.get_size_inches()
        metres_per_inch = 40.0 / (top.width * width)
        assert strip.width * width * metres_per_inch == pytest.approx(40.0)
        assert strip.height * height * metres_per_inch == pytest.approx(np.diff(cell.edge_on.get_ylim())[0])
        assert top.height * height * metres_per_inch == pytest.approx(40.0)  # square: 40 m x 40 m
        assert strip.x0 == pytest.approx(top.x0) and strip.y1 < top.y0


def test_the_red_frame_marks_exactly_the_runs_stopped_early(grid):
    figure, _, cells = grid
    framed = {c.row["id"] for c in cells if c.red_frame is not None}
    assert framed == {c.row["id"] for c in cells if (c.row["cohesion.strength"], c.row["patch.tau_dyn"]) == SHORT}
    red = [artist for artist in figure.artists if getattr(artist, "get_edgecolor", None)
           and tuple(artist.get_edgecolor()) == (1.0, 0.0, 0.0, 1.0)]
    assert len(red) == 1
    (cell,) = [c for c in cells if c.red_frame is not None]
    frame = red[0].get_window_extent()
    for ax in (cell.overhead, cell.edge_on):  # the frame goes round both panels of the cell
        panel = ax.get_window_extent()
        assert frame.x0 < panel.x0 and frame.x1 > panel.x1 and frame.y0 < panel.y0 and frame.y1 > panel.y1


def test_labels_are_on_the_outer_edges_and_the_parameters_title_rows_and_columns(grid):
    figure, _, cells = grid
    for cell in cells:
        leftmost = cell.row["cohesion.strength"] == COHESIONS[0]
        lowest = cell.row["patch.tau_dyn"] == TAUS[-1]
        assert bool(cell.overhead.get_ylabel()) == bool(cell.edge_on.get_ylabel()) == leftmost
        assert bool(cell.edge_on.get_xlabel()) == lowest and not cell.overhead.get_xlabel()
        assert cell.edge_on.yaxis.get_major_ticks()[0].label1.get_visible() == leftmost
        assert cell.edge_on.xaxis.get_major_ticks()[0].label1.get_visible() == lowest
        assert not cell.overhead.xaxis.get_major_ticks()[0].label1.get_visible()
        assert not cell.overhead.get_title()
    texts = [text.get_text() for text in figure.texts]
    for c in COHESIONS:
        assert texts.count(f"c = {c:.3g} Pa") == 1  # one title per column
    for tau in TAUS:
        assert texts.count(f"τ_dyn = {tau:g}") == 1  # one per row
    assert any("every run at t = 0.4 orbits" in text for text in texts)
    assert any("red frame: run stopped before the campaign's asked length" in text for text in texts)


def test_the_grid_draws_into_a_given_figure_without_making_one(campaign_rows, no_new_figures):
    rows, paths = campaign_rows
    time, cells = grid_cells(rows, paths)
    figure = Figure(figsize=(5.0, 5.0))
    no_new_figures()
    assert draw_snapshot_grid(figure, cells, time) is figure
    for ax in figure.axes:  # every panel fits the given figure
        box = ax.get_position()
        assert 0.0 <= box.x0 < box.x1 <= 1.0 and 0.0 <= box.y0 < box.y1 <= 1.0


def test_snapshot_grids_writes_one_grid_per_density_and_restitution(campaign_rows, tmp_path, figure_has_content):
    rows, paths = campaign_rows
    rows = rows + [dict(rows[0], id="other0000000", **{"contact.restitution_n": 0.55})]
    paths = dict(paths, other0000000=paths[rows[0]["id"]])
    written = snapshot_grids(rows, ("patch.tau_dyn", "particles.density", "contact.restitution_n"), paths, tmp_path)
    assert [path.name for path in written] == ["snapshots_rho900_eps0.55.png", "snapshots_rho900_eps0.8.png"]
    for path in written:
        figure_has_content(path)


def test_a_long_heading_over_one_column_stays_above_the_column_titles_and_the_cells(campaign_rows):
    """A one-column grid wraps its heading into many lines: the top margin grows with them, so the heading, the
    column title and the overhead view stack without overlapping (they did, in a grid of one kept run)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    rows, paths = campaign_rows
    time, cells = grid_cells(rows[:1], paths)
    title = ", ".join(f"parameter_{k}=value_{k}" for k in range(12))
    figure = Figure(figsize=grid_layout(cells, heading=[title, "a time"]).size())
    draw_snapshot_grid(figure, cells, time, title=title)
    renderer = FigureCanvasAgg(figure).get_renderer()
    texts = sorted(figure.texts, key=lambda t: -t.get_window_extent(renderer).y1)
    heading, column = texts[0], next(t for t in texts if t.get_text().startswith("c = "))
    assert heading.get_text().count("\n") >= 3  # wrapped to many lines
    overhead_top = cells[0].overhead.get_window_extent(renderer).y1
    assert heading.get_window_extent(renderer).y0 > column.get_window_extent(renderer).y1
    assert column.get_window_extent(renderer).y0 > overhead_top
    assert heading.get_window_extent(renderer).y1 <= figure.bbox.height  # inside the figure


def _note_of(cell) -> str:
    return "\n".join(text.get_text() for text in cell.overhead.texts)


def test_a_short_run_s_note_says_whether_it_stopped_or_still_runs_and_where_its_drawn_frame_is(campaign_rows):
    """A live run's status can lag its newest frame (the report reads the status, then the frames): the note gives
    the frame's time when it is later, and says "running" for a run still going."""
    rows, paths = campaign_rows
    for state, status_orbits, expected in (("killed", 0.2, "stopped at 0.2 of 0.4 orb."),
                                           ("running", 0.1, "running, at 0.2 of 0.4 orb.")):
        changed = [{**row, "state": state, "orbits_done": status_orbits}
                   if (row["cohesion.strength"], row["patch.tau_dyn"]) == SHORT else row for row in rows]
        time, cells = grid_cells(changed, paths)
        draw_snapshot_grid(Figure(figsize=grid_layout(cells).size()), cells, time)
        (cell,) = [c for c in cells if c.red_frame is not None]
        assert cell.time_orbits == pytest.approx(0.2) and expected in _note_of(cell), _note_of(cell)
