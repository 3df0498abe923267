"""The one time a report shows its runs at: the latest time every run reached, each run at its frame nearest to it
(the snapshot grids, Fig. 10)."""

from __future__ import annotations

import math

import numpy as np


def orbits_of(trajectory) -> np.ndarray:
    """The trajectory's frame times [orbits]."""
    return np.asarray(trajectory.times) * trajectory.omega_orbit / (2 * math.pi)


def common_time(trajectories) -> float:
    """The latest time [orbits] every trajectory reached: the earliest of their last frames."""
    return min(float(orbits_of(t)[-1]) for t in trajectories)


def nearest_frame(trajectory, orbits: float) -> int:
    """The index of the trajectory's frame nearest in time to `orbits`."""
    return int(np.argmin(np.abs(orbits_of(trajectory) - orbits)))
