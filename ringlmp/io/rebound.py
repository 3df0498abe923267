"""REBOUND shearing-sheet interchange: read a REBOUND simulation or Simulationarchive as Hill-frame frames, write a
ringlmp trajectory as a REBOUND Simulationarchive (optional extra: ``pip install "ringlmp[rebound]"``).

Frames. REBOUND's shearing sheet (``integrator = "sei"``, ``boundary = "shear"``) uses x radial, y azimuthal
(orbital direction), z vertical, centred on the guiding centre, with the Keplerian shear ``v_y = -1.5 OMEGA x``:
the same axes, origin and velocity convention as ringlmp's Hill frame (positions m, velocities m/s with the shear
included). No rotation is applied. REBOUND's box is ``root_size * (N_root_x, N_root_y, N_root_z)``, centred on 0.

Shear clock. REBOUND derives the azimuthal offset of the radial image from its time: a particle leaving through
x = +L_x/2 re-enters at x - L_x with y + 1.5 OMEGA L_x t (mod L_y). ringlmp's box rows are
``e_radial = (L_x, -s, 0)``: the image of (x, y) at (x - L_x, y + s), so ``s = 1.5 OMEGA L_x t_rebound (mod L_y)``.
A frame written to REBOUND gets the REBOUND time ``t >= frame time`` closest to it whose clock gives the frame's s
(equal to the frame time for a run that started with s = 0, i.e. every fresh ringlmp run).

Archive. `write_archive` writes one snapshot per trajectory frame, in order, each a complete shearing-sheet
simulation (as REBOUND's examples/shearing_sheet sets one up: SEI, shear boundary, OMEGA, root boxes, ghost boxes,
the trajectory's timestep as dt); ``rebound.Simulationarchive(path)[i]`` is frame i.

Spins. REBOUND particles have no spin (its Particle holds position, velocity, acceleration, m, r), so ringlmp
writes each archive's spins to a side file beside it, ``spins_path(path)`` (sheet.bin -> sheet.spins.npz: NumPy
arrays ``angular_velocity`` (F, N, 3) rad/s in Hill axes, particles in the archive's order, ``time`` (F,) s, the
frames' own times, and ``rebound_time`` (F,) s, each snapshot's REBOUND t, which ties the file to its archive).
Reading an archive takes spins and times from the side file when it is there and matches, and zero spins and
REBOUND's t otherwise (an archive REBOUND wrote itself).

Units. REBOUND has none; ringlmp reads and writes SI (m, kg, s, and ringlmp.physics.constants.G). A simulation in
other units is caught by comparing its OMEGA with the config's (ringlmp.model.initial_state).
"""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ringlmp.physics.constants import G, SHEAR_RATE
from ringlmp.physics.hill import wrap_into_patch

REBOUND_SUFFIXES = (".bin",)  # REBOUND's own binary format (simulation or Simulationarchive)
SPINS_SUFFIX = ".spins.npz"  # the side file of an archive ringlmp wrote: its spins and frame times
VERTICAL_MARGIN = 1.25  # REBOUND box height over the layer's full vertical swing (its z is periodic)


class ReboundError(ValueError):
    """A REBOUND file is unreadable, not a shearing sheet, or REBOUND is not installed."""


def _rebound():
    try:
        import rebound
    except ImportError as err:  # the optional extra is missing
        raise ReboundError(f"REBOUND is not installed ({err}); install the extra: pip install \"ringlmp[rebound]\"") \
            from None
    return rebound


def is_rebound_file(path) -> bool:
    """True for a path with REBOUND's binary suffix (.bin)."""
    return Path(path).suffix.lower() in REBOUND_SUFFIXES


@dataclass(frozen=True)
class ReboundFrame:
    """One REBOUND shearing-sheet state in ringlmp's Hill frame, SI.

    positions (N, 3) m, wrapped into the patch rectangle; velocities (N, 3) m/s (shear included); spins (N, 3)
    rad/s (from the side file; zeros without one); radii (N,) m; masses (N,) kg; box_edges (3, 3) m (Hill lattice
    rows, from REBOUND's t, the shear clock); time s (the frame's own time from the side file, else REBOUND's t);
    omega_orbit s^-1; gravitational_constant m^3 kg^-1 s^-2 (REBOUND's G).
    """

    positions: np.ndarray
    velocities: np.ndarray
    spins: np.ndarray
    radii: np.ndarray
    masses: np.ndarray
    box_edges: np.ndarray
    time: float
    omega_orbit: float
    gravitational_constant: float

    @property
    def image_offset(self) -> float:
        """box_edges[0, 1] = -s [m], the azimuthal component of the radial lattice vector."""
        return float(self.box_edges[0, 1])


def shear_offset(time: float, omega_orbit: float, length_x: float, length_y: float) -> float:
    """s = 1.5 Omega L_x t wrapped into [-L_y/2, L_y/2) [m]; time s, omega s^-1, lengths m."""
    s = SHEAR_RATE * omega_orbit * length_x * time
    return (s + 0.5 * length_y) % length_y - 0.5 * length_y


def spins_path(path) -> Path:
    """The side file of the archive at `path` holding its spins and frame times: sheet.bin -> sheet.spins.npz."""
    path = Path(path)
    return path.with_name(path.stem + SPINS_SUFFIX)


def frame_from_simulation(sim, spins: np.ndarray | None = None, time: float | None = None) -> ReboundFrame:
    """The Hill-frame state of a REBOUND shearing-sheet Simulation (see the module docstring); spins (N, 3) rad/s
    (default zeros) and the frame's time in s (default REBOUND's t) from the archive's side file."""
    if sim.N == 0:
        raise ReboundError("the REBOUND simulation holds no particles")
    if sim.boundary != "shear" or sim.OMEGA <= 0:
        raise ReboundError(f"not a REBOUND shearing sheet: boundary = {sim.boundary!r}, OMEGA = {sim.OMEGA!r} "
                           "(need boundary = \"shear\" and OMEGA > 0)")
    n = sim.N
    positions, velocities, radii, masses = np.empty((n, 3)), np.empty((n, 3)), np.empty(n), np.empty(n)
    sim.serialize_particle_data(xyz=positions, vxvyvz=velocities, r=radii, m=masses)
    if np.any(radii <= 0):
        raise ReboundError(f"{int(np.sum(radii <= 0))} REBOUND particles have no radius (r = 0); ringlmp needs r > 0")
    length_x, length_y, length_z = (sim.root_size * k for k in (sim.N_root_x, sim.N_root_y, sim.N_root_z))
    omega = float(sim.OMEGA)
    s = shear_offset(sim.t, omega, length_x, length_y)
    edges = np.array([[length_x, -s, 0.0], [0.0, length_y, 0.0], [0.0, 0.0, length_z]])
    positions, velocities = wrap_into_patch(positions, velocities, edges, omega)
    return ReboundFrame(positions=positions, velocities=velocities,
                        spins=np.zeros((n, 3)) if spins is None else np.array(spins, dtype=float),
                        radii=radii, masses=masses, box_edges=edges, time=float(sim.t if time is None else time),
                        omega_orbit=omega, gravitational_constant=float(sim.G))


def _open_archive(path):
    rebound = _rebound()
    path = Path(path)
    if not path.is_file():
        raise ReboundError(f"{path}: no such file")
    try:
        return rebound.Simulationarchive(str(path))
    except Exception as err:  # noqa: BLE001 - REBOUND raises plain RuntimeError/ValueError on bad files
        raise ReboundError(f"{path}: not a readable REBOUND file: {err}") from None


def _side_file(path, n_snapshots: int) -> dict[str, np.ndarray] | None:
    """The arrays of the archive's side file (spins_path), None if there is none; ReboundError if it does not fit."""
    side = spins_path(path)
    if not side.is_file():
        return None
    try:
        with np.load(side) as data:
            arrays = {name: np.asarray(data[name], dtype=float) for name in ("angular_velocity", "time",
                                                                              "rebound_time")}
    except (OSError, KeyError, ValueError) as err:
        raise ReboundError(f"{side}: not a readable ringlmp spin file: {err}") from None
    if arrays["angular_velocity"].ndim != 3 or not (len(arrays["angular_velocity"]) == len(arrays["time"]) ==
                                                     len(arrays["rebound_time"]) == n_snapshots):
        raise ReboundError(f"{side}: holds {len(arrays['time'])} frames of spins, {Path(path).name} {n_snapshots} "
                           "snapshots: not this archive's (move it away to read the archive without spins)")
    return arrays


def _snapshot_frame(path, sim, index: int, side: dict[str, np.ndarray] | None) -> ReboundFrame:
    if side is None:
        return frame_from_simulation(sim)
    if side["rebound_time"][index] != sim.t or side["angular_velocity"].shape[1:] != (sim.N, 3):
        raise ReboundError(f"{spins_path(path)}: its frame {index} (t = {side['rebound_time'][index]!r} s, "
                           f"{side['angular_velocity'].shape[1]} particles) is not snapshot {index} of "
                           f"{Path(path).name} (t = {sim.t!r} s, {sim.N} particles)")
    return frame_from_simulation(sim, side["angular_velocity"][index], side["time"][index])


def read(path, snapshot: int = -1) -> ReboundFrame:
    """Snapshot `snapshot` (default: the last) of a REBOUND Simulationarchive, or the simulation of a
    ``sim.save_to_file`` file, as a Hill-frame frame (spins and time from the side file if there is one)."""
    archive = _open_archive(path)
    count = len(archive)
    if not -count <= snapshot < count:
        raise ReboundError(f"{path}: no snapshot {snapshot} (it holds {count}: 0 to {count - 1}, or -1 for the last)")
    try:
        sim = archive[snapshot]
    except Exception as err:  # noqa: BLE001
        raise ReboundError(f"{path}: snapshot {snapshot} is not readable: {err}") from None
    return _snapshot_frame(path, sim, snapshot % count, _side_file(path, count))


def read_archive(path) -> list[ReboundFrame]:
    """Every snapshot of a REBOUND Simulationarchive (or the one simulation of a save_to_file file), in order."""
    archive = _open_archive(path)
    side = _side_file(path, len(archive))
    try:
        return [_snapshot_frame(path, sim, index, side) for index, sim in enumerate(archive)]
    except ReboundError:
        raise
    except Exception as err:  # noqa: BLE001
        raise ReboundError(f"{path}: a snapshot is not readable: {err}") from None


def count_snapshots(path) -> int:
    """Snapshots in a REBOUND Simulationarchive (1 for a ``save_to_file`` of one simulation)."""
    return len(_open_archive(path))


def rebound_time(time: float, box_edges: np.ndarray, omega_orbit: float) -> float:
    """The REBOUND time t >= `time` [s], closest to it, whose shear clock gives the frame's offset s = -edges[0, 1]."""
    length_x, length_y = box_edges[0, 0], box_edges[1, 1]
    rate = SHEAR_RATE * omega_orbit * length_x  # m/s of offset
    lag = (-box_edges[0, 1] - rate * time) % length_y
    if min(lag, length_y - lag) <= 1e-9 * length_y:
        return float(time)
    return float(time + lag / rate)


def to_simulation(positions, velocities, radii, masses, box_edges, time: float, omega_orbit: float,
                  gravitational_constant: float = G, self_gravity: bool = False, timestep: float | None = None):
    """A REBOUND shearing-sheet Simulation of one Hill-frame frame (SI: m, m/s, kg, s; see the module docstring).

    Sets ``integrator = "sei"``, ``boundary = "shear"``, OMEGA, cubic root boxes of the shorter in-plane side
    (L_x and L_y must be whole multiples of it), enough of them in z for the frame's box height and for every
    particle's free vertical swing (REBOUND's z is periodic), one ghost box in x and y, ``G``, gravity "tree"
    if self_gravity else "none", and dt = timestep [s] if given. Collisions are left unset (choose with
    ``sim.collision`` and ``sim.collision_resolve``). Patches whose sides are not whole multiples of one length
    raise ReboundError.
    """
    rebound = _rebound()
    edges = np.asarray(box_edges, dtype=float)
    lengths = np.array([edges[0, 0], edges[1, 1], edges[2, 2]])
    root = float(lengths[:2].min())
    counts = lengths / root
    if np.any(np.abs(counts[:2] - np.round(counts[:2])) > 1e-9):
        raise ReboundError(f"patch {lengths[0]:g} m x {lengths[1]:g} m: REBOUND's root boxes are cubes, so L_x and "
                           "L_y must be whole multiples of the shorter one")
    sim = rebound.Simulation()
    sim.G = float(gravitational_constant)
    sim.OMEGA = float(omega_orbit)
    sim.integrator = "sei"
    sim.boundary = "shear"
    sim.gravity = "tree" if self_gravity else "none"
    if timestep is not None:
        sim.dt = float(timestep)
    sim.root_size = root
    sim.N_root_x, sim.N_root_y = int(round(counts[0])), int(round(counts[1]))
    sim.N_ghost_x, sim.N_ghost_y, sim.N_ghost_z = 1, 1, 0
    for _particle in range(len(positions)):
        sim.add(m=1.0, r=1.0)
    _set_frame(sim, positions, velocities, radii, masses, edges, time)
    return sim


def _set_frame(sim, positions, velocities, radii, masses, box_edges, time: float) -> None:
    """Give the REBOUND Simulation `sim` (its N particles already added) one Hill-frame frame: particles, REBOUND
    time (rebound_time) and root boxes in z. REBOUND's sheet is periodic in z, so the box holds every particle's free
    vertical oscillation, amplitude sqrt(z^2 + (v_z / Omega)^2), else a particle swinging past +L_z/2 re-enters at
    -L_z/2."""
    positions, velocities = np.ascontiguousarray(positions, float), np.ascontiguousarray(velocities, float)
    omega_orbit = float(sim.OMEGA)
    amplitude = float(np.max(np.hypot(positions[:, 2], velocities[:, 2] / omega_orbit))) if len(positions) else 0.0
    height = box_edges[2, 2] if np.isfinite(box_edges[2, 2]) else 0.0
    sim.N_root_z = max(1, int(np.ceil(max(height, VERTICAL_MARGIN * 2 * amplitude) / sim.root_size)))
    sim.t = rebound_time(time, box_edges, omega_orbit)
    sim.set_serialized_particle_data(xyz=positions, vxvyvz=velocities, r=np.ascontiguousarray(radii, float),
                                     m=np.ascontiguousarray(masses, float))


def write(path, positions, velocities, radii, masses, box_edges, time: float, omega_orbit: float,
          gravitational_constant: float = G) -> Path:
    """Save one Hill-frame frame as a REBOUND simulation file (``sim.save_to_file``; read back with
    ``rebound.Simulation(path)`` or :func:`read`); returns the path. Spins are not written (write_archive keeps
    them)."""
    path = Path(path)
    path.unlink(missing_ok=True)  # save_to_file appends to an existing archive
    spins_path(path).unlink(missing_ok=True)  # an older archive's spins are not this file's
    sim = to_simulation(positions, velocities, radii, masses, box_edges, time, omega_orbit, gravitational_constant)
    sim.save_to_file(str(path))
    return path


def write_archive(path, trajectory, frames=None) -> Path:
    """Write a ringlmp trajectory (ringlmp.io.h5md.Trajectory; `frames` selects as Trajectory.select, default
    every frame) as a REBOUND Simulationarchive at `path`, one snapshot per frame in order, and its spins and frame
    times to the side file spins_path(path) (module docstring); returns the archive's path. The trajectory's
    /parameters timestep [s], if recorded, becomes REBOUND's dt."""
    path = Path(path)
    selected = trajectory if frames is None else trajectory.select(frames)
    side = spins_path(path)
    path.unlink(missing_ok=True)  # save_to_file appends to an existing archive
    side.unlink(missing_ok=True)
    timestep = trajectory.parameters.get("timestep")
    sim, spins, times, rebound_times = None, [], [], []
    for frame in selected:
        state = (frame.positions_hill, frame.velocities_hill, trajectory.radius, trajectory.mass,
                 frame.box_edges_hill, frame.time)
        if sim is None:
            sim = to_simulation(*state, trajectory.omega_orbit, trajectory.gravitational_constant,
                                timestep=None if timestep is None else float(timestep))
        else:
            _set_frame(sim, *state)
        sim.save_to_file(str(path))
        spins.append(frame.angular_velocities_hill)
        times.append(frame.time)
        rebound_times.append(sim.t)
    partial = side.with_name(f".{side.stem}.{os.getpid()}.npz")
    np.savez(partial, angular_velocity=np.array(spins), time=np.array(times), rebound_time=np.array(rebound_times))
    os.replace(partial, side)
    return path
