"""The names and storage rules of ringlmp's H5MD 1.1 trajectory in the Hill frame, SI units (docs/h5md_layout.md).

Layout: HDF5's newest file format (libver "latest": extensible-array chunk indexes, whose entries never move, and
checksummed metadata), every time series stored one frame per chunk with a Fletcher32 checksum. A frame's chunks
and index entries are appended at the end of the file and never rewritten, so a file cut anywhere keeps every
frame stored before the cut, and a damaged chunk is detected and named on read.

Writer: frames are appended one at a time, each in its own open-append-close of the file with HDF5 file locking
off, so a reader holding the file open (ringlmp analyze, plain h5py) can never stop a run. A frame is published
by the attribute ``n_frames`` of the particle group, set and flushed after the frame's data: a reader counts only
published frames, so it never sees a frame half written. `repair.truncate_after(step)` drops frames past a step
when a killed run resumes; `repair.rebuild(path, step)` copies the intact frames into a fresh file when the old one
was cut short or left open by a killed writer.

Reader: :class:`reader.Trajectory` reads ringlmp's own files and foreign H5MD files (e.g. REBOUND output converted
to H5MD) holding positions, velocities and radii in the Hill frame; a file HDF5 refuses after a crash is read
through a salvaging view (ringlmp.io.salvage) up to its last intact frame; anything missing, inconsistent or
failing its checksum raises :class:`reader.TrajectoryError` naming the file, the dataset and the frame.
"""
from __future__ import annotations

import h5py

H5MD_VERSION = (1, 1)
LIBVER = "latest"  # HDF5 file format of new trajectories: append-only chunk indexes (this module's docstring)
PARTICLE_GROUP = "particles/ring"
PUBLISHED_FRAMES = "n_frames"  # attribute of PARTICLE_GROUP: frames completely written
UNITS_MODULE_VERSION = (1, 0)  # H5MD's units module: /h5md/modules/units, system "SI"
RECOMPUTED = "recomputed"  # attribute of PARTICLE_GROUP: (k, 3) int rows (first step, last step, checkpoint step)
# Every dimensionful dataset carries an H5MD "unit" attribute (the units module's strings: symbols with signed
# powers, separated by spaces); every time dataset is in "s". Steps, ids and image counts are dimensionless.
TIME_SERIES = {  # name: (per-frame shape given N, dtype, unit)
    "position": (lambda n: (n, 3), "f8", "m"),
    "velocity": (lambda n: (n, 3), "f8", "m s-1"),
    "angular_velocity": (lambda n: (n, 3), "f8", "rad s-1"),
    "id": (lambda n: (n,), "i8", None),
    # periodic image counts a (Hill axes): the unwrapped position is position + a . box edges (rows)
    "image": (lambda n: (n, 3), "i4", None),
    "box/edges": (lambda n: (3, 3), "f8", "m"),
}
# series whose step and time are position's, hard-linked (H5MD: image's step and time must be position's);
# absent from files of older ringlmp versions and from files written without images (converted dumps)
LINKED_TO_POSITION = ("image",)
OBSERVABLES = {  # name: (per-frame shape, unit)
    "kinetic_energy_per_mass": ((), "J kg-1"),
    "translational_energy_per_mass": ((), "J kg-1"),
    "rotational_energy_per_mass": ((), "J kg-1"),
    "velocity_dispersion": ((3,), "m s-1"),
    # interval means (over every contact step, gravity: ~500 samples per orbit, of the output interval ending at the
    # frame) of the vertically integrated pressure tensor's parts, Hill axes (row = direction of transport, column =
    # momentum component), and the viscosities nu = P_xy / (1.5 Omega Sigma); NaN where no interval ended
    # (the first frame, frames of runs without ringlmp's fix ring/stress)
    "pressure_translational": ((3, 3), "kg s-2"),
    "pressure_collisional": ((3, 3), "kg s-2"),
    "pressure_gravitational": ((3, 3), "kg s-2"),
    "viscosity_translational": ((), "m+2 s-1"),
    "viscosity_collisional": ((), "m+2 s-1"),
    "viscosity_gravitational": ((), "m+2 s-1"),
}
# observables that are means over the output interval ending at a frame (not functions of the frame's particles)
INTERVAL_OBSERVABLES = tuple(name for name in OBSERVABLES if name.startswith(("pressure_", "viscosity_")))


def open_file(path, mode: str = "r") -> h5py.File:
    """An HDF5 file; the writer's modes ("a", "x") open it without file locking, so a reader in another process
    (which takes HDF5's ordinary shared lock) can never block or stop the run's writer. Readers ("r") use h5py's
    default locking, the same as a plain h5py.File in the same process (HDF5 refuses mixed flags in one process)."""
    return h5py.File(path, mode) if mode == "r" else h5py.File(path, mode, locking=False)


def series_groups(h5file: h5py.File) -> list[h5py.Group]:
    """The time-series groups of the file (particles' and observables'), those of TIME_SERIES and OBSERVABLES it
    holds."""
    names = [f"{PARTICLE_GROUP}/{name}" for name in TIME_SERIES] + [f"observables/{name}" for name in OBSERVABLES]
    return [h5file[name] for name in names if name in h5file]


def series_datasets(h5file: h5py.File) -> list[h5py.Dataset]:
    """The step, time and value datasets of every time series in the file, each once (image's step and time are
    hard links to position's)."""
    datasets = {}
    for group in series_groups(h5file):
        for name in ("step", "time", "value"):
            datasets.setdefault(group[name], None)
    return list(datasets)
