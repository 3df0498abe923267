"""The paper's final-orbit sampling (Figs. 5-6): the frames nearest to t_end - 2/3, 1/3 and 0 orbits of planted
time series, their mean and standard deviation, and the runs too short or too sparse for it."""

from __future__ import annotations

import math

import numpy as np
import pytest

from ring_synthetic import OMEGA, box_edges
from ringlmp.analysis.final_orbit import final_orbit_frames, final_orbit_quantity, final_orbit_selection
from ringlmp.io.h5md import Trajectory

PERIOD = 2 * math.pi / OMEGA  # s


def test_frames_nearest_the_three_phases():
    """Frames every 0.05 orbit to 3 orbits and a last one at 3.02: phases 2.353, 2.687, 3.02 orbits."""
    orbits = np.append(np.arange(0.0, 3.001, 0.05), 3.02)
    indices = final_orbit_frames(orbits * PERIOD, OMEGA)
    np.testing.assert_allclose(orbits[indices], [2.35, 2.70, 3.02])
    values = orbits**2
    entry = final_orbit_quantity(values, orbits * PERIOD, OMEGA, "m")
    three = np.array([2.35, 2.70, 3.02]) ** 2
    assert entry["value"] == pytest.approx(three.mean())
    assert entry["error"] == pytest.approx(np.std(three, ddof=1))
    assert entry["unit"] == "m" and entry["times"] == pytest.approx([2.35 * PERIOD, 2.70 * PERIOD, 3.02 * PERIOD])


def test_uneven_frames_within_a_sixth_of_an_orbit_are_taken():
    orbits = np.array([0.0, 1.0, 4.0, 4.4, 4.8])  # phases 4.133, 4.467, 4.8: frames 0.133, 0.067 and 0 away
    np.testing.assert_array_equal(final_orbit_frames(orbits * PERIOD, OMEGA), [2, 3, 4])


@pytest.mark.parametrize("orbits, message", [(np.arange(0.0, 0.51, 0.05), "spans 0.5 orbits"),  # short
                                             (np.arange(0.0, 5.01, 0.6), "of its own"),  # 4.2: 0.27 from 4.467
                                             (np.arange(0.0, 5.01, 0.5), "of its own")])  # 4.5 for 4.333 and 4.667
def test_a_run_too_short_or_too_sparse_is_refused(orbits, message):
    with pytest.raises(ValueError, match=message):
        final_orbit_frames(orbits * PERIOD, OMEGA)


def test_selection_of_a_trajectory(write_trajectory):
    orbits = np.arange(0.0, 1.51, 0.1)
    path = write_trajectory(np.zeros((len(orbits), 2, 3)) + [[0.0, 0.0, 0.0], [5.0, 0.0, 0.0]], 1.0,
                            box_edges(50.0, 50.0), times=orbits * PERIOD)
    selected = final_orbit_selection(Trajectory(path))
    np.testing.assert_allclose(selected.times / PERIOD, [0.8, 1.2, 1.5])  # nearest to 0.833, 1.167, 1.5
