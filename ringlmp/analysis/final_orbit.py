"""The paper's sampling of a run's final state (Lu et al. 2018 Figs. 5-6): three equally spaced phases of the final
orbit, their mean and standard deviation.

The phases are t_end - 2/3 T, t_end - 1/3 T and t_end (T = 2 pi / Omega, t_end the last stored frame's time): T/3
apart, also cyclically (the next would be t_end - T, the phase of t_end), the latest state included. Each is the
stored frame nearest to it, which must lie within T/6 of it (half the spacing: the three frames are then distinct
and each is nearer its own phase than the others'); a run shorter than 2/3 orbit, or whose frames leave a phase
without one, raises.
The error is the standard deviation of the three values (ddof = 1, as every error in analysis.json).
"""
from __future__ import annotations

import math

import numpy as np

from ringlmp.io.h5md import Trajectory

from .base import quantity

PHASES_BEFORE_END = (2.0 / 3.0, 1.0 / 3.0, 0.0)  # orbits before the last frame, earliest first
TOLERANCE_ORBITS = 1.0 / 6.0  # largest distance [orbits] of a phase's frame from it


def final_orbit_frames(times, omega_orbit: float) -> np.ndarray:
    """Indices into ``times`` [s] of the frames nearest to t_end - 2/3, 1/3 and 0 orbits (earliest first);
    omega_orbit [s-1]. ValueError if a phase has no frame of its own within TOLERANCE_ORBITS."""
    times = np.asarray(times, dtype=float)
    period = 2.0 * math.pi / omega_orbit
    span = (times.max() - times.min()) / period
    if span < PHASES_BEFORE_END[0] - 1e-9:
        raise ValueError(f"the run spans {span:.3g} orbits: the final-orbit phases need at least "
                         f"{PHASES_BEFORE_END[0]:.3g}")
    targets = times.max() - np.array(PHASES_BEFORE_END) * period
    indices = np.abs(times[None, :] - targets[:, None]).argmin(axis=1)
    distance = np.abs(times[indices] - targets) / period
    if np.any(distance > TOLERANCE_ORBITS + 1e-9) or len(np.unique(indices)) < len(indices):
        far = int(np.argmax(distance))
        raise ValueError(f"no frame of its own within {TOLERANCE_ORBITS:.3g} orbit of t_end - "
                         f"{PHASES_BEFORE_END[far]:.3g} orbit (t = {targets[far]:.6g} s; nearest frame at "
                         f"{times[indices[far]]:.6g} s): frames closer than 1/3 orbit are needed")
    return indices


def final_orbit_selection(trajectory: Trajectory) -> Trajectory:
    """The trajectory restricted to its three final-orbit frames, for any analysis (e.g. ClumpFinder, OpticalDepth)
    whose per-frame results then give the paper's mean and standard deviation (base.quantity)."""
    return trajectory.select(final_orbit_frames(trajectory.times, trajectory.omega_orbit))


def final_orbit_quantity(values, times, omega_orbit: float, unit: str) -> dict:
    """Mean and standard deviation (ddof = 1) of per-frame ``values`` over the three final-orbit frames, JSON-ready
    as base.quantity, with the ``times`` [s] of the frames used; times [s], omega_orbit [s-1]."""
    indices = final_orbit_frames(times, omega_orbit)
    return quantity(np.asarray(values, dtype=float)[indices], unit,
                    times=np.asarray(times, dtype=float)[indices].tolist())
