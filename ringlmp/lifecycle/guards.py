"""Watch a running run: for a blow-up (every output frame is checked before its checkpoint is kept) and, if asked,
for the end of its warm-up (EquilibriumStop).

A frame is a blow-up when a value is not finite, when two spheres overlap by more than MAX_OVERLAP_DIAMETERS of
the smaller one (the spring cannot hold them apart: a timestep or stiffness the contacts cannot integrate), or
when the kinetic energy per mass exceeds RUNAWAY_FACTOR times the run's reference energy: the larger of the first
frame's and that of the design impact speed (energy runaway). Lost atoms stop LAMMPS itself.
"""

from __future__ import annotations

import math

import numpy as np

from ringlmp.config import Config
from ringlmp.physics.lattice import ShearLattice
from ringlmp.physics.overlaps import MAX_OVERLAP_DIAMETERS, contact_pairs
from ringlmp.physics.ring import kinetic_energy_per_mass

RUNAWAY_FACTOR = 1.0e4  # kinetic energy per mass above this times the reference energy is a runaway
EQUILIBRIUM_MIN_FRAMES = 10  # frames before an equilibrium start is trusted (MSER's two shortest tails)


class BlowUp(RuntimeError):
    """A frame shows a run that left the range the model can integrate."""


def reference_energy(state, config: Config) -> float:
    """The energy per mass (J kg^-1) a runaway is measured against: max(first frame's, (design speed)^2 / 2)."""
    translational, rotational = kinetic_energy_per_mass(state.positions, state.velocities, state.spins,
                                                        state.masses, state.radii, config.physics.omega_orbit)
    return max(translational + rotational, 0.5 * config.physics.collision_speed_scale**2)


def check_frame(state, config: Config, reference: float) -> None:
    """BlowUp with a one-line reason if the frame (ringlmp.lifecycle.simulation.State) is not physical; reference: the
    run's reference energy per mass, J kg^-1."""
    for name in ("positions", "velocities", "spins"):
        if not np.all(np.isfinite(getattr(state, name))):
            raise BlowUp(f"non-finite {name}")
    translational, rotational = kinetic_energy_per_mass(state.positions, state.velocities, state.spins,
                                                        state.masses, state.radii, config.physics.omega_orbit)
    limit = RUNAWAY_FACTOR * reference
    if translational + rotational > limit:
        raise BlowUp(f"kinetic energy per mass {translational + rotational:.3g} J/kg exceeds {limit:.3g} J/kg "
                     f"({RUNAWAY_FACTOR:g} x the run's reference {reference:.3g} J/kg): energy runaway")
    pairs, overlap = contact_pairs(state.positions, state.radii, ShearLattice.from_edges(state.box_edges))
    if len(overlap):
        relative = overlap / (2.0 * np.minimum(state.radii[pairs[:, 0]], state.radii[pairs[:, 1]]))
        worst = int(np.argmax(relative))
        if relative[worst] > MAX_OVERLAP_DIAMETERS:
            i, j = pairs[worst] + 1
            raise BlowUp(f"particles {i} and {j} overlap by {overlap[worst]:.3g} m ({relative[worst]:.2f} of a "
                         f"diameter, bound {MAX_OVERLAP_DIAMETERS:g})")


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
    equilibrium detector than the current one (records before versions were kept: version 1)."""
    if not record:
        return False
    from ringlmp.analysis.equilibrium import DETECTOR_VERSION  # here: only runs that stopped early pay for it
    return record.get("detector_version", 1) != DETECTOR_VERSION


def still_stopped(record: dict | None, run) -> bool:
    """Whether a run that stopped early (status.json's stopped_at_equilibrium record) has nothing left to do under
    the run control `run` (config.Run): the early stop is still asked for with no larger margin, no more orbits than
    when it stopped, and it was decided by the current equilibrium detector (a stop an older detector made, such as
    version 1's false equilibrium of a cooling-then-heating start, is re-examined: the run goes on, its watch
    re-reading the kept frames)."""
    if not record or run.stop_after_equilibrium is False or stale_stop(record):
        return False
    return (run.stop_after_equilibrium <= float(record.get("margin_orbits", -1.0))
            and run.orbits <= float(record.get("orbits_asked", -1.0)))
