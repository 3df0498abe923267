"""run.stop_after_equilibrium: when a run has run its margin past the start of its kinetic-energy equilibrium, and
whether a run that stopped so has anything left to do (operations.EquilibriumWatch acts on it in the run loop)."""

from __future__ import annotations

import math

import numpy as np

EQUILIBRIUM_MIN_FRAMES = 10  # frames before an equilibrium start is trusted (MSER's two shortest tails)


class EquilibriumStop:
    """Decides when a run has run `margin_orbits` orbits past the start of its kinetic-energy equilibrium.

    The start is the analysis' own (ringlmp.analysis.equilibrium.EquilibriumDetector: MSER truncation, no drift
    after it) on the frames' total kinetic energy per mass, so `ringlmp analyze` of the stopped run finds the same
    start. That detector wants its start in the first half of the frames, so the stop comes at
    max(t_eq + margin, ~2 t_eq); a transient that decays more slowly than the noise shows within the margin fools it
    as it fools the analysis. No decision before EQUILIBRIUM_MIN_FRAMES frames. omega_orbit [s^-1]; times [s] and
    energies [J kg^-1]: the frames so far (a resumed run's history)."""

    def __init__(self, margin_orbits: float, omega_orbit: float, times=(), energies=()):
        from ringlmp.analysis.equilibrium import DETECTOR_VERSION, EquilibriumDetector  # only early stops pay for it
        self._detector, self._version = EquilibriumDetector, DETECTOR_VERSION
        self.margin_orbits = float(margin_orbits)
        self.orbit_period = 2.0 * math.pi / omega_orbit
        self.times, self.energies = [float(t) for t in times], [float(e) for e in energies]

    def add(self, time: float, energy: float) -> dict | None:
        """Record a frame (time [s], energy [J kg^-1]); return the stop record if the run should end now, else None:
        {"equilibrium_orbits", "orbits", "margin_orbits"} (the detected start, this frame, the margin; orbits) and
        "detector_version" (the EquilibriumDetector's that decided)."""
        self.times.append(float(time))
        self.energies.append(float(energy))
        finite = np.isfinite(self.energies)
        times, energies = np.asarray(self.times)[finite], np.asarray(self.energies)[finite]
        if len(times) < EQUILIBRIUM_MIN_FRAMES:
            return None
        start = self._detector(times, energies).run().results
        if not start.equilibrated or times[-1] - start.time < self.margin_orbits * self.orbit_period:
            return None
        return {"equilibrium_orbits": start.time / self.orbit_period, "orbits": times[-1] / self.orbit_period,
                "margin_orbits": self.margin_orbits, "detector_version": self._version}


def stale_stop(record: dict | None) -> bool:
    """Whether an early-stop record (status.json's stopped_at_equilibrium) was decided by another version of the
    equilibrium detector than the current one (a record without detector_version is version 1's; see
    ringlmp.compatibility)."""
    if not record:
        return False
    from ringlmp.analysis.equilibrium import DETECTOR_VERSION  # here: only runs that stopped early pay for it
    return record.get("detector_version", 1) != DETECTOR_VERSION


def still_stopped(record: dict | None, run) -> bool:
    """Whether a run that stopped early (status.json's stopped_at_equilibrium record) has nothing left to do under
    the run control `run` (config.Run): the early stop is still asked for with no larger margin, no more orbits than
    when it stopped, and it was decided by the current equilibrium detector. A stop another detector version made
    is re-examined (version 1 tests no drift over the retained window's last half, so it calls a cooling-then-heating
    start equilibrated): the run goes on, its watch re-reading the kept frames."""
    if not record or run.stop_after_equilibrium is False or stale_stop(record):
        return False
    return (run.stop_after_equilibrium <= float(record.get("margin_orbits", -1.0))
            and run.orbits <= float(record.get("orbits_asked", -1.0)))
