"""Conversion of LAMMPS ``dump custom`` text files (LAMMPS axes) to ringlmp's Hill-frame H5MD.

LAMMPS axes relate to Hill axes by X = y_hill, Y = -x_hill, Z = z_hill (positions, velocities and spins alike);
the triclinic box (L_X, L_Y, L_Z, tilt xy) has Hill lattice rows e_radial = (L_Y, -xy, 0),
e_azimuthal = (0, L_X, 0), e_vertical = (0, 0, L_Z). Radial and vertical positions are taken relative to the box
centre (Hill x = 0 is where the shear flow is at rest); azimuths are kept as LAMMPS has them (ringlmp's box
comoves with the flow, so its X centre drifts) and, like all positions, wrapped into the Hill rectangle; a particle
moved by a radial lattice vector gets the image's shear velocity.

Atoms are parsed by MDAnalysis' ``DumpReader`` (which sorts rows by id). Coordinates and velocities are taken from
its float64 ``additional_columns`` rather than ``ts.positions`` / ``ts.velocities`` (float32), and the box bounds
are read from the frame headers directly, because MDAnalysis stores box dimensions in float32.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np
from MDAnalysis.coordinates.LAMMPS import DumpReader

from ringlmp.io.h5md.reader import TrajectoryError
from ringlmp.io.h5md.writer import H5MDWriter
from ringlmp.physics.constants import G
from ringlmp.physics.hill import hill_box_edges, image_velocity_shift, lammps_to_hill
from ringlmp.physics.lattice import ShearLattice
from ringlmp.physics.observables import frame_observables
from ringlmp.physics.ring import particles_surface_density, toomre_wavelength

# the per-atom columns the deck's dump writes (ringlmp.engine.deck) and this reader needs, in LAMMPS axes and SI units
DUMP_COLUMNS = ("id", "x", "y", "z", "vx", "vy", "vz", "omegax", "omegay", "omegaz", "radius", "mass")


def _lammps_to_hill(x_lmp, y_lmp, z_lmp):
    return lammps_to_hill(np.column_stack([x_lmp, y_lmp, z_lmp]))


def read_box_bounds(dump_path):
    """Per frame (lo (3,), lengths (3,), tilt xy) of the LAMMPS box, from the ``ITEM: BOX BOUNDS`` headers [m]."""
    boxes = []
    with open(dump_path) as dump:
        for line in dump:
            if not line.startswith("ITEM: BOX BOUNDS"):
                continue
            rows = [list(map(float, next(dump).split())) for _ in range(3)]
            xy, xz, yz = (rows[0][2], rows[1][2], rows[2][2]) if len(rows[0]) == 3 else (0.0, 0.0, 0.0)
            lo = np.array([rows[0][0] - min(0.0, xy, xz, xy + xz), rows[1][0] - min(0.0, yz), rows[2][0]])
            hi = np.array([rows[0][1] - max(0.0, xy, xz, xy + xz), rows[1][1] - max(0.0, yz), rows[2][1]])
            if xz != 0.0 or yz != 0.0:
                raise TrajectoryError(f"{dump_path}: tilts xz={xz}, yz={yz} are not a shearing-sheet box")
            boxes.append((lo, hi - lo, xy))
    return boxes


def convert_dump(dump_path, out_path, omega_orbit: float, timestep: float, parameters: dict | None = None):
    """Convert a LAMMPS dump (columns ``DUMP_COLUMNS``, SI units) to Hill-frame H5MD at ``out_path``.

    Parameters
    ----------
    omega_orbit : Omega [s-1] (stored as /parameters omega_orbit)
    timestep : LAMMPS timestep [s]; frame time = step x timestep
    parameters : further /parameters attrs (e.g. config_toml); surface_density and toomre_wavelength are the
        dumped particles' own (sum of masses over the patch area), whatever a config would give
    Returns the output path.
    """
    dump_path = Path(dump_path)
    try:
        reader = DumpReader(str(dump_path), additional_columns=list(DUMP_COLUMNS[1:]) + ["id"], dt=timestep)
    except (ValueError, IndexError, OSError) as err:
        raise TrajectoryError(f"{dump_path}: not a readable LAMMPS dump: {err}") from err
    missing = [name for name in DUMP_COLUMNS if name not in reader.ts.data]
    if missing:
        raise TrajectoryError(f"{dump_path}: dump lacks columns {missing} (need {' '.join(DUMP_COLUMNS)})")
    boxes = read_box_bounds(dump_path)
    if len(boxes) != reader.n_frames:
        raise TrajectoryError(f"{dump_path}: {len(boxes)} box headers for {reader.n_frames} frames (truncated?)")
    first = reader[0].data
    radius, mass = np.array(first["radius"]), np.array(first["mass"])
    _lo, first_lengths, _xy = boxes[0]
    sigma = particles_surface_density(mass, first_lengths[0] * first_lengths[1])  # LAMMPS X, Y = y, x
    attrs = {"omega_orbit": float(omega_orbit), "timestep": float(timestep), "n_particles": len(radius),
             **(parameters or {}), "surface_density": sigma,
             "toomre_wavelength": toomre_wavelength(sigma, float(omega_orbit), G)}
    with H5MDWriter(out_path, radius, mass, attrs) as writer:
        for ts, (lo, lengths, xy) in zip(reader, boxes):
            data = ts.data
            edges = hill_box_edges(lengths[0], lengths[1], lengths[2], xy)
            lattice = ShearLattice.from_edges(edges)
            centre = lo + 0.5 * lengths
            positions = _lammps_to_hill(data["x"], data["y"] - centre[1], data["z"] - centre[2])
            velocities = _lammps_to_hill(data["vx"], data["vy"], data["vz"])
            spins = _lammps_to_hill(data["omegax"], data["omegay"], data["omegaz"])
            positions[:, 0], positions[:, 1], n_radial = lattice.wrap(positions[:, 0], positions[:, 1])
            velocities[:, 1] += image_velocity_shift(omega_orbit, lattice.length_radial) * n_radial
            step = int(data["step"])
            writer.append(step, step * timestep, positions, velocities, spins, edges,
                          np.asarray(data["id"], dtype=np.int64),
                          observables=frame_observables(positions, velocities, spins, mass, radius, omega_orbit))
    reader.close()
    return Path(out_path)
