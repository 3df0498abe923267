"""The particles of a running LAMMPS instance as the user sees them: gathered from every rank, sorted by id, in the
Hill frame and SI units, with their periodic image counts since step 0."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ringlmp.model.plan import RunPlan
from ringlmp.physics.hill import (hill_box_edges, lammps_to_hill, lammps_to_hill_images, lattice_steps,
                                  nearest_image_counts, wrap_into_patch)


@dataclass(frozen=True)
class State:
    """The particles at one moment, Hill frame, SI, sorted by id: positions (N, 3) m, velocities (N, 3) m/s (shear
    included), spins (N, 3) rad/s, radii (N,) m, masses (N,) kg, ids (N,), box_edges (3, 3) m (rows = lattice
    vectors), time in s, LAMMPS step and orbits done; images (N, 3) integer periodic image counts since step 0,
    positions + images @ box_edges being the positions in the unbounded sheet (docs/h5md_layout.md, "Image")."""

    positions: np.ndarray
    velocities: np.ndarray
    spins: np.ndarray
    radii: np.ndarray
    masses: np.ndarray
    ids: np.ndarray
    box_edges: np.ndarray
    time: float
    step: int
    orbits: float
    images: np.ndarray


class StateReader:
    """Reads the State of one LAMMPS instance (collective under MPI: every rank gets every atom). It keeps the last
    image counts: LAMMPS keeps each image flag modulo 2**IMGBITS, so each count is taken nearest to the previous
    state's (after a resume: to the count the trajectory recorded at the checkpoint's step, `previous_images`)."""

    def __init__(self, lmp, plan: RunPlan, previous_images: np.ndarray | None = None):
        self.lmp, self.plan = lmp, plan
        self.previous_images = previous_images

    def gather(self, name: str, count: int) -> np.ndarray:
        """Per-atom double property `name` of all atoms, sorted by id: (N, count), or (N,) for count 1."""
        values = np.array(np.ctypeslib.as_array(self.lmp.gather_atoms(name, 1, count)), dtype=float)
        return values.reshape(self.lmp.get_natoms(), count) if count > 1 else values

    def read(self) -> State:
        """The particles now."""
        lmp, schedule = self.lmp, self.plan.schedule
        boxlo, boxhi, xy, _yz, _xz, _periodicity, _changed = lmp.extract_box()
        lengths = [hi - lo for lo, hi in zip(boxlo, boxhi)]
        edges = hill_box_edges(lengths[0], lengths[1], lengths[2], xy)
        positions_lammps_hill = lammps_to_hill(self.gather("x", 3))
        positions, velocities = wrap_into_patch(positions_lammps_hill, lammps_to_hill(self.gather("v", 3)), edges,
                                                self.plan.config.physics.omega_orbit)
        step = int(lmp.extract_global("ntimestep"))
        return State(positions=positions, velocities=velocities, spins=lammps_to_hill(self.gather("omega", 3)),
                     radii=self.gather("radius", 1), masses=self.gather("rmass", 1),
                     ids=np.arange(1, lmp.get_natoms() + 1, dtype=np.int64), box_edges=edges,
                     time=schedule.time(step), step=step, orbits=schedule.orbits(step),
                     images=self._image_counts(positions_lammps_hill, positions, edges))

    def _image_counts(self, positions_lammps_hill: np.ndarray, positions: np.ndarray, edges: np.ndarray):
        """Hill image counts: LAMMPS's image flags in Hill axes plus the lattice steps wrap_into_patch took from
        LAMMPS's positions (m) to the written ones, each nearest to the previous state's (not if that holds other
        particles: another run's checkpoint, which the resume then refuses)."""
        flags = np.ctypeslib.as_array(self.lmp.gather_atoms("image", 0, 3)).reshape(-1, 3)
        counts = lammps_to_hill_images(flags) + lattice_steps(positions, positions_lammps_hill, edges)
        if self.previous_images is not None and self.previous_images.shape == counts.shape:
            counts = nearest_image_counts(counts, self.previous_images, 2 ** self.lmp.extract_setting("IMGBITS"))
        self.previous_images = counts
        return counts
