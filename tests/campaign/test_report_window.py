"""Means over a common window of orbits against numpy sums over the planted rows, and the --window option."""

from __future__ import annotations

import csv

import numpy as np
import pytest

from ringlmp.campaign.report_evolution import COLUMNS, RunEvolution
from ringlmp.campaign.report_window import window_means, write_window
from ringlmp.cli import build_parser


def _rows(times, seed=0, structure=lambda t: "wakes" if t > 1.225 else "structureless"):
    """Rows of random single-frame values at the given times [orbits]; the shear is NaN in every third frame."""
    rng = np.random.default_rng(seed)
    rows = []
    for index, t in enumerate(times):
        row = {column: float(rng.random()) for column in COLUMNS if column not in ("orbits", "structure")}
        row.update(orbits=float(t), structure=structure(t), aggregates_count=int(rng.integers(0, 9)))
        if index % 3 == 0:
            row["largest_aggregate_shear_omega"] = float("nan")
        rows.append(row)
    return rows


def test_means_and_spreads_are_those_of_the_frames_inside_the_window():
    rows = _rows(np.arange(0, 3.001, 0.05))
    means = window_means(rows, 1.0, 2.0)
    inside = [r for r in rows if 1.0 - 1e-9 <= r["orbits"] <= 2.0 + 1e-9]
    assert means["frames"] == 21 == len(inside)
    assert (means["first_orbits"], means["last_orbits"]) == pytest.approx((1.0, 2.0))
    assert means["covers_window"]
    for column in ("kinetic_energy_j_kg", "sigma_z_m_s", "wake_amplitude", "aggregates_count"):
        values = np.array([r[column] for r in inside])
        assert means[column] == pytest.approx(values.sum() / len(values))
        spread = np.sqrt(((values - values.mean()) ** 2).sum() / (len(values) - 1))
        assert means[column + "_err"] == pytest.approx(spread)
    shear = np.array([r["largest_aggregate_shear_omega"] for r in inside])
    assert means["largest_aggregate_shear_omega"] == pytest.approx(shear[~np.isnan(shear)].mean())
    # frames after 1.225 orbits are labelled wakes: 1.25 ... 2.0, 16 of the 21
    assert means["wake_frames_share"] == pytest.approx(16 / 21)


def test_frames_drifting_a_time_step_past_the_windows_ends_belong_to_it():
    """A run's frames come 4e-5 orbit after each 0.1 orbit (its time step's rounding), the last at 3.00004: the
    window 1.5-3 holds 1.50004 ... 3.00004 and is covered; 1.45-2.95 is covered, its last frame 2.90004 a frame
    spacing from its end."""
    rows = _rows(np.arange(0, 3.001, 0.1) + 4e-5)
    means = window_means(rows, 1.5, 3.0)
    assert means["frames"] == 16 and means["last_orbits"] == pytest.approx(3.00004) and means["covers_window"]
    assert window_means(rows, 1.45, 2.95)["covers_window"]
    assert not window_means(rows, 1.45, 3.2)["covers_window"]


def test_a_run_ending_inside_the_window_is_flagged_and_one_outside_is_absent():
    short = _rows(np.arange(0, 1.601, 0.05))
    means = window_means(short, 1.5, 3.0)
    assert means["frames"] == 3 and not means["covers_window"]
    assert window_means(short, 2.0, 3.0) is None
    (single,) = [window_means(short, 1.0, 1.0)]
    assert single["frames"] == 1 and single["sigma_x_m_s_err"] is None


def test_window_report_lists_each_run_and_draws_the_swept_keys(tmp_path, figure_has_content):
    """Three softenings at one cohesion, two seeds at softening 4, one cohesion more at softening 1: a table row per
    run, the csv's means equal to window_means, figures against cohesion and softening, none against the seed."""
    runs = []
    for index, (c, s, seed, end) in enumerate([(7.0, 1.0, 1, 5.0), (7.0, 2.0, 1, 3.0), (7.0, 4.0, 1, 3.0),
                                               (7.0, 4.0, 2, 2.0), (1.11, 1.0, 1, 5.0)]):
        columns = {"id": f"run{index}", "cohesion.strength": c, "contact.softening": s, "patch.seed": seed}
        runs.append(RunEvolution(f"c={c}, s={s}, seed={seed}", columns, _rows(np.arange(0, end + 1e-9, 0.05), index),
                                 2e-4))
    paths = write_window(runs, tmp_path, (1.5, 3.0), ("cohesion.strength", "contact.softening", "patch.seed"))
    table = paths["table"].read_text()
    assert table.count("| c=") == 5
    assert "| c=7.0, s=4.0, seed=2 | 11 (1.5–2) ⚠ |" in table
    with open(paths["csv"], newline="") as handle:
        written = list(csv.DictReader(handle))
    for run, row in zip(runs, written):
        assert float(row["sigma_z_m_s"]) == pytest.approx(window_means(run.rows, 1.5, 3.0)["sigma_z_m_s"])
    assert [p.name for p in paths["figures"]] == ["window_cohesion.strength.png", "window_contact.softening.png"]
    for path in paths["figures"]:
        figure_has_content(path)


@pytest.mark.parametrize("text, message", [("1.5", "two comma-separated"), ("3,1.5", "0 <= T0 < T1"),
                                           ("-1,2", "0 <= T0 < T1"), ("a,b", "two comma-separated")])
def test_bad_window_is_refused_naming_the_option(text, message, capsys):
    with pytest.raises(SystemExit):
        build_parser().parse_args(["sweep", "report", "c.toml", f"--window={text}"])
    error = capsys.readouterr().err
    assert "--window" in error and message in error


def test_window_option_reaches_the_report():
    args = build_parser().parse_args(["sweep", "report", "c.toml", "--window", "1.5,3"])
    assert args.window == (1.5, 3.0)
