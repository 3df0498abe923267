"""The one writer of ringlmp's trajectories: `create` makes the file, `append_frame` appends and publishes one frame
(a run's frames; a converter's through :class:`H5MDWriter`, a context manager over the two). It stores the numbers
it is given: the observables are the caller's (ringlmp.physics.observables)."""
from __future__ import annotations

import os
from pathlib import Path

import h5py
import numpy as np

from ringlmp.io.h5md.access import published_frames
from ringlmp.io.h5md.layout import (H5MD_VERSION, LIBVER, LINKED_TO_POSITION, OBSERVABLES, PARTICLE_GROUP,
                                    PUBLISHED_FRAMES, TIME_SERIES, UNITS_MODULE_VERSION, open_file)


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


def _rows(group: h5py.Group, step: int, time: float, value) -> dict[h5py.Dataset, object]:
    """One frame's rows of the series `group`, keyed by its step, time and value datasets (for `_append`)."""
    return {group["step"]: step, group["time"]: time, group["value"]: value}


def _append(rows: dict[h5py.Dataset, object], index: int) -> None:
    """Write row `index` of each dataset: one frame's rows of every series, a hard-linked dataset once (a dict
    keyed by dataset holds it once), so no chunk is written twice. Every frame is appended here (append_frame's
    and repair.rebuild's copies)."""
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


class H5MDWriter:
    """A new trajectory written frame by frame through `create` and `append_frame`, the writer of a run's frames, as
    a context manager (converted dumps and REBOUND archives, synthetic data).

    path: output file (replaced); radius (N,) m; mass (N,) kg; parameters: attrs for /parameters (``config_toml``
    goes to its own attr); images: whether frames carry periodic image counts (a source without them, e.g. a LAMMPS
    dump of positions only, writes none).
    """

    def __init__(self, path, radius, mass, parameters=None, images: bool = False):
        self.path = Path(path)
        self.n_particles = len(radius)
        self.images = images
        parameters = dict(parameters or {})
        config_toml = parameters.pop("config_toml", "")
        self.path.unlink(missing_ok=True)
        create(self.path, np.asarray(radius, dtype=float), np.asarray(mass, dtype=float), parameters, config_toml,
               images=images)

    def append(self, step, time, positions_hill, velocities_hill, angular_velocities_hill, box_edges_hill, ids=None,
               images_hill=None, observables=None):
        """Write one frame: (N, 3) arrays in m, m s^-1, rad s^-1; (3, 3) edges in m; time in s; ids (N,) (default
        1..N); images_hill (N, 3) integer image counts, required by a writer made with images=True and ignored
        otherwise; observables: the frame's /observables by name, units as OBSERVABLES
        (ringlmp.physics.observables.frame_observables gives the energies and dispersions), NaN where not given."""
        ids = np.arange(1, self.n_particles + 1) if ids is None else ids
        if self.images and images_hill is None:
            raise ValueError(f"{self.path}: this writer stores image counts (images=True): pass images_hill")
        fields = {"position": positions_hill, "velocity": velocities_hill,
                  "angular_velocity": angular_velocities_hill, "id": ids, "image": images_hill,
                  "box/edges": box_edges_hill}
        append_frame(self.path, step, time, fields, {} if observables is None else observables)

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        return None
