"""The run loop's operations: each one job with a trigger, composed by Simulation (as HOOMD-blue's writers and
updaters are).

The loop runs LAMMPS in chunks that end at every frame step (a multiple of run.output_interval, and the end of the
segment) and, after each chunk, lets every operation whose trigger fires act on the moment, in order: the guards,
the frame writer, the equilibrium stop, the user's operations, the checkpoint keeper, the progress report. Chunks
end only at frame steps, so no operation changes where LAMMPS stops: the trajectory stays bitwise that of the
standalone deck. A guard may also act before a chunk (`before_chunk`) and stop the run by raising.

A user's operation is a subclass of Operation added with `Simulation.add_operation(op)` before `run()`:

    class MaxHeight(Operation):
        trigger = AtFrames(every=2)              # every second frame
        def act(self, sim, moment):
            print(moment.orbits, abs(moment.state.positions[:, 2]).max())

It runs in the process that steps LAMMPS (a single-rank run; with run.ranks > 1 the ranks are other processes,
which cannot receive it: Simulation refuses it there).
"""

from __future__ import annotations

import abc
import os
import socket
import sys
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from ringlmp.engine import deck
from ringlmp.lifecycle.equilibrium_stop import EquilibriumStop
from ringlmp.lifecycle.guards import check_frame
from ringlmp.lifecycle.progress import Progress
from ringlmp.lifecycle.run_folder import STATUS_WRITES, RunFolder, RunFolderError
from ringlmp.io import h5md
from ringlmp.physics.observables import frame_observables, interval_observables
from ringlmp.physics.ring import particles_surface_density

FRAME_BYTES_PER_PARTICLE = 92  # a frame's position, velocity, angular velocity, id (float64/int64), image (int32)
FRAME_BYTES_FIXED = 4096  # its observables and HDF5 chunk records
RESTART_BYTES_PER_PARTICLE = 400  # a first checkpoint's size, bytes per particle (measured ~170 without gravity)
PARENT_POLL_S = 0.5  # s between two looks at an MPI run's parent process
RANK0_RECORD_WAIT_S = 60.0  # s the other ranks wait at most, once the parent is gone, for rank 0 to write status.json
ORPHAN_EXIT_CODE = 3


@dataclass
class Moment:
    """The run after a chunk: LAMMPS `step`, `time` [s], `orbits` done; `frame`: a frame step (then `state`, the
    particles, and `observables`, the frame's scalar observables once the frame writer computed them); `first`: a
    fresh run's starting frame (before any chunk); `ending`: the segment ends here (its target, a stop asked for,
    an early stop at equilibrium)."""
    step: int
    time: float
    orbits: float
    frame: bool
    ending: bool
    state: object | None = None
    first: bool = False
    observables: dict = field(default_factory=dict)


class Trigger(abc.ABC):
    """When an operation acts: called with the Moment, true to act (a subclass says when)."""

    @abc.abstractmethod
    def __call__(self, moment: Moment) -> bool:
        """Whether to act on `moment`."""


class AtFrames(Trigger):
    """Every `every`-th frame step (counted in output intervals from step 0), the starting frame and a segment's
    last frame."""

    def __init__(self, every: int = 1):
        if not isinstance(every, int) or every < 1:
            raise ValueError(f"AtFrames(every={every!r}): must be a whole number >= 1")
        self.every = every
        self.output_every: int | None = None  # LAMMPS steps per output interval, set when the loop starts

    def __call__(self, moment: Moment) -> bool:
        if not moment.frame:
            return False
        if self.every == 1 or moment.first or moment.ending or self.output_every is None:
            return True
        return (moment.step // self.output_every) % self.every == 0


class AfterChunks(Trigger):
    """After every chunk (not at the starting frame)."""

    def __call__(self, moment: Moment) -> bool:
        return not moment.first


class AtCheckpoints(Trigger):
    """At every checkpoint step (a multiple of run.checkpoint_interval) and wherever a segment ends."""

    def __init__(self, checkpoint_every: int):
        self.checkpoint_every = checkpoint_every

    def __call__(self, moment: Moment) -> bool:
        return not moment.first and (moment.step % self.checkpoint_every == 0 or moment.ending)


class Operation:
    """One job of the run loop. `trigger` selects the moments `act` sees; `start` runs when the loop starts (LAMMPS
    runs), `before_chunk` before each chunk (raise to stop the run there), `finish` when the segment ended cleanly.
    Every MPI rank runs every operation (they see the same frames); an operation that writes checks `sim.rank`."""

    trigger: Trigger = AtFrames()

    def start(self, sim) -> None:
        pass

    def before_chunk(self, sim, step: int) -> None:
        pass

    def act(self, sim, moment: Moment) -> None:
        pass

    def finish(self, sim) -> None:
        pass


class DiskGuard(Operation):
    """Stops before a chunk whose frame and checkpoint may not fit on the disk (a write cut short by a full disk
    leaves a damaged trajectory and LAMMPS does not notice a short restart file). Rank 0 alone writes, so it alone
    decides; under MPI its error exit makes the launcher end the other ranks."""

    def __init__(self, stop_error):
        self._stop_error = stop_error  # the exception class the run raises (SimulationError)

    def before_chunk(self, sim, step: int) -> None:
        if sim.rank != 0:
            return
        n = sim.config.physics.n_particles
        checkpoint = sim.folder.path / sim.status.get("checkpoint", "-")
        checkpoint_bytes = checkpoint.stat().st_size if checkpoint.is_file() else RESTART_BYTES_PER_PARTICLE * n
        problem = sim.folder.disk_space_problem(FRAME_BYTES_PER_PARTICLE * n + FRAME_BYTES_FIXED, checkpoint_bytes)
        if problem is not None:
            good = sim.status.get("checkpoint")
            kept = f"its checkpoint {good} is kept" if good else "no checkpoint was written yet"
            raise self._stop_error(f"stopped {sim.folder.path} at step {step} ({sim.plan.schedule.orbits(step):.4g} "
                                   f"orbits): {problem}; {kept}: free space and resume with `ringlmp run --resume "
                                   f"{sim.folder.path}`")


class BlowUpGuard(Operation):
    """Checks every frame for a blow-up before anything of it is written (ringlmp.lifecycle.guards.check_frame:
    every rank, the same data, the same verdict); raises guards.BlowUp."""

    def act(self, sim, moment: Moment) -> None:
        check_frame(moment.state, sim.config, sim.status["reference_energy"])


class FrameWriter(Operation):
    """Computes a frame's observables (every rank: the equilibrium stop reads them) and appends the frame to the
    trajectory (rank 0), but not the frames a resume kept as written (steps up to `intact_through`)."""

    def __init__(self, intact_through: int | None):
        self.intact_through = intact_through

    def act(self, sim, moment: Moment) -> None:
        state = moment.state
        moment.observables = frame_observables(state.positions, state.velocities, state.spins, state.masses,
                                               state.radii, sim.config.physics.omega_orbit)
        if sim.rank != 0 or (self.intact_through is not None and state.step <= self.intact_through):
            return
        observables = {**moment.observables, **self._interval_observables(sim, state)}
        fields = {"position": state.positions, "velocity": state.velocities, "angular_velocity": state.spins,
                  "id": state.ids, "image": state.images, "box/edges": state.box_edges}
        h5md.append_frame(sim.folder.trajectory, state.step, state.time, fields, observables)

    @staticmethod
    def _interval_observables(sim, state) -> dict[str, np.ndarray]:
        """Pressure tensor parts and viscosities averaged over the output interval that ended at this frame (fix
        ring/stress; NaN for the first frame); {} with run.viscosity = false (the writer fills NaN)."""
        if not sim.config.run.viscosity:
            return {}
        vector = [sim.lmp.extract_fix(deck.STRESS_FIX_ID, 0, 1, index) for index in range(deck.STRESS_VECTOR_LENGTH)]
        area = float(np.prod(sim.config.physics.patch_size))
        return interval_observables(deck.stress_means(vector), area, sim.config.physics.omega_orbit,
                                    particles_surface_density(state.masses, area))


class EquilibriumWatch(Operation):
    """run.stop_after_equilibrium: ends the segment once the kinetic energy has been in equilibrium for the margin
    (equilibrium_stop.EquilibriumStop on the frames' kinetic energy per mass); `record` then holds the stop's record."""

    def __init__(self, margin_orbits: float, omega_orbit: float, times=(), energies=()):
        self._stop = EquilibriumStop(margin_orbits, omega_orbit, times, energies)
        self.record: dict | None = None

    def act(self, sim, moment: Moment) -> None:
        if self.record is None:
            self.record = self._stop.add(moment.time, moment.observables["kinetic_energy_per_mass"])
            if self.record is not None:
                moment.ending = True


class CheckpointKeeper(Operation):
    """At checkpoint steps and at a segment's end: the restart file (the deck's `restart` writes those at
    checkpoint steps; here the others), kept by the run folder (fsync, rename, status, prune) on rank 0."""

    def __init__(self, checkpoint_every: int, retained_every: int):
        self.trigger = AtCheckpoints(checkpoint_every)
        self.checkpoint_every, self.retained_every = checkpoint_every, retained_every

    def act(self, sim, moment: Moment) -> None:
        if moment.step % self.checkpoint_every != 0:
            sim.command(f'write_restart "{sim.folder.checkpoint(moment.step, partial=True)}"')
        if sim.rank == 0:
            sim.folder.keep_checkpoint(moment.step, self.retained_every, sim.status)


class ProgressReport(Operation):
    """A progress bar over orbits on stderr (rank 0; orbits done, rate, ETA)."""

    trigger = AfterChunks()

    def __init__(self, total_orbits: float, start_orbits: float, enabled: bool):
        self._total, self._start, self._enabled = total_orbits, start_orbits, enabled
        self._bar: Progress | None = None

    def start(self, sim) -> None:
        self._bar = Progress(total_orbits=self._total, start_orbits=self._start, enabled=self._enabled)

    def act(self, sim, moment: Moment) -> None:
        self._bar.update(moment.orbits)

    def finish(self, sim) -> None:
        if self._bar is not None:
            self._bar.close()


class SnapshotWriter(Operation):
    """snapshot.png of a segment's last frame (rank 0), titled with the run's time and physics; written to a
    temporary name and renamed: never a half-written file."""

    trigger = AfterChunks()  # acts when the segment ends

    def finish(self, sim) -> None:
        if sim.rank != 0:
            return
        from ringlmp.analysis.figures import plot_trajectory_frame
        trajectory = h5md.Trajectory(sim.folder.trajectory)
        path = sim.folder.snapshot_file
        tmp = path.with_name(f".{path.stem}.{os.getpid()}.png")
        plot_trajectory_frame(trajectory, trajectory[trajectory.n_frames - 1], tmp)  # title from its config_toml
        os.replace(tmp, path)


def process_alive(pid: int) -> bool:
    """Whether process `pid` runs on this host (a zombie, killed but not yet reaped, does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's: alive
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return True  # no /proc: the signal's answer stands
    return state not in ("Z", "X")


class OrphanGuard:
    """Ends an MPI rank within seconds of its parent's death (the ringlmp process that launched the ranks and holds
    the folder's lock): an orphan must not write the folder, and a rank waiting in a collective for a dead rank
    would wait forever. Not a loop operation: a rank inside a LAMMPS collective never returns to the loop, so it
    watches from a thread of its own, started before LAMMPS (`start`)."""

    def __init__(self, parent: int, rank: int, run_dir: Path):
        self.parent, self.rank, self.folder = parent, rank, RunFolder(run_dir)

    def start(self) -> None:
        threading.Thread(target=self.watch, daemon=True, name="ringlmp-parent-watch").start()

    def watch(self) -> None:
        """Poll the parent every PARENT_POLL_S; once it is gone, end this process at once (os._exit: a rank inside
        a LAMMPS collective never returns to Python), rank 0 recording why in status.json first. A frame or
        checkpoint cut short is what a resume repairs."""
        while process_alive(self.parent):
            time.sleep(PARENT_POLL_S)
        if self.rank != 0:
            self.wait_for_rank0_record()  # the first rank to exit makes hydra kill the others
            os._exit(ORPHAN_EXIT_CODE)
        STATUS_WRITES.acquire()  # kept till os._exit: no status write of the main thread replaces this record
        try:
            step = self.folder.read_status().get("step", 0)
        except RunFolderError:
            step = 0
        reason = (f"the ringlmp process that started this MPI run (pid {self.parent}) is gone: stopped after step "
                  f"{step}; resume with `ringlmp run --resume {self.folder.path}`")
        try:
            self.folder.record_failure({}, "failed", reason, time.time())  # over what is on disk; best effort
        finally:
            print(f"ringlmp: error: {reason}", file=sys.stderr, flush=True)
            os._exit(ORPHAN_EXIT_CODE)

    def wait_for_rank0_record(self) -> None:
        """Return once status.json records rank 0's reason (state "failed"), or after RANK0_RECORD_WAIT_S if rank 0
        never writes it (itself killed or hung)."""
        deadline = time.monotonic() + RANK0_RECORD_WAIT_S
        while time.monotonic() < deadline:
            try:
                if self.folder.read_status().get("state") == "failed":
                    return
            except RunFolderError:
                pass  # torn by an in-place write (a full disk's fallback): look again
            time.sleep(PARENT_POLL_S)

    @classmethod
    def for_this_rank(cls, run_dir: Path, parent_env: str, host_env: str) -> "OrphanGuard | None":
        """The guard of this rank if its parent (pid in $parent_env) runs on this host ($host_env); None on another
        node, where the pid means nothing and the launcher ends the ranks once this node's are gone."""
        parent, host = os.environ.get(parent_env), os.environ.get(host_env)
        if not parent or host != socket.gethostname():
            return None
        return cls(int(parent), int(os.environ.get("PMI_RANK", "0")), run_dir)
