"""The report's line figures from small synthetic trajectories and rows: each draws on the Axes it is given, a run
has one colour in every figure, the red mark is the paper's (stopped early), and the legend stays in the figure."""

from __future__ import annotations

import math

import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_hex
from matplotlib.figure import Figure

from ring_synthetic import OMEGA, box_edges
from ringlmp.campaign import report_figures
from ringlmp.campaign.report_evolution import EVOLUTION_PANELS, RunEvolution, draw_evolution
from ringlmp.campaign.report_window import PANELS as WINDOW_PANELS
from ringlmp.campaign.report_window import draw_window

COLUMNS = ("patch.tau_dyn", "particles.density", "contact.restitution_n")
PANELS = [("tau_phys", "tau_phys")]


def _row(index, cohesion, state="done"):
    return {"id": f"{index:012d}", "state": state, "cohesion.strength": cohesion,
            "cohesion_paper_equivalent_pa": cohesion, "patch.tau_dyn": 1.4, "particles.density": 1000.0,
            "contact.restitution_n": 0.8, "contact.softening": 1.0 + index % 2, "tau_phys": 0.5 + 0.1 * index,
            "tau_phys_err": 0.05, "spans_patch": index == 0, "wake_amplitude": 0.2, "wake_amplitude_err": 0.02}


ROWS = [_row(0, 0.1), _row(1, 1.0), _row(2, 5.0, state="killed")]


@pytest.fixture
def trajectories(write_trajectory):
    """Run id -> a 4-frame trajectory of 100 particles (frames 0.1 orbit apart; the killed run's end at 0.2)."""
    rng = np.random.default_rng(1)
    paths = {}
    for row in ROWS:
        frames = 3 if row["state"] == "killed" else 4
        positions = (rng.random((frames, 100, 3)) - 0.5) * [30.0, 30.0, 2.0]
        velocities = rng.normal(0.0, 1e-3, positions.shape)
        paths[row["id"]] = write_trajectory(positions, 0.5, box_edges(30.0, 30.0), velocities=velocities,
                                            times=np.arange(frames) * 0.1 * 2 * math.pi / OMEGA,
                                            name=f"{row['id']}.h5")
    return paths


def _evolutions():
    rows = [{"orbits": t, "wake_amplitude": 0.1, "wake_pitch_deg": 20.0, "sigma_z_m_s": 1e-3,
             "kinetic_energy_j_kg": 1e-6, "fraction_faster_5mm_s": 0.0, "largest_aggregate_share": 0.1}
            for t in (0.0, 0.1)]
    return [RunEvolution(row["id"][:6], {"id": row["id"]}, rows, 2e-4) for row in ROWS]


def _window_rows():
    return [{**row, "covers_window": True, **{column: 1.0 for column, _, _ in WINDOW_PANELS}} for row in ROWS]


def _draws(trajectories, colors, labels):
    """(name, number of Axes, draw(axes)) of every report line figure's draw function."""
    return [("versus_cohesion", 1, lambda axes: report_figures.draw_versus_cohesion(axes, ROWS, COLUMNS, PANELS,
                                                                                     colors)),
            ("trend", len(report_figures.TREND_PANELS),
             lambda axes: report_figures.draw_trend(axes, ROWS, COLUMNS + ("contact.softening",),
                                                    "contact.softening", colors)),
            ("kinetic_energy", 1, lambda axes: report_figures.draw_kinetic_energy(axes[0], ROWS, trajectories,
                                                                                   colors, labels)),
            ("speeds", 1, lambda axes: report_figures.draw_speeds(axes[0], ROWS, trajectories, colors, labels)),
            ("evolution", len(EVOLUTION_PANELS), lambda axes: draw_evolution(axes, _evolutions(), colors)),
            ("window", 6, lambda axes: draw_window(axes, _window_rows(), "cohesion.strength", (), colors))]


def _colours_by_run(axes) -> dict[str, set]:
    colours: dict[str, set] = {}
    for ax in np.atleast_1d(axes):
        for artist in [*ax.lines, *ax.patches]:
            if artist.get_gid():
                colour = artist.get_color() if hasattr(artist, "get_color") else artist.get_edgecolor()
                colours.setdefault(artist.get_gid(), set()).add(to_hex(colour))
    return colours


def test_every_draw_function_draws_on_the_axes_it_is_given(trajectories, no_new_figures):
    colors = report_figures.run_colors(row["id"] for row in ROWS)
    labels = {row["id"]: report_figures.run_label(row) for row in ROWS}
    figures = {name: Figure().subplots(count, 1, squeeze=False)[:, 0] for name, count, _ in
               _draws(trajectories, colors, labels)}
    no_new_figures()
    for name, _, draw in _draws(trajectories, colors, labels):
        returned = draw(figures[name])
        assert returned is figures[name] or returned is figures[name][0], name
        assert all(ax.lines or ax.patches for ax in figures[name]), name


def test_a_run_has_one_colour_in_every_figure(trajectories):
    colors = report_figures.run_colors(row["id"] for row in ROWS)
    labels = {row["id"]: report_figures.run_label(row) for row in ROWS}
    seen: dict[str, set] = {}
    for name, count, draw in _draws(trajectories, colors, labels):
        in_figure = _colours_by_run(draw(Figure().subplots(count, 1, squeeze=False)[:, 0]))
        assert set(in_figure) == {row["id"] for row in ROWS}, name  # every run drawn, each in ...
        for run_id, colours in in_figure.items():
            seen.setdefault(run_id, set()).update(colours)
    assert seen == {row["id"]: {to_hex(colors[row["id"]])} for row in ROWS}  # ... its own colour everywhere
    assert len({to_hex(colour) for colour in colors.values()}) == len(ROWS)


def test_run_colours_are_distinct_and_the_same_for_the_same_runs():
    for count in (3, 12, 25):  # tab10, tab20, turbo
        ids = [f"{i:012d}" for i in range(count)]
        colors = report_figures.run_colors(ids)
        assert len({to_hex(c) for c in colors.values()}) == count
        assert report_figures.run_colors(iter(ids + ids[:1])) == colors  # a generator, a repeated id


def test_red_marks_the_run_stopped_early_and_a_triangle_the_spanning_clump():
    ax = report_figures.draw_versus_cohesion(Figure().subplots(1, 1, squeeze=False)[:, 0], ROWS, COLUMNS, PANELS,
                                             report_figures.run_colors(row["id"] for row in ROWS))[0]
    red = [line for line in ax.lines if line.get_markeredgecolor() == "red"]
    assert [tuple(line.get_xdata()) for line in red] == [(5.0,)]  # the killed run only
    (spans,) = [line for line in ax.lines if line.get_label().startswith("clump spans")]
    assert tuple(spans.get_xdata()) == (0.1,)


def test_speeds_are_drawn_at_the_latest_time_every_run_reached(trajectories):
    ax = report_figures.draw_speeds(Figure().subplots(), ROWS, trajectories,
                                    report_figures.run_colors(r["id"] for r in ROWS),
                                    {r["id"]: r["id"] for r in ROWS})
    assert "every run at t = 0.2 orbits" in ax.get_title()


def test_a_long_legend_stays_inside_the_figure(trajectories, tmp_path):
    rows = [dict(row, **{"contact.pkdgrav_parts": ["sliding", "tangential_damping", "rolling_limit",
                                                   "twisting_limit", "limit_springs", "history_transfer"]})
            for row in ROWS]
    labels = {row["id"]: report_figures.run_label(row, ("cohesion.strength", "contact.pkdgrav_parts",
                                                        "contact.softening")) for row in rows}
    path = report_figures.kinetic_energy_figure(rows, COLUMNS, trajectories, tmp_path / "fig8.png", labels=labels)
    assert path.is_file()
    figure = Figure(figsize=(6, 4), layout="constrained")
    report_figures.draw_kinetic_energy(figure.subplots(), rows, trajectories,
                                       report_figures.run_colors(r["id"] for r in rows), labels)
    report_figures.legend_below(figure, figure.axes)
    FigureCanvasAgg(figure).draw()
    (legend,) = figure.legends
    box, page = legend.get_window_extent(), figure.bbox
    assert page.x0 <= box.x0 and box.x1 <= page.x1 and page.y0 <= box.y0
    assert figure.axes[0].get_window_extent().y0 > box.y1  # below the axes, not over the curves


def test_a_panel_that_names_its_error_column_draws_that_column_as_the_error_bar():
    rows = [{**row, "tau_phys_sd": 0.01 * (index + 1)} for index, row in enumerate(ROWS)]
    colors = report_figures.run_colors(row["id"] for row in rows)
    for panel, half_widths in ((("tau_phys", "tau_phys", "tau_phys_sd"), [0.01, 0.02, 0.03]),
                               (("tau_phys", "tau_phys"), [0.05, 0.05, 0.05])):  # ERROR_COLUMNS' tau_phys_err
        ax = report_figures.draw_versus_cohesion(Figure().subplots(1, 1, squeeze=False)[:, 0], rows, COLUMNS,
                                                 [panel], colors)[0]
        drawn = []
        for collection in ax.collections:  # an error bar's vertical segment: (x, y - e) to (x, y + e)
            for (x0, y0), (_, y1) in collection.get_segments():
                drawn.append((x0, (y1 - y0) / 2))
        assert [x for x, _ in sorted(drawn)] == [0.1, 1.0, 5.0]
        assert [e for _, e in sorted(drawn)] == pytest.approx(half_widths)


def test_a_row_without_a_panel_s_column_is_a_gap_in_its_line():
    rows = [{"orbits": 0.1 * k, "wake_amplitude": 0.1, "wake_pitch_deg": 20.0, "sigma_z_m_s": 1e-3,
             "kinetic_energy_j_kg": 1e-6, "fraction_faster_5mm_s": 0.0, "largest_aggregate_share": 0.1,
             "tau_phys": 0.5 + 0.1 * k} for k in range(3)]
    rows[1] = {**rows[1], "largest_body_share": 0.02}  # the only row with the body diagnostic
    axes = Figure().subplots(len(EVOLUTION_PANELS), 1, squeeze=False)[:, 0]
    draw_evolution(axes, [RunEvolution("r", {"id": "r"}, rows, 2e-4)], {"r": "k"})
    drawn = {column: axes[i].lines[0].get_ydata() for i, (column, _, _) in enumerate(EVOLUTION_PANELS)}
    np.testing.assert_array_equal(drawn["largest_body_share"], [np.nan, 0.02, np.nan])
    np.testing.assert_allclose(drawn["tau_phys"], [0.5, 0.6, 0.7])
