"""The snapshot grids of `sweep report` (the paper's Figs. 3-4), one per (rho, eps): cohesion across, tau_dyn and
any further group column (softening, seed) down.

Each cell is one run: a square overhead view (x radial across, y orbital up; Hill frame, m) with its edge-on strip
(x across, z up) beneath at the same scale. The whole grid shares one time -- the latest every run of the grid that
reached the campaign's asked length reached, each run drawn at its frame nearest to it --, one colour scale (the
particles' height z) and one z-range. Axis labels are on the outer edges only, the varied parameters title the rows
and columns, and a red frame marks a run stopped before the campaign's asked length (the paper's red boxes:
stopped early, drawn at its last frame if that comes before the grid's time; one run killed early must not pull
the whole grid back to its end).
"""

from __future__ import annotations

import math
import textwrap
from dataclasses import dataclass, replace
from pathlib import Path

import numpy as np
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure
from matplotlib.patches import Rectangle

from ringlmp.campaign.report_figures import GROUP_KEYS, label_text, row_key, save, stopped_early
from ringlmp.campaign.report_times import common_time, nearest_frame, orbits_of

ACROSS = "cohesion_paper_equivalent_pa"  # the grid's columns
COLORMAP = "viridis"  # particle height; every colour stays visible on the white background
COLOR_PERCENTILE = 99.0  # the colour scale spans +-this percentile of |z| over all cells (outliers saturate)
CELL_WIDTH = (1.4, 2.4)  # inches: a cell's width, between these, filling ~7 inches (a page's width)
PAGE_WIDTH = 7.0  # inches
GAP_COLUMN, GAP_ROW, GAP_STRIP = 0.1, 0.16, 0.03  # inches between cells, rows, an overhead view and its strip
MARGIN_RIGHT, MARGIN_TOP, MARGIN_BOTTOM = 0.85, 0.72, 0.72  # inches: colour bar, titles, ticks and caption
HEADING_TOP, HEADING_LINE, COLUMN_TITLES = 0.08, 0.155, 0.3  # inches: above the heading, per 9 pt line, below it
MARGIN_LEFT_AXIS = 0.55  # inches: the left column's tick labels and axis labels
TITLE_CHARACTER = 0.058  # inches per character of a row title at 7 pt
TITLE_LINE = 28  # characters: a row title's longer lines are broken after their "+"
RED_FRAME_PAD = 0.035  # inches between a cell's panels and its red frame
PAPER_EQUIVALENT_SLACK = 0.01  # a run's paper-equivalent cohesion this close to its c is its c (k_n "auto")
SYMBOLS = {"patch.tau_dyn": "τ_dyn", "contact.softening": "softening"}  # names in titles (else label_text's)


@dataclass
class Cell:
    """One run of a grid: its summary row, the frame drawn, that frame's time [orbits] and the particle radii [m];
    once drawn, its overhead and edge-on Axes and its red frame (None unless it stopped early)."""

    row: dict
    frame: object  # ringlmp.io.h5md.Frame
    time_orbits: float
    radius: np.ndarray
    overhead: object = None
    edge_on: object = None
    red_frame: Rectangle | None = None


def grid_cells(rows: list[dict], trajectory_paths: dict) -> tuple[float, list[Cell]]:
    """The common time [orbits] of the rows' runs that were not stopped early (report_times.common_time; of all of
    them if every one was) and a Cell per row at its run's frame nearest to it (a run stopped early: its last frame
    if it ended before); trajectory_paths: run id -> trajectory.h5."""
    from ringlmp.io.h5md import Trajectory
    trajectories = [Trajectory(trajectory_paths[row["id"]]) for row in rows]
    finished = [t for row, t in zip(rows, trajectories) if not stopped_early(row)]
    time = common_time(finished or trajectories)
    cells = []
    for row, trajectory in zip(rows, trajectories):
        nearest = nearest_frame(trajectory, time)
        cells.append(Cell(row, trajectory[nearest], float(orbits_of(trajectory)[nearest]), trajectory.radius))
    return time, cells


@dataclass(frozen=True)
class GridLayout:
    """Where a grid's panels go, in inches from the figure's lower left: n_rows x n_cols cells of cell_width, each
    overhead view of half-sides (half_x, half_y) [m] above its strip of z in +-z_extent [m], at one scale."""

    n_rows: int
    n_cols: int
    half_x: float
    half_y: float
    z_extent: float
    margin_left: float
    cell_width: float
    margin_top: float = MARGIN_TOP  # inches above the first row: the heading's lines and the column titles
    figure_size: tuple[float, float] | None = None  # inches, of a given figure the layout was fitted to

    @property
    def overhead_height(self) -> float:
        return self.cell_width * self.half_y / self.half_x

    @property
    def strip_height(self) -> float:
        return self.cell_width * self.z_extent / self.half_x

    @property
    def row_height(self) -> float:
        return self.overhead_height + GAP_STRIP + self.strip_height

    def size(self) -> tuple[float, float]:
        """(width, height) of the figure [inches]: the one fitted to, else what the cells need."""
        if self.figure_size is not None:
            return self.figure_size
        return (self.margin_left + self.n_cols * self.cell_width + (self.n_cols - 1) * GAP_COLUMN + MARGIN_RIGHT,
                self.margin_top + self.n_rows * self.row_height + (self.n_rows - 1) * GAP_ROW + MARGIN_BOTTOM)

    def fitted(self, size) -> "GridLayout":
        """This layout with the largest cell width that fits a figure of size (width, height) [inches]."""
        width = (size[0] - self.margin_left - MARGIN_RIGHT - (self.n_cols - 1) * GAP_COLUMN) / self.n_cols
        per_width = (self.half_y + self.z_extent) / self.half_x  # a row's height per inch of cell width
        height = (size[1] - self.margin_top - MARGIN_BOTTOM - (self.n_rows - 1) * GAP_ROW - self.n_rows * GAP_STRIP) \
            / (self.n_rows * per_width)
        return GridLayout(self.n_rows, self.n_cols, self.half_x, self.half_y, self.z_extent, self.margin_left,
                          max(min(width, height), 0.1), self.margin_top, tuple(size))

    def overhead(self, row: int, column: int) -> tuple[float, float, float, float]:
        """(left, bottom, width, height) [inches] of a cell's overhead view (row 0 at the top)."""
        left = self.margin_left + column * (self.cell_width + GAP_COLUMN)
        top = self.size()[1] - self.margin_top - row * (self.row_height + GAP_ROW)
        return left, top - self.overhead_height, self.cell_width, self.overhead_height

    def strip(self, row: int, column: int) -> tuple[float, float, float, float]:
        """(left, bottom, width, height) [inches] of a cell's edge-on strip."""
        left, bottom, width, _ = self.overhead(row, column)
        return left, bottom - GAP_STRIP - self.strip_height, width, self.strip_height


def _varying(cells: list[Cell], keys) -> tuple[str, ...]:
    return tuple(key for key in keys if len({row_key(c.row, (key,)) for c in cells}) > 1)


def _value_text(key: str, value) -> str:
    return f"{SYMBOLS[key]} = {value:g}" if key in SYMBOLS else label_text(key, value)


def _wrapped(text: str) -> list[str]:
    """text in lines of at most TITLE_LINE characters, broken after a "+" (a list of names), else kept whole."""
    lines = [""]
    for part in text.replace("+", "+\n").splitlines():
        if lines[-1] and len(lines[-1]) + len(part) > TITLE_LINE:
            lines.append("  ")
        lines[-1] += part
    return lines


def _row_title(row: dict, keys) -> str:
    return "\n".join(line for key in keys for line in _wrapped(_value_text(key, row[key])))


def grid_layout(cells: list[Cell], down=("patch.tau_dyn",), size=None, heading: list[str] = ()) -> GridLayout:
    """The layout of a grid of cells (columns: ACROSS values, rows: values of the `down` columns): the largest
    patch of the cells, the highest particle top as z-range, the row titles' width, room above for the heading's
    paragraphs (as wrapped to the figure's width); the cell width fills PAGE_WIDTH within CELL_WIDTH, or fits size
    (width, height) [inches] if given."""
    half_x = max(0.5 * c.frame.lattice.length_radial for c in cells)
    half_y = max(0.5 * c.frame.lattice.length_azimuthal for c in cells)
    z_extent = max(float(np.abs(c.frame.positions_hill[:, 2]).max() + np.max(c.radius)) for c in cells)
    titled = _varying(cells, down)
    longest = max((len(line) for c in cells for line in _row_title(c.row, titled).splitlines()), default=0)
    n_cols = len({c.row[ACROSS] for c in cells})
    layout = GridLayout(len({row_key(c.row, down) for c in cells}), n_cols, half_x, half_y, z_extent,
                        MARGIN_LEFT_AXIS + TITLE_CHARACTER * longest + (0.1 if longest else 0.0),
                        float(np.clip(PAGE_WIDTH / n_cols, *CELL_WIDTH)))
    width = size[0] if size is not None else layout.size()[0]  # the top margin leaves the width as it is
    lines = len(_fill(list(heading), width, 9).splitlines()) if heading else 0
    layout = replace(layout, margin_top=max(MARGIN_TOP, HEADING_TOP + HEADING_LINE * lines + COLUMN_TITLES))
    return layout if size is None else layout.fitted(size)


def _heading(title: str, time_orbits: float) -> list[str]:
    """The grid's heading paragraphs: what its runs share, and the time they are drawn at."""
    return ([title] if title else []) + [f"every run at t = {time_orbits:.3g} orbits (red: stopped early or still "
                                         "running, at its last frame)"]


def _nice_below(value: float) -> float:
    """The largest 1, 2 or 5 times a power of ten not above value (> 0)."""
    power = 10.0 ** math.floor(math.log10(value))
    return max(step * power for step in (1, 2, 5) if step * power <= value)


def _ticks_inside(half: float) -> np.ndarray:
    """Ticks at multiples of a round step within +-0.9 half [m] (none at the edges, where neighbours' would touch)."""
    step = _nice_below(0.8 * half)
    return step * np.arange(-math.floor(0.9 * half / step), math.floor(0.9 * half / step) + 1)


def _inches_to_figure(rect, size) -> tuple[float, float, float, float]:
    return rect[0] / size[0], rect[1] / size[1], rect[2] / size[0], rect[3] / size[1]


def height_norm(cells: list[Cell]) -> Normalize:
    """The grid's one colour scale: height z from -zc to zc [m], zc the COLOR_PERCENTILE of |z| over all cells."""
    heights = np.concatenate([np.abs(c.frame.positions_hill[:, 2]) for c in cells])
    limit = max(float(np.percentile(heights, COLOR_PERCENTILE)), 1e-9)
    return Normalize(-limit, limit)


def short_run_note(row: dict, frame_orbits: float) -> str:
    """The red note of a run short of its asked length: still running, or where it stopped; at the later of its
    status's progress and the frame drawn (a live run's status can lag its newest frame) [orbits]."""
    reached = max(float(row["orbits_done"]), frame_orbits)
    where = "running, at" if row.get("state") in ("running", "queued") else "stopped at"
    return f"{where} {reached:.3g} of {row['orbits_asked']:g} orb."


def _draw_cell(figure, cell: Cell, layout: GridLayout, place: tuple[int, int], norm, time_orbits: float,
               outer: tuple[bool, bool]) -> None:
    """Draw one cell at place (row, column); outer: (leftmost in its row, lowest in its column) get the tick
    labels and axis labels."""
    from ringlmp.analysis.snapshot import draw_edge_on, draw_overhead
    size = layout.size()
    positions, edges = cell.frame.positions_hill, cell.frame.box_edges_hill
    cell.overhead = draw_overhead(figure.add_axes(_inches_to_figure(layout.overhead(*place), size)),
                                  positions, cell.radius, edges, positions[:, 2], COLORMAP, norm)
    cell.edge_on = draw_edge_on(figure.add_axes(_inches_to_figure(layout.strip(*place), size)),
                                positions, cell.radius, edges, positions[:, 2], COLORMAP, norm, layout.z_extent)
    leftmost, lowest = outer
    for ax in (cell.overhead, cell.edge_on):
        ax.set(xlim=(-layout.half_x, layout.half_x), xlabel="", ylabel="")
        ax.tick_params(labelsize=6, length=2, pad=1.5, labelleft=leftmost, labelbottom=False)
    cell.overhead.set_ylim(-layout.half_y, layout.half_y)
    for axis, half in ((cell.overhead.xaxis, layout.half_x), (cell.edge_on.xaxis, layout.half_x),
                       (cell.overhead.yaxis, layout.half_y)):
        axis.set_ticks(_ticks_inside(half))
    tick = _nice_below(0.6 * layout.z_extent)
    cell.edge_on.set_yticks([-tick, tick])
    cell.edge_on.tick_params(labelbottom=lowest)
    if leftmost:
        cell.overhead.set_ylabel("y (orbital) [m]", fontsize=7, labelpad=1)
        cell.edge_on.set_ylabel("z [m]", fontsize=7, labelpad=1)
    if lowest:
        cell.edge_on.set_xlabel("x (radial) [m]", fontsize=7, labelpad=1)
    notes = [f"t = {cell.time_orbits:.3g} orb."] if abs(cell.time_orbits - time_orbits) > 5e-3 else []
    if stopped_early(cell.row):
        notes.append(short_run_note(cell.row, cell.time_orbits))
        left, bottom, width, _ = layout.strip(*place)
        top = sum(layout.overhead(*place)[1::2])
        cell.red_frame = Rectangle(*_red_frame_corner_and_size(left, bottom, width, top, size),
                                   transform=figure.transSubfigure, fill=False, edgecolor="red", linewidth=1.8,
                                   clip_on=False)
        figure.add_artist(cell.red_frame)
    if notes:
        cell.overhead.text(0.03, 0.97, "\n".join(notes), transform=cell.overhead.transAxes, fontsize=5.5,
                           va="top", color="red" if stopped_early(cell.row) else "black",
                           bbox=dict(facecolor="white", alpha=0.8, linewidth=0, pad=1))


def _red_frame_corner_and_size(left, bottom, width, top, size):
    """((x, y), w, h) in figure fractions of the frame RED_FRAME_PAD inches around a cell's panels [inches]."""
    x, y, w, h = _inches_to_figure((left - RED_FRAME_PAD, bottom - RED_FRAME_PAD, width + 2 * RED_FRAME_PAD,
                                    top - bottom + 2 * RED_FRAME_PAD), size)
    return (x, y), w, h


def draw_snapshot_grid(figure, cells: list[Cell], time_orbits: float, down=("patch.tau_dyn",), title: str = ""):
    """Draw the cells into `figure` (a Figure sized by grid_layout(cells, down).size(), or any other Figure or
    SubFigure: the cells then fit it) at the common time [orbits]: columns by ACROSS (the paper-equivalent
    cohesion), rows by the values of the `down` columns (titled by those that vary), one height colour scale
    (height_norm) and z-range; title: what the grid's runs share. Returns the figure; each Cell gets its Axes and
    red frame."""
    heading = _heading(title, time_orbits)
    layout = grid_layout(cells, down, size=(figure.bbox.width / figure.dpi, figure.bbox.height / figure.dpi),
                         heading=heading)
    width, height = layout.size()
    across = sorted({c.row[ACROSS] for c in cells})
    downs = sorted({row_key(c.row, down) for c in cells})
    places = [(downs.index(row_key(c.row, down)), across.index(c.row[ACROSS])) for c in cells]
    norm = height_norm(cells)
    for cell, (row, column) in zip(cells, places):
        outer = (column == min(j for i, j in places if i == row), row == max(i for i, j in places if j == column))
        _draw_cell(figure, cell, layout, (row, column), norm, time_orbits, outer)
    titled = _varying(cells, down)
    for row in range(len(downs) if titled else 0):
        _, bottom, _, cell_height = layout.overhead(row, 0)
        member = next(c for c, (i, _) in zip(cells, places) if i == row)
        figure.text((layout.margin_left - MARGIN_LEFT_AXIS) / width, (bottom + 0.5 * cell_height) / height,
                    _row_title(member.row, titled), ha="right", va="center", fontsize=7)
    paper_equivalent = False
    for column, value in enumerate(across):
        own = {c.row["cohesion.strength"] for c, (_, j) in zip(cells, places) if j == column}
        if len(own) == 1 and abs(value - min(own)) <= PAPER_EQUIVALENT_SLACK * value:
            text = f"c = {min(own):.3g} Pa"  # the runs' own c: at the paper's k_n (or within the slack of it)
        else:
            text, paper_equivalent = f"c = {value:.3g} Pa*", True
        left, bottom, cell_width, cell_height = layout.overhead(0, column)
        figure.text((left + 0.5 * cell_width) / width, (bottom + cell_height + 0.06) / height, text, ha="center",
                    va="bottom", fontsize=8)
    bar_height = min(2.5, layout.n_rows * layout.row_height + (layout.n_rows - 1) * GAP_ROW)
    bar = figure.add_axes(_inches_to_figure((width - MARGIN_RIGHT + 0.15, height - layout.margin_top - bar_height,
                                             0.1, bar_height), (width, height)))
    figure.colorbar(ScalarMappable(norm, COLORMAP), cax=bar, extend="both").set_label("height z [m]", fontsize=7)
    bar.tick_params(labelsize=6)
    figure.text(0.5, 1 - HEADING_TOP / height, _fill(heading, width, 9), ha="center", va="top", fontsize=9)
    figure.text(0.5, 0.06 / height, _fill(_caption(cells, paper_equivalent), width, 6.5), ha="center",
                va="bottom", fontsize=6.5)
    return figure


def _fill(paragraphs: list[str], width: float, points: float) -> str:
    """The paragraphs as lines fitting width [inches] of text at `points` pt (about half an em per character)."""
    characters = max(20, int(width / (0.55 * points / 72)))
    return "\n".join(textwrap.fill(paragraph, characters) for paragraph in paragraphs)


def _caption(cells: list[Cell], paper_equivalent: bool) -> list[str]:
    lines = ["Overhead views (x radial, y orbital) with their edge-on strips (x, z) beneath at the same scale; "
             "colour: particle height z (one scale for the grid)."]
    notes = []
    if paper_equivalent:
        notes.append("*c paper-equivalent (the same escape speed at the paper's k_n)")
    if any(stopped_early(c.row) for c in cells):
        notes.append("red frame: run stopped before the campaign's asked length")
    return lines + (["; ".join(notes) + "."] if notes else [])


def snapshot_grids(rows: list[dict], columns, trajectory_paths: dict, out_dir: Path) -> list[Path]:
    """One grid per (rho, eps) of the rows (grid_cells, draw_snapshot_grid), cohesion across and tau_dyn and
    columns[3:] (further group columns, report_figures.group_columns) down, written as
    OUT_DIR/snapshots_rho<rho>_eps<eps>.png; trajectory_paths: run id -> trajectory.h5."""
    down = ("patch.tau_dyn",) + tuple(columns[3:])
    by_group: dict[tuple, list[dict]] = {}
    for row in rows:
        by_group.setdefault(row_key(row, GROUP_KEYS), []).append(row)
    paths = []
    for (rho, eps), group in sorted(by_group.items()):
        time, cells = grid_cells(group, trajectory_paths)
        shared = [_value_text(key, group[0][key]) for key in down if key not in _varying(cells, down)]
        title = ", ".join([f"ρ = {rho:g} kg m⁻³", f"ε = {eps:g}"] + shared)
        figure = Figure(figsize=grid_layout(cells, down, heading=_heading(title, time)).size())
        draw_snapshot_grid(figure, cells, time, down, title)
        paths.append(save(figure, out_dir / f"snapshots_rho{rho:g}_eps{eps:g}.png", dpi=200))
    return paths
