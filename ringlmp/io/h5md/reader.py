"""Reading ringlmp's trajectories and foreign Hill-frame H5MD files: :class:`Trajectory` and its :class:`Frame`, and
the small reads a resume makes (frame steps, energy history, image counts, the recorded config)."""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from ringlmp.io.h5md.access import published_frames, read_retrying
from ringlmp.io.h5md.layout import OBSERVABLES, PARTICLE_GROUP, PUBLISHED_FRAMES
from ringlmp.io.h5md.repair import damaged_dataset, readable_rows
from ringlmp.physics.constants import G
from ringlmp.physics.hill import image_velocity_shift
from ringlmp.physics.lattice import ShearLattice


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


def _recorded_at(path: Path, step: int, dataset: str, dtype) -> np.ndarray | None:
    """The `dataset` values of the trajectory's published frame at `step`, also from a file a crash cut short or
    left open; None without such a frame, without the dataset, or unreadable."""
    if not Path(path).is_file():
        return None

    def read(h5file):
        ring = h5file[PARTICLE_GROUP]
        if dataset not in ring:
            return None
        at = np.flatnonzero(np.asarray(ring["position/step"][:published_frames(h5file)]) == step)
        return np.asarray(ring[f"{dataset}/value"][at[-1]], dtype=dtype) if len(at) else None

    try:
        return read_retrying(path, read)
    except (OSError, KeyError, ValueError):
        return None


def recorded_images(path: Path, step: int) -> np.ndarray | None:
    """The image counts (N, 3) of the trajectory's published frame at `step` (the state a checkpoint resumes); None
    without such a frame or without images (_recorded_at)."""
    return _recorded_at(path, step, "image", np.int64)


def recorded_velocities(path: Path, step: int) -> np.ndarray | None:
    """The velocities (N, 3, m/s, Hill frame) of the trajectory's published frame at `step` (_recorded_at)."""
    return _recorded_at(path, step, "velocity", float)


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
            bad = np.flatnonzero(np.isnan(readable_rows(group[name], n, fill=np.nan).astype(float)))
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
