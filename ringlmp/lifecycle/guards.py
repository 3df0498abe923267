"""The blow-up check of a running run: every output frame is checked before anything of it is written or its
checkpoint kept (operations.BlowUpGuard).

A frame is a blow-up when a value is not finite, when two spheres overlap by more than MAX_OVERLAP_DIAMETERS of
the smaller one (the spring cannot hold them apart: a timestep or stiffness the contacts cannot integrate), or
when the kinetic energy per mass exceeds RUNAWAY_FACTOR times the run's reference energy: the larger of the first
frame's and that of the design impact speed (energy runaway). Lost atoms stop LAMMPS itself.
"""

from __future__ import annotations

import numpy as np

from ringlmp.config import Config
from ringlmp.physics.lattice import ShearLattice
from ringlmp.physics.overlaps import MAX_OVERLAP_DIAMETERS, contact_pairs
from ringlmp.physics.ring import kinetic_energy_per_mass

RUNAWAY_FACTOR = 1.0e4  # kinetic energy per mass above this times the reference energy is a runaway


class BlowUp(RuntimeError):
    """A frame shows a run that left the range the model can integrate."""


def reference_energy(state, config: Config) -> float:
    """The energy per mass (J kg^-1) a runaway is measured against: max(first frame's, (design speed)^2 / 2)."""
    translational, rotational = kinetic_energy_per_mass(state.positions, state.velocities, state.spins,
                                                        state.masses, state.radii, config.physics.omega_orbit)
    return max(translational + rotational, 0.5 * config.physics.collision_speed_scale**2)


def check_frame(state, config: Config, reference: float) -> None:
    """BlowUp with a one-line reason if the frame (ringlmp.engine.state.State) is not physical; reference: the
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
