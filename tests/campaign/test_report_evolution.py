"""Per-frame evolution and the equal-time table against values planted in synthetic frames."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ring_synthetic import OMEGA, box_edges, keplerian_velocities, sample_wave
from ringlmp.analysis import ShearLattice
from ringlmp.campaign.report_evolution import (MAX_FRAMES, RunEvolution, equilibrium_of_rows, nearest,
                                               with_earlier_rows,
                                               read_evolution, run_evolution, write_evolution)


def _planted(n_frames=5, n=400, seed=3):
    """Frames with peculiar vertical velocities +-a_f, heights +-h_f and a share of fast particles, per frame f."""
    rng = np.random.default_rng(seed)
    positions = (rng.random((n_frames, n, 3)) - 0.5) * [300.0, 200.0, 0.0]
    sign = np.where(np.arange(n) % 2 == 0, 1.0, -1.0)
    a = 1e-4 * (1 + np.arange(n_frames))  # m s-1
    h = 0.5 * (1 + np.arange(n_frames))  # m
    positions[..., 2] = h[:, None] * sign
    velocities = keplerian_velocities(positions, OMEGA)
    velocities[..., 2] = a[:, None] * sign
    fast = np.arange(n) < 40 * np.arange(1, n_frames + 1)[:, None] // 4  # 10, 20, ... particles
    velocities[..., 0] += np.where(fast, 0.01, 0.0)  # 1 cm s-1 radially: faster than 5 mm s-1
    return positions, velocities, a, h, fast


def test_rows_hold_each_frames_planted_values(write_trajectory):
    positions, velocities, a, h, fast = _planted()
    times = np.arange(5) * 0.25 * 2 * math.pi / OMEGA  # every quarter orbit
    path = write_trajectory(positions, 1.0, box_edges(300.0, 200.0), velocities=velocities, times=times)
    rows = run_evolution(path)
    assert [r["orbits"] for r in rows] == pytest.approx([0.0, 0.25, 0.5, 0.75, 1.0])
    for f, row in enumerate(rows):
        assert row["sigma_z_m_s"] == pytest.approx(a[f], rel=1e-9)
        assert row["z_rms_m"] == pytest.approx(h[f], rel=1e-9)
        assert row["fraction_faster_5mm_s"] == pytest.approx(fast[f].mean())
        v_pec = np.hypot(np.where(fast[f], 0.01, 0.0), a[f])
        assert row["fastest_m_s"] == pytest.approx(v_pec.max(), rel=1e-9)
        v_x = np.where(fast[f], 0.01, 0.0)
        translational = 0.5 * np.mean(v_x**2 + a[f] ** 2)
        assert row["kinetic_energy_j_kg"] == pytest.approx(translational, rel=1e-9)
        assert row["structure"] in ("wakes", "aggregates", "structureless")


def test_rows_give_the_share_of_the_largest_body_of_touching_particles(write_trajectory):
    """Frame f: a row of 10 (f + 1) spheres 2.01 m apart (one body) among 130 - 10 (f + 1) loners 5 m or more
    apart; no body reaches MIN_MEMBERS."""
    frames = []
    for f in range(3):
        loners = np.column_stack([np.tile(np.linspace(-140, 140, 25), 4), np.repeat([-90.0, -80.0, 80.0, 90.0], 25),
                                  np.zeros(100)])
        body = np.column_stack([-100.0 + 2.01 * np.arange(10 * (f + 1)), np.zeros(10 * (f + 1)), np.zeros(10 * (f + 1))])
        frames.append(np.vstack([loners, body, np.full((30 - 10 * (f + 1), 3), [0.0, 50.0, 0.0])
                                 + np.column_stack([5.0 * np.arange(30 - 10 * (f + 1)), np.zeros((30 - 10 * (f + 1), 2))])]))
    path = write_trajectory(np.stack(frames), 1.0, box_edges(300.0, 200.0), times=np.arange(3) * 100.0)
    rows = run_evolution(path)
    assert [row["largest_aggregate_share"] for row in rows] == pytest.approx([10 / 130, 20 / 130, 30 / 130])
    # the row lies along x (radial): width (2 m bins) spans it, length one bin; no body reaches MIN_MEMBERS
    for f, row in enumerate(rows):
        assert row["largest_aggregate_width_m"] == pytest.approx(2.01 * (10 * (f + 1) - 1) + 2.0, abs=2.0)
        assert row["largest_aggregate_length_m"] == pytest.approx(2.0, abs=0.1)
        assert row["aggregates_count"] == 0 and row["share_in_aggregates"] == 0.0


def test_rows_count_the_bodies_of_at_least_min_members(write_trajectory):
    """Two rows of 60 touching spheres (radial, 2 m apart) and one of 40, far apart: 2 bodies of >= 50 holding
    120 / 160 of the particles; the Keplerian flow gives the shear across the largest, -1.5 Omega."""
    row_of = [np.column_stack([-80.0 + 2.0 * np.arange(k), np.full(k, y), np.zeros(k)])
              for k, y in ((60, -60.0), (60, 0.0), (40, 60.0))]
    positions = np.vstack(row_of)[None]
    velocities = keplerian_velocities(positions, OMEGA)
    path = write_trajectory(positions, 1.0, box_edges(300.0, 200.0), velocities=velocities, times=np.zeros(1))
    (row,) = run_evolution(path)
    assert row["aggregates_count"] == 2 and row["share_in_aggregates"] == pytest.approx(120 / 160)
    assert row["largest_aggregate_share"] == pytest.approx(60 / 160)
    assert row["largest_aggregate_shear_omega"] == pytest.approx(-1.5, rel=1e-6)


@pytest.mark.parametrize("mode", [(3, 1), (1, -3)])
def test_rows_give_the_planted_waves_wavelength_and_pitch(write_trajectory, mode):
    """A 50 % density wave of mode (m, n) on a 300 m square: wavelength 300 / sqrt(m^2 + n^2) m, pitch arctan(n / m)
    from +y (18.4 deg trailing for (3, 1), -71.6 deg leading for (1, -3)) in every frame."""
    rng = np.random.default_rng(4)
    length = 300.0
    k_x, k_y = 2 * np.pi * mode[0] / length, 2 * np.pi * mode[1] / length
    frames = np.stack([sample_wave(rng, 20000, ShearLattice(length, length, 0.0), k_x, k_y, amplitude=0.5)
                       for _ in range(2)])
    path = write_trajectory(frames, 1.0, box_edges(length, length, 0.0), mass=500.0, times=np.arange(2) * 100.0)
    for row in run_evolution(path):
        assert row["wake_wavelength_m"] == pytest.approx(length / math.hypot(*mode), rel=0.02)
        assert row["wake_pitch_deg"] == pytest.approx(math.degrees(math.atan(mode[1] / mode[0])), abs=1.5)
        assert row["structure"] == ("wakes" if mode[1] > 0 else "aggregates")


def test_long_runs_are_thinned_keeping_the_last_frame(write_trajectory):
    n_frames = 2 * MAX_FRAMES + 5
    positions = np.zeros((n_frames, 20, 3)) + np.linspace(-50, 50, 20)[None, :, None]
    path = write_trajectory(positions, 1.0, box_edges(300.0, 200.0), times=np.arange(n_frames) * 10.0)
    rows = run_evolution(path)
    assert len(rows) <= MAX_FRAMES
    assert rows[-1]["orbits"] == pytest.approx((n_frames - 1) * 10.0 * OMEGA / (2 * math.pi))


def test_equal_time_table_takes_each_runs_nearest_frame_or_none(tmp_path, figure_has_content):
    def rows(times):
        return [{"orbits": t, "kinetic_energy_j_kg": 1e-6 * (1 + t), "sigma_x_m_s": 1e-3, "sigma_y_m_s": 1e-3,
                 "sigma_z_m_s": 4e-4, "z_rms_m": 2.0, "fraction_faster_5mm_s": 0.0, "fastest_m_s": 2e-3,
                 "wake_amplitude": 0.5, "wake_wavelength_m": 90.0, "wake_pitch_deg": 21.0, "structure": "wakes",
                 "largest_aggregate_share": 0.25,
                 "largest_aggregate_width_m": 40.0, "largest_aggregate_length_m": 60.0,
                 "largest_aggregate_shear_omega": -1.0, "aggregates_count": 3, "share_in_aggregates": 0.5}
                for t in times]
    long_run, short_run = rows(np.arange(0, 3.01, 0.05)), rows(np.arange(0, 1.31, 0.05))
    assert nearest(long_run, 1.02, 0.05)["orbits"] == pytest.approx(1.0)
    assert nearest(short_run, 2.0, 0.05) is None  # the short run has no frame near 2 orbits
    runs = [RunEvolution("long", {"id": "a"}, long_run, 2e-4), RunEvolution("short", {"id": "b"}, short_run, 2e-4)]
    paths = write_evolution(runs, tmp_path, times_orbits=(1.0, 2.0))
    table = paths["table"].read_text()
    one, two = table.split("## 1 orbits")[1].split("## 2 orbits")
    assert "| long |" in one and "| short |" in one
    assert "| long |" in two and "| short |" not in two
    assert "| 5, 5, 2 |" in one  # sigma in Omega R = 2e-4 m s-1
    assert "| wakes (0.5, 21°) | 0.25; 40 x 60 | 3; 0.5 |" in one
    assert len(paths["csv"].read_text().splitlines()) == 1 + len(long_run) + len(short_run)
    read_back = read_evolution(paths["csv"], "b")
    assert read_back == short_run and all(isinstance(r["aggregates_count"], int) for r in read_back)  # as written
    figure_has_content(paths["figure"])


def test_equilibrium_of_rows_finds_where_a_relaxing_energy_settles():
    """MSER over evolution rows: an energy relaxing from 3e-6 to 1e-6 J/kg with time constant 0.3 orbit and 2 %
    noise settles where the transient falls below the noise (~1.1 orbits, e^-t/0.3 * 2 = 0.02); a steady rise
    never settles."""
    omega = 2.0e-4
    orbits = np.linspace(0.0, 5.0, 51)
    noise = 0.02 * np.random.default_rng(3).standard_normal(orbits.size)
    settling = [{"orbits": t, "kinetic_energy_j_kg": 1e-6 * (1.0 + 2.0 * np.exp(-t / 0.3) + n)}
                for t, n in zip(orbits, noise)]
    found = equilibrium_of_rows(settling, omega)
    assert found["equilibrated"] and 0.6 <= found["equilibrium_orbits"] <= 1.6
    assert found["equilibrium_time_s"] == pytest.approx(found["equilibrium_orbits"] * 2 * np.pi / omega)
    rising = [{"orbits": t, "kinetic_energy_j_kg": 1e-6 * (1.0 + t + n)} for t, n in zip(orbits, noise)]
    assert not equilibrium_of_rows(rising, omega)["equilibrated"]
    assert "equilibrium_orbits" not in equilibrium_of_rows(rising, omega)


def test_earlier_rows_are_kept_only_from_before_the_trajectory_s_first_frame():
    """An earlier report's rows come before a run's own rows only where this trajectory has no frame: not between
    its first frame and its first (thinned) row, which a fresh start of the same run also has."""
    earlier = [{"orbits": t, "from": "earlier"} for t in (0.0, 0.05, 0.1, 0.15)]
    own = [{"orbits": t, "from": "own"} for t in (0.05, 0.15, 0.25)]  # frames every 0.05 from 0, every 2nd kept
    assert with_earlier_rows(earlier, own, first_frame_orbits=0.0) == own
    resumed = with_earlier_rows(earlier, own[1:], first_frame_orbits=0.1)  # resumed here at 0.1 orbit
    assert [(r["orbits"], r["from"]) for r in resumed] == [(0.0, "earlier"), (0.05, "earlier"), (0.15, "own"),
                                                           (0.25, "own")]
    assert with_earlier_rows(earlier, [], first_frame_orbits=0.0) == earlier
