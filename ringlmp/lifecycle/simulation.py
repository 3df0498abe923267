"""One ring-patch run: owns its plan, its run folder and its LAMMPS instance; `run()` advances it.

The driver runs exactly the deck `ringlmp render` writes (less its dump and final `run`), in chunks that end at
every output and checkpoint step. Chunks after the first use `run N start S stop E pre no post no`, so LAMMPS is
not re-initialised between them and fix deform sees one continuous run: the trajectory is bitwise that of
`lmp -in in.lmp`. Checkpoints are LAMMPS restart files; status.json names the last good one, so a killed run
resumes from it with no lost or duplicated frames. Every frame is checked for a blow-up before its checkpoint is
kept. The folder's rules (one writer, no silent overwrite, resume checks) live in ringlmp.lifecycle.run_folder.
"""

from __future__ import annotations

import math
import os
import pickle
import socket
import subprocess
import sys
import time
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ringlmp.engine import deck
from ringlmp._version import __version__
from ringlmp.config import Config, ConfigError, run_end_step
from ringlmp.model.contacts import contact_commands
from ringlmp.model.initial_state import initial_particles
from ringlmp.engine.memory import memory_problem
from ringlmp.io import h5md
from ringlmp.io.h5md import TrajectoryError
from ringlmp.engine.launcher import launch_command, ranks_on_this_node
from ringlmp.physics.constants import G
from ringlmp.physics.hill import (hill_box_edges, lammps_to_hill, lammps_to_hill_images, lattice_steps,
                                  nearest_image_counts, wrap_into_patch)
from ringlmp.physics.ring import particles_surface_density, toomre_wavelength
from ringlmp.lifecycle.parked_run import expand as expand_parked_checkpoint
from ringlmp.model.plan import RunPlan, make_plan
from ringlmp.lifecycle.progress import Progress
from ringlmp.lifecycle.run_folder import (CONFIG_NAME, LOG_NAME, SNAPSHOT_NAME, STATUS_NAME, TRAJECTORY_NAME, FolderLock,
                                RunFolderError, checkpoint_step, clear_run_files, kept_checkpoints, newest_checkpoint,
                                read_status,
                                refuse_overwrite, resumed_config, write_json_atomic,
                                write_json_in_place, disk_space_problem)
from ringlmp.model.statepoint import statepoint_id
from ringlmp.lifecycle.guards import BlowUp, EquilibriumStop, check_frame, reference_energy, stale_stop, still_stopped

WORKER_ENV = "RINGLMP_MPI_WORKER"
PLAN_NAME = ".plan.pickle"
FRAME_BYTES_PER_PARTICLE = 92  # a frame's position, velocity, angular velocity, id (float64/int64), image (int32)
FRAME_BYTES_FIXED = 4096  # its observables and HDF5 chunk records
CHECKPOINT_POSITION_TOLERANCE = 1e-6  # m, a checkpoint's positions against the frame written at its step
PARENT_ENV = "RINGLMP_MPI_PARENT"  # pid of the process that launched mpiexec and holds the folder's lock
PARENT_HOST_ENV = "RINGLMP_MPI_PARENT_HOST"  # the host it runs on (its pid means nothing on another node)
RESTART_BYTES_PER_PARTICLE = 400  # a first checkpoint's size, bytes per particle (measured ~170 without gravity)


@dataclass(frozen=True)
class ResumePoint:
    """Where a segment starts: from `checkpoint` (a file name in the run folder; None: from the rendered initial
    state at step 0), keeping the trajectory's frames up to step `intact_through` as written (None: the frames up to
    the checkpoint; -1: none). Decided once per segment by the process that holds the folder's lock, before any
    rank starts: ranks that each read the folder race rank 0's repairs of it (one resumed from a checkpoint while
    the other read the initial state, and both waited forever)."""
    checkpoint: str | None
    intact_through: int | None

    def worker_arguments(self) -> list[str]:
        """The point as ringlmp.lifecycle.mpi_worker's options."""
        return ([f"--checkpoint={self.checkpoint}"] if self.checkpoint else []) + \
            ([f"--intact-through={self.intact_through}"] if self.intact_through is not None else [])


FRESH_START = ResumePoint(None, None)


class Stopped(KeyboardInterrupt):
    """The run stopped on request (Simulation.request_stop, e.g. SIGTERM) after its current chunk: status "killed"."""


class SimulationError(RuntimeError):
    """A run failed (lost atoms, a blow-up, a LAMMPS error) or cannot be resumed."""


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


class Simulation:
    """A ring patch simulated by LAMMPS, written to `out_dir`.

    config: physics and run control (with resume=True: only its run control is used, the physics must match);
    out_dir: the run folder; resume: continue the run in out_dir from its last checkpoint; force: replace a run
    already in out_dir (otherwise refused); progress: a progress bar on stderr.

    ``sim.run()`` advances to run.orbits, ``sim.run(to_orbits=x)`` to x orbits in all and ``sim.run(more_orbits=y)``
    by y more orbits, in the same LAMMPS instance;
    ``sim.state()`` gives the particles; ``with Simulation(...) as sim:`` closes LAMMPS and frees the folder.
    """

    def __init__(self, config: Config | None = None, out_dir: str | Path = "ringlmp-run", *, resume: bool = False,
                 force: bool = False, progress: bool = True, plan: RunPlan | None = None,
                 start: ResumePoint | None = None):
        self.out_dir = Path(out_dir).resolve()
        self.show_progress = progress
        self.worker = os.environ.get(WORKER_ENV) == "1"
        self._lock = FolderLock(self.out_dir)
        self.lmp = None
        self.rank = int(os.environ.get("PMI_RANK", "0"))
        self._stop_reason: str | None = None
        self._equilibrium: EquilibriumStop | None = None  # run.stop_after_equilibrium's watch, set at start
        self._equilibrium_stop: dict | None = None  # its stop record once it says stop
        self._past_stop = False  # this run goes on past an earlier early stop: no watch
        self._mpiexec: subprocess.Popen | None = None
        self._closed = False  # close() ends the Simulation: its lock is gone, so it may not write again
        self._previous_images: np.ndarray | None = None  # the last state's image counts (LAMMPS keeps them modulo)
        self._given_start: ResumePoint | None = None  # an MPI worker's start, decided by its parent
        if plan is not None:  # an MPI worker: the parent checked the folder, owns its lock and says where to start
            self.plan, self.config, self.resume = plan, plan.config, True
            self._given_start = start or FRESH_START
            return
        if not resume and config is not None:  # before the lock would make the folder
            problem = memory_problem(config.physics.n_particles, ranks_on_this_node(config.run.launcher, config.run.ranks))
            if problem is not None:
                raise ConfigError(f"patch: {problem}; make the patch smaller (patch.size_lambda, patch.size_m) or "
                                  "run on a machine with more memory")
        if resume and not (self.out_dir / CONFIG_NAME).is_file():  # before the lock would make the folder
            raise RunFolderError(f"cannot resume: {self.out_dir / CONFIG_NAME} does not exist (no run was started in "
                                 f"{self.out_dir})")
        if not self.worker:
            self._lock.acquire()
        try:
            if resume:
                config = resumed_config(self.out_dir, config)
            elif config is None:
                raise ConfigError("Simulation needs a config (or resume=True with an existing run folder)")
            elif force:
                clear_run_files(self.out_dir)
            else:
                refuse_overwrite(self.out_dir, config.to_toml())
            self.config = config
            self.plan = make_plan(config)
        except Exception:
            self._lock.release()
            raise
        self.resume = resume

    # ---- lifetime ----------------------------------------------------------------------------------------------
    def __enter__(self) -> "Simulation":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        """Close LAMMPS and free the run folder; the Simulation cannot run again (open a new one to resume)."""
        self._closed = True
        if self.lmp is not None:
            self.lmp.close()
            self.lmp = None
        self._lock.release()

    def _refuse_if_closed(self) -> None:
        if self._closed:
            raise RuntimeError(f"this Simulation of {self.out_dir} is closed (its folder lock is released): "
                               f"open Simulation(None, {str(self.out_dir)!r}, resume=True) to go on")

    def request_stop(self, reason: str) -> None:
        """Stop after the current chunk (frame, checkpoint and status written), raising Stopped; safe to call from
        a signal handler. A multi-rank run passes the request on to its launcher (mpiexec, srun) as SIGTERM."""
        self._stop_reason = reason
        if self._mpiexec is not None and self._mpiexec.poll() is None:
            self._mpiexec.terminate()

    @property
    def trajectory_path(self) -> Path:
        return self.out_dir / TRAJECTORY_NAME

    # ---- files -------------------------------------------------------------------------------------------------
    def render(self) -> Path:
        """Write config.toml, initial.data and the standalone deck in.lmp into out_dir; return the deck's path."""
        return render_folder(self.plan, self.out_dir)

    def _parameters(self, masses: np.ndarray) -> dict:
        """/parameters of the trajectory; N, Sigma and lambda_c from the particles' masses [kg] (a start read from
        a file need not hold the config's N)."""
        physics, steps = self.config.physics, self.plan.schedule
        sigma = particles_surface_density(masses, physics.patch_size[0] * physics.patch_size[1])
        return {"omega_orbit": physics.omega_orbit, "surface_density": sigma,
                "toomre_wavelength": toomre_wavelength(sigma, physics.omega_orbit, G),
                "patch_size": np.array([*physics.patch_size, self.plan.box_height]), "n_particles": len(masses),
                "timestep": steps.lammps_dt, "contact_timestep": steps.contact_dt, "G": G, "k_n": physics.k_n,
                "respa_inner": self.plan.respa_inner, **physics.size_parameters()}  # size fields only if polydisperse

    # ---- LAMMPS ------------------------------------------------------------------------------------------------
    def _required_styles(self):
        from ringlmp.engine.runtime import CORE_STYLES
        styles = list(CORE_STYLES) + [("fix", "hill")]
        contact = contact_commands(self.config, self.plan.respa_inner, self.plan.contact)
        styles += [("pair", style) for style in contact.styles]
        if self.config.physics.gravity.enabled:
            styles += [("pair", "coul/long"), ("kspace", "pppm")]
        return tuple(styles)

    def _start_lammps(self, restart_file: str | None) -> None:
        from ringlmp.engine.runtime import new_lammps
        self.lmp = new_lammps(["-log", "none", "-screen", "none"], required_styles=self._required_styles())
        self.rank = self.lmp.extract_setting("world_rank")
        world = self.lmp.extract_setting("world_size")
        if self.worker and world != self.config.run.ranks:  # e.g. srun without PMI: ranks that each write alone
            raise SimulationError(f"run.launcher = {self.config.run.launcher!r} started ranks that are not one MPI job "
                                  f"of run.ranks = {self.config.run.ranks} (this one is in a job of {world}); with a "
                                  "site's srun, pass --mpi=pmi2")
        self._execute(f'log "{self.out_dir / LOG_NAME}"' + (" append" if restart_file else ""))
        self._execute(deck.render_deck(self.plan, standalone=False, restart_file=restart_file,
                                       directory=self.out_dir))
        if self.plan.gravity is not None:
            self._execute(f"print \"ringlmp: {' | '.join(self.plan.gravity.describe())} | gravity rRESPA: "
                          f"{self.plan.respa_inner} contact steps per gravity step\"")

    def _execute(self, text: str) -> None:
        try:
            self.lmp.commands_string(text)
        except Exception as err:  # the lammps module raises plain Exception with LAMMPS's message
            message = str(err).strip()
            if "lost atoms" in message.lower():
                raise SimulationError(f"atoms lost in {self.out_dir}: {message} — particles left the box "
                                      "(vertical escape or too large a timestep); see log.lammps") from None
            raise SimulationError(f"LAMMPS failed in {self.out_dir}: {message}") from None

    def _gather(self, name: str, count: int) -> np.ndarray:
        """Per-atom double property `name` of all atoms, sorted by id: (N, count), or (N,) for count 1 (collective:
        every rank gets every atom)."""
        values = np.array(np.ctypeslib.as_array(self.lmp.gather_atoms(name, 1, count)), dtype=float)
        return values.reshape(self.lmp.get_natoms(), count) if count > 1 else values

    def state(self) -> State:
        """The particles now (collective under MPI); starts LAMMPS (or resumes the folder's run) if needed."""
        self._refuse_if_closed()
        self._ensure_started()
        boxlo, boxhi, xy, _yz, _xz, _periodicity, _changed = self.lmp.extract_box()
        lengths = [hi - lo for lo, hi in zip(boxlo, boxhi)]
        edges = hill_box_edges(lengths[0], lengths[1], lengths[2], xy)
        positions_lammps_hill = lammps_to_hill(self._gather("x", 3))
        positions, velocities = wrap_into_patch(positions_lammps_hill, lammps_to_hill(self._gather("v", 3)), edges,
                                                self.config.physics.omega_orbit)
        step = int(self.lmp.extract_global("ntimestep"))
        return State(positions=positions, velocities=velocities, spins=lammps_to_hill(self._gather("omega", 3)),
                     radii=self._gather("radius", 1), masses=self._gather("rmass", 1),
                     ids=np.arange(1, self.lmp.get_natoms() + 1, dtype=np.int64), box_edges=edges,
                     time=self.plan.schedule.time(step), step=step, orbits=self.plan.schedule.orbits(step),
                     images=self._image_counts(positions_lammps_hill, positions, edges))

    def _image_counts(self, positions_lammps_hill: np.ndarray, positions: np.ndarray, edges: np.ndarray):
        """Hill image counts of the particles (collective): LAMMPS's image flags in Hill axes plus the lattice steps
        wrap_into_patch took from LAMMPS's positions (m) to the written ones; LAMMPS keeps each flag modulo
        2**IMGBITS, so each count is taken nearest to the previous state's (or, after a resume, to the count the
        trajectory recorded at the checkpoint's step; not if that holds other particles: another run's checkpoint,
        which the resume then refuses)."""
        flags = np.ctypeslib.as_array(self.lmp.gather_atoms("image", 0, 3)).reshape(-1, 3)
        counts = lammps_to_hill_images(flags) + lattice_steps(positions, positions_lammps_hill, edges)
        if self._previous_images is not None and self._previous_images.shape == counts.shape:
            counts = nearest_image_counts(counts, self._previous_images, 2 ** self.lmp.extract_setting("IMGBITS"))
        self._previous_images = counts
        return counts

    @property
    def orbits_done(self) -> float:
        """Orbits simulated so far."""
        return self.plan.schedule.orbits(self.lammps_step)

    # ---- running -----------------------------------------------------------------------------------------------
    def run(self, *, to_orbits: float | None = None, more_orbits: float | None = None, **removed) -> "Simulation":
        """Advance to run.orbits (no argument), to `to_orbits` orbits in all, or by `more_orbits` more orbits
        (rounded to whole LAMMPS steps); write frames and checkpoints; return self. "orbits" means a run's total
        length everywhere (run.orbits, `ringlmp run --orbits`); `more_orbits` is the one increment.

        A run already at (or past) the target changes nothing and says so on stderr. With run.ranks > 1 the advance
        runs under mpiexec (each call resumes from the checkpoint the previous one wrote)."""
        self._refuse_if_closed()
        if "orbits" in removed:
            raise TypeError("Simulation.run(orbits=x) is gone (it added x orbits): say run(more_orbits=x) for x more "
                            "orbits or run(to_orbits=x) for x orbits in all")
        if removed:
            raise TypeError(f"Simulation.run() got unexpected arguments {sorted(removed)}")
        if to_orbits is not None and more_orbits is not None:
            raise ConfigError("give run(to_orbits=) or run(more_orbits=), not both")
        for name, value in (("to_orbits", to_orbits), ("more_orbits", more_orbits)):
            if value is not None and not (isinstance(value, (int, float)) and math.isfinite(value) and value > 0):
                raise ConfigError(f"{name} = {value!r}: must be a positive number of orbits")
        steps = self.plan.schedule
        done = self.lammps_step
        stopped = self._stopped_at_equilibrium()
        if to_orbits is None and more_orbits is None and still_stopped(stopped, self.config.run):
            if self.rank == 0:
                print(f"ringlmp: {self.out_dir} stopped at {stopped['orbits']:.4g} orbits, "
                      f"{stopped['margin_orbits']:g} after its equilibrium start at "
                      f"{stopped['equilibrium_orbits']:.4g} (run.stop_after_equilibrium); nothing to do, nothing "
                      f"changed (ask for more than {stopped['orbits_asked']:g} orbits to extend it)", file=sys.stderr)
            return self
        asked = self.config.run.orbits if to_orbits is None else to_orbits
        if stopped and (more_orbits is not None or asked > float(stopped.get("orbits_asked", 0.0))):
            self._past_stop = True  # extending a run that stopped early: it runs to its new end
        if more_orbits is not None:
            target = done + steps.steps_for(more_orbits)
        elif to_orbits is not None:
            target = run_end_step(to_orbits, self.config.run.output_interval, steps.lammps_steps_per_orbit)
        else:
            target = steps.n_lammps_steps
        if target <= done:
            if self.rank == 0:
                print(f"ringlmp: {self.out_dir} is already at {steps.orbits(done):.4g} orbits (asked for "
                      f"{steps.orbits(target):.4g}); nothing to do, nothing changed", file=sys.stderr)
            return self
        return self.run_to_step(target)

    def _stopped_at_equilibrium(self) -> dict | None:
        """status.json's record of an early stop at equilibrium (None if the run never stopped so)."""
        if self.lmp is not None:
            return self._status.get("stopped_at_equilibrium")
        try:
            return read_status(self.out_dir).get("stopped_at_equilibrium")
        except RunFolderError:
            return None

    @property
    def lammps_step(self) -> int:
        """LAMMPS steps done so far (from LAMMPS if it runs, else from status.json, else the newest checkpoint's)."""
        if self.lmp is not None:
            return int(self.lmp.extract_global("ntimestep"))
        status = read_status(self.out_dir)
        if status.get("step") is not None:
            return int(status["step"])
        newest = newest_checkpoint(self.out_dir) if self.resume else None
        return checkpoint_step(newest) if newest is not None else 0

    def run_to_step(self, target_step: int) -> "Simulation":
        """Advance until LAMMPS step `target_step` (see run)."""
        self._refuse_if_closed()
        if self.resume and not self.worker and self.lmp is None:
            expand_parked_checkpoint(self.out_dir)  # a parked folder (committed resume state) goes on from it
            self._set_aside_unreadable_checkpoints()
        if self.config.run.ranks > 1 and not self.worker:
            return self._run_under_mpiexec(target_step)
        try:
            self._ensure_started()
            self._advance(target_step)
        except BaseException as err:
            self._record_failure(err)
            raise
        return self

    def _ensure_started(self) -> None:
        if self.lmp is not None:
            return
        start = self._given_start or (self._resume_point() if self.resume else FRESH_START)
        checkpoint = start.checkpoint
        self._intact_through = start.intact_through  # the last frame a resume keeps (those up to it stay as written)
        keeps_frames = self._intact_through is not None and self._intact_through >= 0
        if checkpoint is None:
            if self.rank == 0:
                self.render()
                if not keeps_frames:
                    self._set_aside_trajectory()
        self._start_lammps(checkpoint)
        self._segment_start = int(self.lmp.extract_global("ntimestep"))
        # every rank, before the first state's collective gathers (rank 0 touches the trajectory only after them)
        self._previous_images = (None if checkpoint is None else
                                 h5md.recorded_images(self.trajectory_path, self._segment_start))
        self._status = {**read_status(self.out_dir), "pid": os.getpid()}  # every rank: the same reference energy
        self._status.pop("error", None)
        self._status["statepoint"] = statepoint_id(self.config)  # resumed_config has checked it against the run's
        if checkpoint is None:
            state = self.state()
            self._status["reference_energy"] = reference_energy(state, self.config)
            if self.rank == 0:
                if keeps_frames:
                    self._prepare_trajectory(state)
                else:
                    h5md.create(self.trajectory_path, state.radii, state.masses, self._parameters(state.masses),
                                self.config.to_toml(), creator_version=__version__, images=True)
                    self._record_recomputed(state)
            self._equilibrium = self._equilibrium_watch(((), ()))
            try:
                self._write_frame(state)
            except BlowUp as err:
                raise SimulationError(f"the starting state of {self.out_dir} is not physical: {err}") from None
        else:
            state = self.state()
            self._status.setdefault("reference_energy", reference_energy(state, self.config))
            if self.rank == 0:
                self._refuse_a_foreign_checkpoint(state, checkpoint)
                self._prepare_trajectory(state)
            if self.config.run.stop_after_equilibrium is not False and not self._past_stop:
                self._equilibrium = self._equilibrium_watch(self._kept_energy_history(state.step))
        if self.rank == 0:
            (self.out_dir / CONFIG_NAME).write_text(self.config.to_toml())

    def _equilibrium_watch(self, history) -> EquilibriumStop | None:
        """run.stop_after_equilibrium's watch holding `history` ((times [s], energies [J kg^-1]) of the frames so
        far); None if off or if the run goes on past an earlier early stop."""
        margin = self.config.run.stop_after_equilibrium
        if margin is False or self._past_stop:
            return None
        return EquilibriumStop(margin, self.config.physics.omega_orbit, *history)

    def _kept_energy_history(self, step: int):
        """(times [s], energies [J kg^-1]) of the frames up to `step` the resumed trajectory kept (or was rebuilt
        with), read by every rank after rank 0 has kept it: the collective gather is the barrier (rank 0 enters it
        only after _prepare_trajectory). Every rank then decides alike, as for check_frame: same frames, same code."""
        self._gather("id", 1)
        times, energies = h5md.energy_history(self.trajectory_path, step)
        if len(times) == 0 and self.rank == 0:
            print(f"ringlmp: {self.trajectory_path} holds no kinetic energies before step {step}: the equilibrium "
                  "watch starts from the resumed frames only", file=sys.stderr)
        return times, energies

    def _set_aside_trajectory(self) -> None:
        """A run that starts from step 0 keeps a trajectory already there with no intact frame (a resume that found
        no checkpoint and an unreadable file) as trajectory.before-restart-<n>.h5: nothing written is lost."""
        if not self.trajectory_path.exists():
            return
        n = 0
        while (aside := self.out_dir / f"trajectory.before-restart-{n}.h5").exists():
            n += 1
        os.replace(self.trajectory_path, aside)
        print(f"ringlmp: {self.out_dir} has no checkpoint to resume from: starting at step 0, its trajectory kept as "
              f"{aside.name}", file=sys.stderr)

    def _set_aside_unreadable_checkpoints(self) -> None:
        """Remove leftover .partial checkpoints. Without a status.json naming the checkpoint (it was lost), the newest
        checkpoint may be one a crash or a full disk cut short: rename each that LAMMPS cannot read, newest first, to <name>.unreadable until one reads,
        so the run (every rank alike) resumes from the newest good one and nothing is deleted."""
        from ringlmp.engine.runtime import restart_problem
        for partial in self.out_dir.glob(deck.checkpoint_name("*", partial=True)):
            partial.unlink()  # a write a kill cut short (or finished but never named): never resumed from
        if read_status(self.out_dir).get("checkpoint"):
            return
        while (newest := newest_checkpoint(self.out_dir)) is not None:
            problem = restart_problem(newest)
            if problem is None:
                return
            aside = newest.with_name(f"{newest.name}.unreadable")
            os.replace(newest, aside)
            print(f"ringlmp: {newest} cannot be read ({problem}); kept as {aside.name}, trying the one before",
                  file=sys.stderr)

    def _resume_point(self) -> ResumePoint:
        """Where a resume starts: status.json's checkpoint, else the newest in the folder; if the trajectory lost
        frames past an older step (a cut, a crash mid-write), the newest kept checkpoint at or before its last intact
        frame, so every lost frame is recomputed; from step 0 if there is no checkpoint or none early enough."""
        status = read_status(self.out_dir)
        name = status.get("checkpoint")
        if name and not (self.out_dir / name).is_file():
            raise SimulationError(f"cannot resume {self.out_dir}: its checkpoint {name} is missing")
        if not name:
            newest = newest_checkpoint(self.out_dir)
            name = newest.name if newest is not None else None
        steps = h5md.frame_steps(self.trajectory_path)  # None: no trajectory (a parked run): frames are not sought
        intact_through = None if steps is None else int(steps[-1]) if len(steps) else -1
        if steps is None or (name is not None and checkpoint_step(Path(name)) <= intact_through):
            return ResumePoint(name, intact_through)
        early = [path for path in kept_checkpoints(self.out_dir) if checkpoint_step(path) <= intact_through]
        return ResumePoint(early[-1].name if early else None, intact_through)  # kept_checkpoints: in step order

    def _refuse_a_foreign_checkpoint(self, state: State, checkpoint: str) -> None:
        """SimulationError before the trajectory is touched if the checkpoint is not this run's: its step is not the
        one its name says, or its particles are not those the trajectory recorded at that step (another run's
        checkpoint copied in). Positions are compared to 1e-6 m: the frame was written from this very state."""
        named = checkpoint_step(Path(checkpoint))
        refusal = f"cannot resume {self.out_dir} from {checkpoint}"
        keep = "nothing was changed; move that checkpoint away to resume from an older one"
        if named is not None and named != state.step:
            raise SimulationError(f"{refusal}: it holds step {state.step}, not {named}; {keep}")
        try:
            recorded = h5md.Trajectory(self.trajectory_path)
            steps, n_recorded = recorded.steps, len(recorded.radius)
        except (OSError, KeyError, ValueError, TrajectoryError):
            return  # no readable record to compare with: the trajectory is rebuilt from the checkpoint
        if n_recorded != len(state.radii):
            raise SimulationError(f"{refusal}: it holds {len(state.radii)} particles, the trajectory "
                                  f"{n_recorded}; {keep}")
        at_step = np.flatnonzero(steps == state.step)
        if len(at_step):
            offset = np.max(np.abs(recorded[int(at_step[-1])].positions_hill - state.positions))
            if offset > CHECKPOINT_POSITION_TOLERANCE:
                raise SimulationError(f"{refusal}: its particles are up to {offset:.3g} m from the trajectory's "
                                      f"frame at step {state.step} (another run's checkpoint?); {keep}")

    def _prepare_trajectory(self, state: State) -> None:
        """Keep the trajectory's intact frames (a crash's half-written one goes); copy them into a fresh file if the
        crash left the file cut short or open. Frames past the last intact one that the run had written (status.json's
        progress) are recorded as recomputed from this state's checkpoint (h5md.mark_recomputed)."""
        # the intact frames a resume found (the checkpoint lies at or before the last), else those up to the checkpoint
        through = state.step if self._intact_through is None else self._intact_through
        path = self.trajectory_path
        reason = None if path.is_file() else "missing"
        if reason is None and h5md.needs_salvage(path):
            reason = "cut short or left open by a crash"
        if reason is None:
            try:
                h5md.truncate_after(path, through)
            except (OSError, KeyError, ValueError, TrajectoryError) as err:
                reason = f"damaged ({str(err).splitlines()[0]})"
        if reason is not None:
            kept = h5md.rebuild(path, through, state.radii, state.masses, self._parameters(state.masses),
                                self.config.to_toml(), creator_version=__version__)
            unread = f"; {kept.unreadable} could not be read" if kept.unreadable else ""
            print(f"ringlmp: {path} was {reason}; kept aside as {kept.damaged.name}, rebuilt with its "
                  f"{kept.frames} intact frames{unread}", file=sys.stderr)
        self._record_recomputed(state)

    def _record_recomputed(self, state: State) -> None:
        """On a resume that lost frames (status.json's progress lies past the last intact frame), record in the
        trajectory that the frames after it are recomputed from the state at `state.step` (h5md.mark_recomputed)."""
        progress = self._status.get("step")
        if self._intact_through is None or progress is None or int(progress) <= self._intact_through:
            return
        h5md.mark_recomputed(self.trajectory_path, self._intact_through + 1, int(progress), state.step)
        print(f"ringlmp: {self.trajectory_path} lost its frames after step {self._intact_through}: recomputing "
              f"them from step {state.step} (recorded in /particles/ring attrs 'recomputed')", file=sys.stderr)

    def _write_frame(self, state: State) -> None:
        """Check the frame for a blow-up (every rank, same data: they agree), then append it (rank 0)."""
        check_frame(state, self.config, self._status["reference_energy"])
        observables = h5md.frame_observables(state.positions, state.velocities, state.spins, state.masses,
                                             state.radii, self.config.physics.omega_orbit)
        if self._equilibrium is not None:  # every rank: the same frames, the same decision
            self._equilibrium_stop = self._equilibrium.add(state.time, observables["kinetic_energy_per_mass"])
        if self.rank != 0 or (self._intact_through is not None and state.step <= self._intact_through):
            return  # a resume recomputing up to the frames it kept: those stay as written
        observables.update(self._interval_observables(state))
        fields = {"position": state.positions, "velocity": state.velocities, "angular_velocity": state.spins,
                  "id": state.ids, "image": state.images, "box/edges": state.box_edges}
        h5md.append_frame(self.trajectory_path, state.step, state.time, fields, observables)

    def _interval_observables(self, state: State) -> dict[str, np.ndarray]:
        """Pressure tensor parts and viscosities averaged over the output interval that ended at this frame (fix
        ring/stress; NaN for the first frame); {} with run.viscosity = false (the writer fills NaN)."""
        if not self.config.run.viscosity:
            return {}
        vector = [self.lmp.extract_fix(deck.STRESS_FIX_ID, 0, 1, index) for index in range(deck.STRESS_VECTOR_LENGTH)]
        area = float(np.prod(self.config.physics.patch_size))
        return h5md.interval_observables(deck.stress_means(vector), area, self.config.physics.omega_orbit,
                                         particles_surface_density(state.masses, area))

    def _advance(self, target_step: int) -> None:
        steps = self.plan.schedule
        out_every, ckpt_every = steps.output_every, steps.checkpoint_every
        step = int(self.lmp.extract_global("ntimestep"))
        if target_step <= step:
            return
        stop = max(target_step, steps.n_lammps_steps, self._segment_start + 1)
        self._status.update(state="running", total_steps=target_step, steps_per_orbit=steps.lammps_steps_per_orbit,
                            orbits_total=steps.orbits(target_step))
        if stale_stop(self._status.get("stopped_at_equilibrium")):  # an older detector's stop, which this run's
            del self._status["stopped_at_equilibrium"]  # watch re-examines: it no longer holds
        self._write_status()
        progress = Progress(total_orbits=steps.orbits(target_step), start_orbits=steps.orbits(step),
                            enabled=self.show_progress and self.rank == 0)
        equilibrated = False
        while step < target_step:
            self._refuse_a_full_disk(step)
            chunk_end = min((step // out_every + 1) * out_every, target_step)
            if self.plan.respa_inner > 1:
                options = " post no"  # rRESPA refuses pre no: each chunk is set up anew (as `run N every M`)
            else:
                options = f" start {self._segment_start} stop {stop} pre no post no"
            self._execute(f"run {chunk_end - step}{options}")
            step = chunk_end
            if step % out_every == 0 or step == target_step:
                try:
                    self._write_frame(self.state())
                except BlowUp as err:
                    (self.out_dir / deck.checkpoint_name(step, partial=True)).unlink(missing_ok=True)  # never kept
                    good = self._status.get("checkpoint")
                    kept = f"the last good checkpoint {good} is kept" if good else \
                        "no checkpoint was written before it: fix the settings and start again (--force)"
                    raise SimulationError(f"blow-up in {self.out_dir} at step {step} "
                                          f"({steps.orbits(step):.4g} orbits): {err}; {kept}") from None
            equilibrated = self._equilibrium_stop is not None
            stopping = self._stop_reason is not None  # SIGTERM, a walltime warning: keep this chunk's work too
            at_checkpoint = step % ckpt_every == 0 or step == target_step or equilibrated or stopping
            if at_checkpoint:
                if step % ckpt_every != 0:  # the segment's end: the deck's `restart` did not write this one
                    self._execute(f'write_restart "{self.out_dir / deck.checkpoint_name(step, partial=True)}"')
                self._keep_checkpoint(step)
            self._status.update(step=step, orbits_done=steps.orbits(step), updated=time.time())
            if equilibrated:
                self._status["stopped_at_equilibrium"] = {**self._equilibrium_stop,
                                                          "orbits_asked": self.config.run.orbits}
                self._past_stop = True  # a further run(more_orbits=x) of this instance extends the run
            self._write_status()
            progress.update(steps.orbits(step))
            if equilibrated:
                if self.rank == 0:
                    print(f"\nringlmp: kinetic energy in equilibrium since "
                          f"{self._equilibrium_stop['equilibrium_orbits']:.4g} orbits: stopped at "
                          f"{steps.orbits(step):.4g} orbits (run.stop_after_equilibrium = "
                          f"{self._equilibrium_stop['margin_orbits']:g})", file=sys.stderr)
                self._equilibrium = self._equilibrium_stop = None
                break
            if self._stop_reason is not None:
                progress.close()
                raise Stopped(self._stop_reason)
        progress.close()
        self._status.update(state="done" if step >= steps.n_lammps_steps or equilibrated else "paused")
        self._write_status()
        if self.rank == 0:
            self.write_snapshot()

    def _refuse_a_full_disk(self, step: int) -> None:
        """Stop before a chunk whose frame and checkpoint may not fit on the disk (a write cut short by a full disk
        leaves a damaged trajectory and LAMMPS does not notice a short restart file): SimulationError naming the
        free space and the checkpoint kept. Rank 0 alone writes, so it alone decides; under MPI its error exit makes
        hydra end the other ranks, and the parent reports status.json's error."""
        if self.rank != 0:
            return
        n = self.config.physics.n_particles
        checkpoint = self.out_dir / self._status.get("checkpoint", "-")
        checkpoint_bytes = checkpoint.stat().st_size if checkpoint.is_file() else RESTART_BYTES_PER_PARTICLE * n
        problem = disk_space_problem(self.out_dir, FRAME_BYTES_PER_PARTICLE * n + FRAME_BYTES_FIXED,
                                     checkpoint_bytes)
        if problem is not None:
            good = self._status.get("checkpoint")
            kept = f"its checkpoint {good} is kept" if good else "no checkpoint was written yet"
            raise SimulationError(f"stopped {self.out_dir} at step {step} ({self.plan.schedule.orbits(step):.4g} "
                                  f"orbits): {problem}; {kept}: free space and resume with `ringlmp run --resume "
                                  f"{self.out_dir}`")

    def _keep_checkpoint(self, step: int) -> None:
        """Give the complete restart file (LAMMPS wrote it as .partial) its name, on disk before the rename, so a
        checkpoint.<step>.restart is never a half-written one; status names it, then the older ones go but the
        sparse set (one per plan.RETAINED_CHECKPOINT_ORBITS), from which frames a crash cut away are recomputed."""
        if self.rank != 0:
            return
        name = deck.checkpoint_name(step)
        partial = self.out_dir / deck.checkpoint_name(step, partial=True)
        with open(partial, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(partial, self.out_dir / name)
        self._status.update(checkpoint=name, checkpoint_step=step)
        self._write_status()  # status names the new checkpoint before the old one goes
        retained = self.plan.schedule.retained_checkpoint_every
        for path in kept_checkpoints(self.out_dir):
            if path.name != name and checkpoint_step(path) % retained != 0:
                path.unlink(missing_ok=True)

    def _write_status(self) -> None:
        if self.rank == 0:
            write_json_atomic(self.out_dir / STATUS_NAME, self._status)

    def _record_failure(self, err: BaseException) -> None:
        """status.json says failed (or killed on an interrupt) with a one-line reason; best effort."""
        if self.rank != 0:
            return
        state = "killed" if isinstance(err, KeyboardInterrupt) else "failed"
        reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        try:
            status = {**read_status(self.out_dir), **getattr(self, "_status", {})}
        except RunFolderError:
            status = dict(getattr(self, "_status", {}))
        status.update(state=state, error=reason, updated=time.time())
        try:
            write_json_atomic(self.out_dir / STATUS_NAME, status)
        except OSError:
            try:
                write_json_in_place(self.out_dir / STATUS_NAME, status)  # a full disk: the old status's blocks
            except OSError:
                pass

    def _run_under_mpiexec(self, target_step: int) -> "Simulation":
        if self.rank == 0 and not (self.out_dir / STATUS_NAME).is_file() and newest_checkpoint(self.out_dir) is None:
            self.render()
        plan_file = self.out_dir / PLAN_NAME
        plan_file.write_bytes(pickle.dumps(self.plan))
        start = self._resume_point() if self.resume else FRESH_START
        env = dict(os.environ, **{WORKER_ENV: "1", PARENT_ENV: str(os.getpid()), PARENT_HOST_ENV: socket.gethostname()})
        command = launch_command(self.config.run.launcher, self.config.run.ranks) + [
            sys.executable, "-m", "ringlmp.lifecycle.mpi_worker", str(self.out_dir), str(plan_file), str(target_step),
            *start.worker_arguments()]
        if not self.show_progress:
            command.append("--quiet")
        started = time.time()
        try:
            # the launcher inherits the folder lock's descriptor: a flock lasts while any holder keeps it open, so the
            # folder stays locked until the workers are gone, even if this process is SIGKILLed
            self._mpiexec = subprocess.Popen(command, env=env, pass_fds=(self._lock.fileno(),))
            returncode = self._mpiexec.wait()
            if self._stop_reason is not None:
                raise Stopped(self._stop_reason)
        except BaseException as err:
            if self._mpiexec is not None and self._mpiexec.poll() is None:
                self._mpiexec.kill()
                self._mpiexec.wait()
            self._record_failure(err)
            raise
        finally:
            self._mpiexec = None
        if returncode != 0:
            try:
                status = read_status(self.out_dir)
            except RunFolderError:
                status = {}
            fresh = status.get("updated", 0) >= started  # a worker's own reason, not an earlier run's
            raise SimulationError(status["error"] if fresh and status.get("error") else
                                  f"MPI run in {self.out_dir} failed: run.launcher = {self.config.run.launcher!r} "
                                  f"exited with code {returncode}; see its output and {self.out_dir / LOG_NAME}")
        self.resume = True
        return self

    def write_snapshot(self) -> Path:
        """snapshot.png of the last frame, titled with the run's time and physics (written to a temporary name and
        renamed: never a half-written file)."""
        from ringlmp.analysis.figures import plot_trajectory_frame
        trajectory = h5md.Trajectory(self.trajectory_path)
        last = trajectory[trajectory.n_frames - 1]
        path = self.out_dir / SNAPSHOT_NAME
        tmp = path.with_name(f".{path.stem}.{os.getpid()}.png")
        plot_trajectory_frame(trajectory, last, tmp)  # title from the trajectory's config_toml
        os.replace(tmp, path)
        return path


def render_folder(plan: RunPlan, out_dir: Path) -> Path:
    """config.toml, initial.data and the standalone deck in.lmp of `plan` in out_dir; returns the deck's path."""
    out_dir = Path(out_dir)
    out_dir.mkdir(parents=True, exist_ok=True)
    particles = initial_particles(plan.config)
    (out_dir / CONFIG_NAME).write_text(plan.config.to_toml())
    deck.write_data_file(out_dir / deck.DATA_NAME, plan, particles)
    deck_path = out_dir / deck.DECK_NAME
    deck_path.write_text(deck.render_deck(plan, standalone=True))
    return deck_path
