"""ringlmp's H5MD 1.1 trajectory in the Hill frame, SI units: its layout, writer and reader (docs/h5md_layout.md).

Layout: HDF5's newest file format (libver "latest": extensible-array chunk indexes, whose entries never move, and
checksummed metadata), every time series stored one frame per chunk with a Fletcher32 checksum. A frame's chunks
and index entries are appended at the end of the file and never rewritten, so a file cut anywhere keeps every
frame stored before the cut, and a damaged chunk is detected and named on read.

Writer: frames are appended one at a time, each in its own open-append-close of the file with HDF5 file locking
off, so a reader holding the file open (ringlmp analyze, plain h5py) can never stop a run. A frame is published
by the attribute ``n_frames`` of the particle group, set and flushed after the frame's data: a reader counts only
published frames, so it never sees a frame half written. `truncate_after(step)` drops frames past a step when a
killed run resumes; `rebuild(path, step)` copies the intact frames into a fresh file when the old one was cut short
or left open by a killed writer.

Reader: :class:`Trajectory` reads ringlmp's own files and foreign H5MD files (e.g. REBOUND output converted to
H5MD) holding positions, velocities and radii in the Hill frame; a file HDF5 refuses after a crash is read through
a salvaging view (ringlmp.io.salvage) up to its last intact frame; anything missing, inconsistent or failing its
checksum raises :class:`TrajectoryError` naming the file, the dataset and the frame.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from ringlmp.io.salvage import SalvagedFile, needs_salvage
from ringlmp.physics.constants import G
from ringlmp.physics.hill import image_velocity_shift
from ringlmp.physics.lattice import ShearLattice
from ringlmp.physics.observables import frame_observables

H5MD_VERSION = (1, 1)
LIBVER = "latest"  # HDF5 file format of new trajectories: append-only chunk indexes (the module docstring)
PARTICLE_GROUP = "particles/ring"
PUBLISHED_FRAMES = "n_frames"  # attribute of PARTICLE_GROUP: frames completely written
UNITS_MODULE_VERSION = (1, 0)  # H5MD's units module: /h5md/modules/units, system "SI"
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


LIVE_READ_ATTEMPTS = 7  # a reader retries an HDF5 read that fails on a file being written ...
LIVE_READ_WAIT = 0.1  # ... after this many seconds, doubling (~6 s in all, longer than any frame write)
LIVE_WINDOW = 60.0  # s: a file modified this recently counts as being written


def open_salvaged(path) -> h5py.File:
    """An HDF5 file HDF5 refuses after a crash (cut short, or left marked open by a killed writer), opened read-only
    through ringlmp.io.salvage.SalvagedFile; its `intact_bytes` attribute bounds the frames `published_frames`
    counts (those stored wholly before the cut)."""
    view = SalvagedFile(Path(path))
    h5file = h5py.File(view, "r")
    h5file.intact_bytes = view.intact_bytes
    return h5file


def read_retrying(path, read):
    """read(handle) on the file opened for reading; a file HDF5 refuses for a crash's reasons (cut short, or marked
    open by a writer, killed or still writing) is read through the salvaging view (open_salvaged), and a failed
    read of a live file is retried: without SWMR a reader that meets a frame being written can see metadata in flux
    ("addr overflow"); the frame write ends within a second, so a retry sees a consistent file. A file not modified
    within LIVE_WINDOW, or still unreadable after LIVE_READ_ATTEMPTS, raises the error at once (a damaged file of a
    finished run is not waited on)."""
    wait = LIVE_READ_WAIT
    for attempt in range(LIVE_READ_ATTEMPTS):
        try:
            with open_file(path) as handle:
                return read(handle)
        except FileNotFoundError:
            raise
        except OSError as err:
            failure = err
        if needs_salvage(Path(path)):
            try:
                with open_salvaged(path) as handle:
                    return read(handle)
            except (OSError, KeyError) as err:
                failure = err
        if attempt == LIVE_READ_ATTEMPTS - 1 or time.time() - Path(path).stat().st_mtime >= LIVE_WINDOW:
            raise failure
        time.sleep(wait)
        wait *= 2


def _set_unit(dataset: h5py.Dataset, unit: str | None) -> None:
    """The H5MD units module's attribute: a scalar ASCII string, e.g. "m s-1" (nothing for dimensionless data)."""
    if unit:
        dataset.attrs.create("unit", unit, dtype=h5py.string_dtype("ascii"))


def _time_series(group: h5py.Group, shape: tuple[int, ...], dtype: str, unit: str | None,
                 linked_to: h5py.Group | None = None) -> None:
    """An H5MD time series (step, time, value) stored one frame per chunk, each chunk with a Fletcher32 checksum: a
    frame's chunks are written once, at the end of the file, and never rewritten (docs/h5md_layout.md). With
    `linked_to`, step and time are hard links to that series' own."""
    if linked_to is not None:
        group["step"], group["time"] = linked_to["step"], linked_to["time"]
    else:
        group.create_dataset("step", shape=(0,), maxshape=(None,), dtype="i8", chunks=(1,), fletcher32=True)
        _set_unit(group.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(1,),
                                       fletcher32=True), "s")
    _set_unit(group.create_dataset("value", shape=(0, *shape), maxshape=(None, *shape), dtype=dtype,
                                   chunks=(1, *shape), fletcher32=True), unit)


def create(path: Path, radii: np.ndarray, masses: np.ndarray, parameters: dict, config_toml: str,
           creator_version: str = "", images: bool = False) -> None:
    """A new, empty trajectory for N particles with fixed radii (m) and masses (kg); `path` must not exist.
    images: whether frames carry periodic image counts (`image`: a run's do; a hand-made start, a dump need not)."""
    n = len(radii)
    with h5py.File(path, "x", locking=False, libver=LIBVER) as h5file:
        root = h5file.create_group("h5md")
        root.attrs["version"] = np.array(H5MD_VERSION)
        root.create_group("author").attrs["name"] = "ringlmp user"
        creator = root.create_group("creator")
        creator.attrs["name"] = "ringlmp"
        creator.attrs["version"] = creator_version
        units = root.create_group("modules/units")
        units.attrs["version"] = np.array(UNITS_MODULE_VERSION)
        units.attrs.create("system", "SI", dtype=h5py.string_dtype("ascii"))
        ring = h5file.create_group(PARTICLE_GROUP)
        ring.attrs[PUBLISHED_FRAMES] = 0
        box = ring.create_group("box")
        box.attrs["dimension"] = 3
        box.attrs["boundary"] = np.array([b"periodic"] * 3)
        for name, (shape, dtype, unit) in TIME_SERIES.items():
            if name in LINKED_TO_POSITION:
                if images:
                    _time_series(ring.create_group(name), shape(n), dtype, unit, linked_to=ring["position"])
            else:
                _time_series(ring.create_group(name), shape(n), dtype, unit)
        _set_unit(ring.create_dataset("radius", data=np.asarray(radii, float), fletcher32=True), "m")
        _set_unit(ring.create_dataset("mass", data=np.asarray(masses, float), fletcher32=True), "kg")
        observables = h5file.create_group("observables")
        for name, (shape, unit) in OBSERVABLES.items():
            _time_series(observables.create_group(name), shape, "f8", unit)
        params = h5file.create_group("parameters")
        params.attrs["config_toml"] = config_toml
        params.attrs["units"] = "SI"
        for key, value in parameters.items():
            params.attrs[key] = value


def _series_groups(h5file: h5py.File) -> list[h5py.Group]:
    names = [f"{PARTICLE_GROUP}/{name}" for name in TIME_SERIES] + [f"observables/{name}" for name in OBSERVABLES]
    return [h5file[name] for name in names if name in h5file]


def _series_datasets(h5file: h5py.File) -> list[h5py.Dataset]:
    """The step, time and value datasets of every time series in the file, each once (image's step and time are
    hard links to position's)."""
    datasets = {}
    for group in _series_groups(h5file):
        for name in ("step", "time", "value"):
            datasets.setdefault(group[name], None)
    return list(datasets)


def _rows(group: h5py.Group, step: int, time: float, value) -> dict[h5py.Dataset, object]:
    return {group["step"]: step, group["time"]: time, group["value"]: value}


def _append(rows: dict[h5py.Dataset, object], index: int) -> None:
    """Write row `index` of each dataset: one frame's rows of every series, a hard-linked dataset once (a dict
    keyed by dataset holds it once), so no chunk is written twice."""
    for dataset, row in rows.items():
        dataset.resize(index + 1, axis=0)
        dataset[index] = row


def _missing_observable(h5file: h5py.File, name: str, frames: int) -> h5py.Group:
    """Create /observables/<name> in a file written before it existed, NaN for its `frames` earlier frames (their
    steps and times copied from position), so every series keeps one row per frame."""
    shape, unit = OBSERVABLES[name]
    group = h5file.require_group("observables").create_group(name)
    _time_series(group, shape, "f8", unit)
    position = h5file[f"{PARTICLE_GROUP}/position"]
    for key in ("step", "time", "value"):
        group[key].resize(frames, axis=0)
    if frames:
        group["step"][:] = position["step"][:frames]
        group["time"][:] = position["time"][:frames]
        group["value"][:] = np.nan
    return group


def append_frame(path: Path, step: int, time: float, fields: dict[str, np.ndarray],
                 observables: dict[str, np.ndarray]) -> None:
    """Append and publish one frame: fields keyed like TIME_SERIES (Hill frame, SI), observables like OBSERVABLES.

    fields["image"] is written if the file has the series and dropped if not (a file of an older ringlmp, resumed,
    keeps its layout: the image counts of its earlier frames are unknown). An observable missing from
    `observables` is written as NaN; one missing from the file (a file of an older ringlmp, resumed) is created
    with NaN for the earlier frames."""
    with open_file(path, "a") as h5file:
        ring = h5file[PARTICLE_GROUP]
        index = published_frames(h5file)
        rows = {}
        for name in TIME_SERIES:
            if name in ring:
                rows.update(_rows(ring[name], step, time, fields[name]))
        for name, (shape, _unit) in OBSERVABLES.items():
            group = h5file.get(f"observables/{name}") or _missing_observable(h5file, name, index)
            rows.update(_rows(group, step, time, observables.get(name, np.full(shape, np.nan))))
        _append(rows, index)
        h5file.flush()
        ring.attrs[PUBLISHED_FRAMES] = index + 1
        h5file.flush()
        os.fsync(h5file.id.get_vfd_handle())


def published_frames(h5file: h5py.File) -> int:
    """Frames completely written: the publish attribute where present, never more than every series holds, and in
    a salvaged file (open_salvaged) only those stored wholly before the cut."""
    complete = min(dataset.shape[0] for dataset in _series_datasets(h5file))
    published = h5file[PARTICLE_GROUP].attrs.get(PUBLISHED_FRAMES)
    count = complete if published is None else min(int(published), complete)
    intact_bytes = getattr(h5file, "intact_bytes", None)
    return count if intact_bytes is None else intact_frames(h5file, intact_bytes, count)


def recorded_images(path: Path, step: int) -> np.ndarray | None:
    """The image counts (N, 3) of the trajectory's published frame at `step` (the state a checkpoint resumes), also
    from a file a crash cut short or left open; None without such a frame, without images, or unreadable."""
    if not Path(path).is_file():
        return None

    def read(h5file):
        ring = h5file[PARTICLE_GROUP]
        if "image" not in ring:
            return None
        at = np.flatnonzero(np.asarray(ring["position/step"][:published_frames(h5file)]) == step)
        return np.asarray(ring["image/value"][at[-1]], dtype=np.int64) if len(at) else None

    try:
        return read_retrying(path, read)
    except (OSError, KeyError, ValueError):
        return None


def energy_history(path: Path, up_to_step: int) -> tuple[np.ndarray, np.ndarray]:
    """Times [s] and total kinetic energies per mass [J kg^-1] of the published frames with step <= up_to_step
    (empty arrays if the file or its observable cannot be read)."""
    def read(h5file):
        count = published_frames(h5file)
        group = h5file["observables/kinetic_energy_per_mass"]
        return tuple(np.asarray(group[name][:count]) for name in ("step", "time", "value"))

    try:
        steps, times, values = read_retrying(path, read)
    except (OSError, KeyError, ValueError):
        return np.empty(0), np.empty(0)
    keep = steps <= up_to_step
    return times[keep].astype(float), values[keep].astype(float)


def frame_steps(path: Path) -> np.ndarray | None:
    """Steps of the intact published frames of a trajectory (salvaged if a crash left it cut or open), in order;
    empty if it cannot be read at all, None if the file is missing."""
    if not Path(path).is_file():
        return None
    try:
        return read_retrying(path, lambda h5file: np.asarray(
            h5file[f"{PARTICLE_GROUP}/position/step"][:published_frames(h5file)], dtype=np.int64))
    except (OSError, KeyError, ValueError):
        return np.empty(0, np.int64)


def truncate_after(path: Path, step: int) -> int:
    """Drop every frame (and any partly written one) with step > `step`; return the number of frames kept."""
    with open_file(path, "a") as h5file:
        count = published_frames(h5file)
        steps = h5file[f"{PARTICLE_GROUP}/position/step"][:count]
        keep = int(np.searchsorted(steps, step, side="right"))
        for dataset in _series_datasets(h5file):
            dataset.resize(keep, axis=0)
        h5file[PARTICLE_GROUP].attrs[PUBLISHED_FRAMES] = keep
        h5file.flush()
    return keep


RECOMPUTED = "recomputed"  # attribute of PARTICLE_GROUP: (k, 3) int rows (first step, last step, checkpoint step)


def mark_recomputed(path: Path, first_step: int, last_step: int, checkpoint_step: int) -> None:
    """Record that the frames with first_step <= step <= last_step were lost (a cut file, a damaged frame) and are
    recomputed from the checkpoint at `checkpoint_step`: in a chaotic cohesive layer they agree with the lost ones
    only statistically (round-off grows), which a reader can see in /particles/ring attrs "recomputed"."""
    with open_file(path, "a") as h5file:
        ring = h5file[PARTICLE_GROUP]
        rows = np.asarray(ring.attrs.get(RECOMPUTED, np.empty((0, 3), np.int64)), dtype=np.int64).reshape(-1, 3)
        ring.attrs[RECOMPUTED] = np.vstack([rows, [[first_step, last_step, checkpoint_step]]])
        ring.attrs[f"{RECOMPUTED}_note"] = ("rows (first step, last step, checkpoint step): frames lost and "
                                            "recomputed from that checkpoint; equal to the lost ones only to "
                                            "round-off growth (statistically, in a chaotic layer)")
        h5file.flush()


@dataclass(frozen=True)
class RebuildReport:
    """What `rebuild` did: the damaged file's new name, the number of frames copied into the new one, and the
    first frame that could not be read (None if the copy stopped at the cut or at `step`)."""

    damaged: Path
    frames: int
    unreadable: str | None = None


def rebuild(path: Path, step: int, radii: np.ndarray, masses: np.ndarray, parameters: dict, config_toml: str,
            creator_version: str = "") -> RebuildReport:
    """Replace a damaged trajectory by a fresh one holding its intact frames with step <= `step`, copied as stored
    (every time series and observable, and the recomputed record), up to the first frame that fails to read.

    The damaged file is kept aside as <name>.damaged-<n>.h5 (if it exists); radii (m) and masses (kg) are the run's
    (from its checkpoint), used whatever the damaged file holds."""
    path = Path(path)
    n = 0
    while path.with_name(f"{path.stem}.damaged-{n}{path.suffix}").exists():
        n += 1
    damaged = path.with_name(f"{path.stem}.damaged-{n}{path.suffix}")
    if path.exists():
        os.replace(path, damaged)
    try:
        old = open_salvaged(damaged) if needs_salvage(damaged) else open_file(damaged)
    except (OSError, ValueError):
        create(path, radii, masses, parameters, config_toml, creator_version, images=True)
        return RebuildReport(damaged=damaged, frames=0)
    with old:
        images = all(f"{PARTICLE_GROUP}/{name}" in old for name in LINKED_TO_POSITION)  # the old file's layout
        create(path, radii, masses, parameters, config_toml, creator_version, images=images)
        with open_file(path, "a") as new:
            copied, unreadable = _copy_frames(old, new, step)
    return RebuildReport(damaged=damaged, frames=copied, unreadable=unreadable)


def _copy_frames(old: h5py.File, new: h5py.File, step: int) -> tuple[int, str | None]:
    """Copy the intact frames of `old` with step <= `step` into the fresh `new`, as stored, and its recomputed
    record; returns (frames copied, the first frame that failed to read or None)."""
    names = [group.name for group in _series_groups(old)]
    copied, unreadable = 0, None
    try:
        count = published_frames(old)
        steps = np.asarray(old[f"{PARTICLE_GROUP}/position/step"][:count])
    except (OSError, KeyError, ValueError):
        count, steps = 0, np.empty(0, np.int64)
    for index in range(count):
        if steps[index] > step:
            break
        try:
            stored = {name: [np.asarray(old[f"{name}/{key}"][index]) for key in ("step", "time", "value")]
                      for name in names}
        except (OSError, KeyError, ValueError) as err:
            unreadable = f"frame {index} (step {int(steps[index])}): {str(err).splitlines()[0]}"
            break
        rows = {}
        for name, (row_step, row_time, value) in stored.items():
            rows.update(_rows(new[name], row_step, row_time, value))
        row_step, row_time, _value = stored[f"/{PARTICLE_GROUP}/position"]
        for name, (shape, _unit) in OBSERVABLES.items():
            if f"observables/{name}" not in old:  # a file of an older ringlmp: NaN rows keep one per frame
                rows.update(_rows(new[f"observables/{name}"], row_step, row_time, np.full(shape, np.nan)))
        _append(rows, index)
        new.flush()
        new[PARTICLE_GROUP].attrs[PUBLISHED_FRAMES] = copied = index + 1
    if RECOMPUTED in old[PARTICLE_GROUP].attrs:
        new[PARTICLE_GROUP].attrs[RECOMPUTED] = old[PARTICLE_GROUP].attrs[RECOMPUTED]
        new[PARTICLE_GROUP].attrs[f"{RECOMPUTED}_note"] = old[PARTICLE_GROUP].attrs[f"{RECOMPUTED}_note"]
    new.flush()
    return copied, unreadable


def recorded_config_toml(path: Path) -> str | None:
    """The config TOML a trajectory recorded at its start (/parameters config_toml), also from a file cut short or
    left open by a killed writer (it lies near the file's start, before the frames); None if it cannot be read."""
    path = Path(path)
    if not path.is_file():
        return None
    try:
        text = read_retrying(path, lambda h5file: h5file["parameters"].attrs["config_toml"])
        return text if isinstance(text, str) else None
    except (OSError, KeyError, ValueError):
        return None


def intact_frames(h5file: h5py.File, intact_bytes: int, count: int) -> int:
    """Of the first `count` frames of a file whose bytes from `intact_bytes` on were lost (read as zeros), those
    that lie wholly in the intact part: the longest run of frames from the first whose every chunk (of every time
    series' value, step and time) ends before `intact_bytes`. A chunk whose index was lost ends the run."""
    try:
        for dataset in _series_datasets(h5file):
            count = min(count, _intact_rows(dataset, count, intact_bytes))
    except KeyError:  # h5py's error for an object whose metadata lay past the cut
        return 0
    return count


def _intact_rows(dataset: h5py.Dataset, rows: int, intact_bytes: int) -> int:
    """How many leading rows (at most `rows`) of `dataset` are stored wholly before byte `intact_bytes`."""
    if dataset.chunks is None:
        offset = dataset.id.get_offset()
        whole = offset is not None and offset + dataset.id.get_storage_size() <= intact_bytes
        return rows if whole else 0
    step = dataset.chunks[0]
    for start in range(0, rows, step):
        try:
            info = dataset.id.get_chunk_info_by_coord((start,) + (0,) * (dataset.ndim - 1))
        except (OSError, KeyError, ValueError, RuntimeError):
            return start
        if info.byte_offset is None or info.byte_offset + info.size > intact_bytes:
            return start
    return rows


class H5MDWriter:
    """Append frames to a new Hill-frame H5MD file (converted dumps, synthetic data).

    path: output file (replaced); radius (N,) m; mass (N,) kg; parameters: attrs for /parameters (``omega_orbit``
    in s^-1 is needed for the observables; ``config_toml`` goes to its own attr); images: whether frames carry
    periodic image counts (a source without them, e.g. a LAMMPS dump of positions only, writes none).
    """

    def __init__(self, path, radius, mass, parameters=None, images: bool = False):
        self.path = Path(path)
        self.radius = np.asarray(radius, dtype=float)
        self.mass = np.asarray(mass, dtype=float)
        self.parameters = dict(parameters or {})
        self.images = images
        config_toml = self.parameters.pop("config_toml", "")
        self.path.unlink(missing_ok=True)
        create(self.path, self.radius, self.mass, self.parameters, config_toml, images=images)

    def append(self, step, time, positions_hill, velocities_hill, angular_velocities_hill, box_edges_hill, ids=None,
               images_hill=None):
        """Write one frame: (N, 3) arrays in m, m s^-1, rad s^-1; (3, 3) edges in m; time in s; images_hill (N, 3)
        integer image counts, required by a writer made with images=True and ignored otherwise."""
        ids = np.arange(1, len(self.radius) + 1) if ids is None else ids
        if self.images and images_hill is None:
            raise ValueError(f"{self.path}: this writer stores image counts (images=True): pass images_hill")
        fields = {"position": positions_hill, "velocity": velocities_hill,
                  "angular_velocity": angular_velocities_hill, "id": ids, "image": images_hill,
                  "box/edges": box_edges_hill}
        omega = self.parameters.get("omega_orbit")
        if omega is None:
            observables = {name: np.full(shape, np.nan) for name, (shape, _unit) in OBSERVABLES.items()}
        else:
            observables = frame_observables(positions_hill, velocities_hill, angular_velocities_hill, self.mass,
                                            self.radius, omega)
        append_frame(self.path, step, time, fields, observables)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return None


class TrajectoryError(ValueError):
    """A trajectory file is unreadable, truncated, malformed, or lacks a required quantity."""


@dataclass(frozen=True)
class Frame:
    """One frame in the Hill frame, SI units.

    positions_hill (N, 3) [m], velocities_hill (N, 3) [m s-1] (shear included), angular_velocities_hill (N, 3)
    [rad s-1], box_edges_hill (3, 3) [m], time [s]; images_hill (N, 3) integer periodic image counts (None if the
    file has none: a file of an older ringlmp, a converted dump).
    """

    index: int
    step: int
    time: float
    positions_hill: np.ndarray
    velocities_hill: np.ndarray
    angular_velocities_hill: np.ndarray
    box_edges_hill: np.ndarray
    images_hill: np.ndarray | None = None

    @property
    def lattice(self) -> ShearLattice:
        return ShearLattice.from_edges(self.box_edges_hill)

    @property
    def unwrapped_positions_hill(self) -> np.ndarray:
        """Positions in the unbounded sheet [m]: position + image . box edges (H5MD's image rule, the edge
        vectors being the frame's lattice rows). x is the unwrapped radial position; y is the azimuthal position
        of that unwrapped particle, shear drift included (docs/h5md_layout.md, "Image")."""
        if self.images_hill is None:
            raise TrajectoryError(f"frame {self.index} (step {self.step}) has no image counts (a file of an older "
                                  "ringlmp or a converted dump): its positions cannot be unwrapped")
        return self.positions_hill + self.images_hill @ self.box_edges_hill


def _select_frames(frames, n_frames_file: int, path) -> np.ndarray:
    """Turn ``frames`` (None, slice, int sequence) into file frame indices."""
    if frames is None:
        return np.arange(n_frames_file)
    if isinstance(frames, slice):
        indices = np.arange(n_frames_file)[frames]
    else:
        indices = np.atleast_1d(np.asarray(frames, dtype=np.int64))
        indices = np.where(indices < 0, indices + n_frames_file, indices)
        bad = indices[(indices < 0) | (indices >= n_frames_file)]
        if bad.size:
            raise TrajectoryError(f"{path}: frames {bad.tolist()} out of range 0..{n_frames_file - 1}")
    if indices.size == 0:
        raise TrajectoryError(f"{path}: frame selection {frames!r} selects zero frames")
    return indices


def _row_fails(dataset: h5py.Dataset, index: int) -> bool:
    """True if row `index` of `dataset` cannot be read (its Fletcher32 checksum fails, its chunk was lost)."""
    try:
        dataset[index]
    except OSError:
        return True
    return False


def damaged_dataset(path, group_name: str, names, file_index: int) -> str:
    """The first of `names` (series under `group_name`) whose row `file_index` fails to read (its checksum, a chunk
    past a cut), as '/group/name/value'; the group if each reads alone (the failure was the file's)."""
    def first_failing(handle):
        for name in names:
            if f"{group_name}/{name}/value" not in handle or _row_fails(handle[f"{group_name}/{name}/value"],
                                                                         file_index):
                return f"'/{group_name}/{name}/value'"
        return f"'/{group_name}'"

    try:
        return read_retrying(path, first_failing)
    except (OSError, KeyError):
        return f"'/{group_name}'"


def _rows_readable(dataset: h5py.Dataset, count: int, fill) -> np.ndarray:
    """The first `count` rows of a 1-D dataset, row by row if a whole read fails, `fill` where a row cannot be read."""
    try:
        return np.asarray(dataset[:count])
    except OSError:
        rows = []
        for index in range(count):
            try:
                rows.append(dataset[index])
            except OSError:
                rows.append(fill)
        return np.asarray(rows)


def damaged_frames(path) -> dict[int, str]:
    """Every stored frame of a ringlmp trajectory that fails to read (a Fletcher32 checksum, a chunk lost): file
    frame index -> "frame <index> (step <step>): /<dataset>" (the first damaged dataset); {} for an intact file or
    a foreign one. Reads every chunk once."""
    def check(h5file):
        if PARTICLE_GROUP not in h5file:
            return {}
        count = published_frames(h5file)
        steps = _rows_readable(h5file[f"{PARTICLE_GROUP}/position/step"], count, fill=-1)
        found = {}
        for dataset in _series_datasets(h5file):
            for index in range(min(count, dataset.shape[0])):
                if _row_fails(dataset, index):
                    found.setdefault(index, f"frame {index} (step {int(steps[index])}): {dataset.name}")
        return dict(sorted(found.items()))

    return read_retrying(path, check)


class Trajectory:
    """Hill-frame H5MD trajectory with frame selection.

    Parameters
    ----------
    path : H5MD file
    frames : None (all), slice, or sequence of file frame indices
    omega_orbit : orbital frequency [s-1]; overrides ``/parameters`` attr ``omega_orbit`` (required if absent)
    particle_group : group under /particles; default "ring", or the only group present
    """

    def __init__(self, path, frames=None, omega_orbit: float | None = None, particle_group: str | None = None):
        self.path = Path(path)
        self._omega_orbit = omega_orbit

        def read_layout(handle):
            self._group_name = self._find_group(handle, particle_group)
            self._validate(handle)
            self.parameters = dict(handle["parameters"].attrs) if "parameters" in handle else {}

        try:
            read_retrying(self.path, read_layout)
        except (OSError, KeyError, RuntimeError) as err:  # KeyError: h5py's for metadata a cut or damage lost
            raise TrajectoryError(f"{self.path}: cannot open as HDF5 (missing, truncated or not HDF5): {err}") from err
        self.frame_indices = _select_frames(frames, self._n_frames_file, self.path)

    # -- layout validation -------------------------------------------------------------------------------------
    def _find_group(self, handle, particle_group):
        if "particles" not in handle:
            raise TrajectoryError(f"{self.path}: missing group '/particles'")
        names = list(handle["particles"].keys())
        if particle_group is None:
            particle_group = "ring" if "ring" in names or len(names) != 1 else names[0]
        if particle_group not in names:
            raise TrajectoryError(f"{self.path}: missing group '/particles/{particle_group}' (present: {names})")
        return f"particles/{particle_group}"

    def _require(self, handle, name):
        full = f"{self._group_name}/{name}"
        if full not in handle:
            raise TrajectoryError(f"{self.path}: missing '/{full}'")
        return handle[full]

    def _validate(self, handle):
        position = self._require(handle, "position/value")
        if position.ndim != 3 or position.shape[2] != 3:
            raise TrajectoryError(f"{self.path}: '/{self._group_name}/position/value' has shape {position.shape}, "
                                  "expected (frames, particles, 3)")
        self._n_frames_file, self.n_particles = position.shape[:2]
        # ringlmp's own file: frames past the published count are in writing (or past a cut, if salvaged)
        self._live = PUBLISHED_FRAMES in handle[self._group_name].attrs
        if self._live and self._group_name == PARTICLE_GROUP:
            self._n_frames_file = min(published_frames(handle), self._n_frames_file)
        if self._n_frames_file == 0:
            raise TrajectoryError(f"{self.path}: zero frames in '/{self._group_name}/position/value'")
        if self.n_particles == 0:
            raise TrajectoryError(f"{self.path}: zero particles in '/{self._group_name}/position/value'")
        self._check_shape(self._require(handle, "velocity/value"), position.shape, "velocity/value")
        self._has_spin = f"{self._group_name}/angular_velocity/value" in handle
        if self._has_spin:
            self._check_shape(handle[f"{self._group_name}/angular_velocity/value"], position.shape,
                              "angular_velocity/value")
        self.has_image = f"{self._group_name}/image/value" in handle  # absent in older files, converted dumps
        if self.has_image:
            self._check_shape(handle[f"{self._group_name}/image/value"], position.shape, "image/value")
        self.radius = self._per_particle(handle, "radius", required=True)
        if np.any(~np.isfinite(self.radius)) or np.any(self.radius <= 0):
            raise TrajectoryError(f"{self.path}: '/{self._group_name}/radius' has non-finite or non-positive values")
        mass = self._per_particle(handle, "mass", required=False)
        self.has_mass = mass is not None
        self.mass = mass if mass is not None else np.ones(self.n_particles)
        self._read_box_and_time(handle)

    def _check_shape(self, dataset, shape, name):
        if self._live and dataset.shape[1:] == shape[1:] and dataset.shape[0] >= self._n_frames_file:
            return
        if dataset.shape != shape:
            raise TrajectoryError(f"{self.path}: '/{self._group_name}/{name}' has shape {dataset.shape}, "
                                  f"expected {shape} like position/value")

    def _per_particle(self, handle, name, required):
        full = f"{self._group_name}/{name}"
        if full not in handle:
            if required:
                raise TrajectoryError(f"{self.path}: missing '/{full}'")
            return None
        node = handle[full]
        values = np.asarray(node["value"] if isinstance(node, h5py.Group) else node, dtype=float)
        if values.ndim == 2:  # time-dependent H5MD element: radii/masses are constant in ringlmp, take frame 0
            values = values[0]
        if values.shape != (self.n_particles,):
            raise TrajectoryError(f"{self.path}: '/{full}' has shape {values.shape}, expected ({self.n_particles},)")
        return values

    def _read_box_and_time(self, handle):
        position_group = handle[f"{self._group_name}/position"]
        n = self._n_frames_file
        self._time_file = self._regular_or_array(position_group, "time", n, float)
        self._step_file = self._regular_or_array(position_group, "step", n, np.int64)
        edges = self._require(handle, "box/edges")
        values = np.asarray(edges["value"][:n] if self._live else
                            edges["value"] if isinstance(edges, h5py.Group) else edges, dtype=float)
        if values.shape in [(3,), (3, 3)]:
            values = np.broadcast_to(values, (n,) + values.shape)
        if values.shape not in [(n, 3), (n, 3, 3)]:
            raise TrajectoryError(f"{self.path}: '/{self._group_name}/box/edges' has shape {values.shape}, "
                                  f"expected (3,), (3, 3), ({n}, 3) or ({n}, 3, 3)")
        self._edges_are_diagonal = values.ndim == 2
        self._box_edges_file = np.array([np.diag(v) for v in values]) if values.ndim == 2 else np.array(values)
        if not np.all(np.isfinite(self._box_edges_file)):
            raise TrajectoryError(f"{self.path}: '/{self._group_name}/box/edges' contains NaN or inf")

    def _regular_or_array(self, group, name, n, dtype):
        if name not in group:
            raise TrajectoryError(f"{self.path}: missing '{group.name}/{name}'")
        try:
            values = np.asarray(group[name][:n] if self._live else group[name], dtype=dtype)
        except OSError:
            bad = np.flatnonzero(np.isnan(_rows_readable(group[name], n, fill=np.nan).astype(float)))
            raise TrajectoryError(f"{self.path}: '{group.name}/{name}' is damaged at frames {bad.tolist()} "
                                  "(fails its checksum)") from None
        if self._live:
            values = values[:n]
        if values.ndim == 0:  # H5MD fixed interval: the dataset holds the interval
            values = values * np.arange(n, dtype=dtype)
        if values.shape != (n,):
            raise TrajectoryError(f"{self.path}: '{group.name}/{name}' has shape {values.shape}, expected ({n},)")
        return values

    # -- public API --------------------------------------------------------------------------------------------
    @property
    def omega_orbit(self) -> float:
        """Orbital frequency Omega [s-1] (explicit argument, else /parameters attr)."""
        if self._omega_orbit is not None:
            return float(self._omega_orbit)
        if "omega_orbit" in self.parameters:
            return float(self.parameters["omega_orbit"])
        raise TrajectoryError(f"{self.path}: no '/parameters' attr 'omega_orbit'; pass omega_orbit= explicitly")

    @property
    def gravitational_constant(self) -> float:
        """G [m3 kg-1 s-2] from /parameters, else CODATA."""
        return float(self.parameters.get("G", G))

    @property
    def times(self) -> np.ndarray:
        """Times of the selected frames [s]."""
        return self._time_file[self.frame_indices]

    @property
    def steps(self) -> np.ndarray:
        return self._step_file[self.frame_indices]

    @property
    def n_frames(self) -> int:
        return len(self.frame_indices)

    def observable(self, name: str) -> np.ndarray:
        """/observables/<name> at the selected frames (frame axis first), NaN where the file lacks it or its rows
        (a file of an older ringlmp, a foreign file); shape and unit of ringlmp's names as in OBSERVABLES."""
        def read_stored(handle):
            dataset = handle.get(f"observables/{name}/value")
            return (None if dataset is None
                    else np.asarray(dataset[: min(dataset.shape[0], self._n_frames_file)], dtype=float))

        stored = read_retrying(self.path, read_stored)
        shape = OBSERVABLES[name][0] if name in OBSERVABLES else (() if stored is None else stored.shape[1:])
        values = np.full((self.n_frames, *shape), np.nan)
        if stored is None:
            return values
        if stored.shape[1:] != tuple(shape):
            raise TrajectoryError(f"{self.path}: '/observables/{name}/value' has per-frame shape {stored.shape[1:]}, "
                                  f"expected {tuple(shape)}")
        present = self.frame_indices < len(stored)
        values[present] = stored[self.frame_indices[present]]
        return values

    def __len__(self) -> int:
        return self.n_frames

    def select(self, frames) -> "Trajectory":
        """A view of this trajectory restricted to ``frames`` (indices into the current selection)."""
        view = object.__new__(Trajectory)
        view.__dict__.update(self.__dict__)
        view.frame_indices = self.frame_indices[_select_frames(frames, self.n_frames, self.path)]
        return view

    def box_edges(self, file_index: int) -> np.ndarray:
        """(3, 3) Hill edges of a file frame [m]; a diagonal-only box gets s = 1.5 Omega L_x t mod L_y."""
        edges = self._box_edges_file[file_index].copy()
        if self._edges_are_diagonal:
            shear = image_velocity_shift(self.omega_orbit, edges[0, 0]) * self._time_file[file_index]
            edges[0, 1] = -(np.mod(shear + 0.5 * edges[1, 1], edges[1, 1]) - 0.5 * edges[1, 1])
        return edges

    def __getitem__(self, i: int) -> Frame:
        file_index = int(self.frame_indices[i])
        names = (["position", "velocity"] + (["angular_velocity"] if self._has_spin else [])
                 + (["image"] if self.has_image else []))

        def read_frame(handle):
            group = handle[self._group_name]
            return {name: np.asarray(group[f"{name}/value"][file_index],
                                     dtype=np.int64 if name == "image" else float) for name in names}

        try:
            arrays = read_retrying(self.path, read_frame)
        except (OSError, KeyError) as err:
            raise TrajectoryError(f"{self.path}: frame {file_index} (step {int(self._step_file[file_index])}) is "
                                  f"damaged: {damaged_dataset(self.path, self._group_name, names, file_index)} "
                                  f"cannot be read ({str(err).splitlines()[0]})") from err
        arrays.setdefault("angular_velocity", np.zeros((self.n_particles, 3)))
        for name in names:
            if not np.all(np.isfinite(arrays[name])):
                raise TrajectoryError(f"{self.path}: NaN or inf in '/{self._group_name}/{name}/value' "
                                      f"at frame {file_index}")
        return Frame(file_index, int(self._step_file[file_index]), float(self._time_file[file_index]),
                     arrays["position"], arrays["velocity"], arrays["angular_velocity"], self.box_edges(file_index),
                     arrays.get("image"))

    def __iter__(self):
        for i in range(self.n_frames):
            yield self[i]

    def surface_density(self, frame: Frame) -> float:
        """Sigma = total mass / patch area [kg m-2]; requires masses in the file."""
        if not self.has_mass:
            raise TrajectoryError(f"{self.path}: no '/{self._group_name}/mass'; surface density unknown")
        return float(self.mass.sum() / frame.lattice.area)
