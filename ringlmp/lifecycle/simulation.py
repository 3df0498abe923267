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
import re
import sys
import time
from pathlib import Path

import numpy as np

from ringlmp._version import __version__
from ringlmp.config import SKIN_LIMIT, Config, ConfigError
from ringlmp.engine import deck
from ringlmp.engine.launcher import ranks_on_this_node
from ringlmp.engine.memory import memory_problem
from ringlmp.engine.state import State, StateReader
from ringlmp.io import h5md
from ringlmp.io.folder_layout import checkpoint_step
from ringlmp.lifecycle.equilibrium_stop import stale_stop, still_stopped
from ringlmp.lifecycle.guards import BlowUp, reference_energy
from ringlmp.lifecycle.operations import (AtFrames, BlowUpGuard, CheckpointKeeper, DiskGuard, EquilibriumWatch,
                                          FrameWriter, Moment, Operation, ProgressReport, SnapshotWriter)
from ringlmp.lifecycle.parked_run import expand as expand_parked_checkpoint
from ringlmp.lifecycle.ranks import WORKER_ENV, RankLauncher
from ringlmp.lifecycle.run_folder import FRESH_START, ResumePoint, RunFolder, RunFolderError
from ringlmp.model.plan import RunPlan, make_plan
from ringlmp.model.statepoint import statepoint_id
from ringlmp.physics.hill import image_velocity_shift, radial_image_slips, unremapped_radial_crossings


class Stopped(KeyboardInterrupt):
    """The run stopped on request (Simulation.request_stop, e.g. SIGTERM) after its current chunk: status "killed"."""


class SimulationError(RuntimeError):
    """A run failed (lost atoms, a blow-up, a LAMMPS error) or cannot be resumed."""


class Simulation:
    """A ring patch simulated by LAMMPS, written to `out_dir`.

    config: physics and run control (with resume=True: only its run control is used, the physics must match);
    out_dir: the run folder; resume: continue the run in out_dir from its last checkpoint; force: replace a run
    already in out_dir (otherwise refused); progress: a progress bar on stderr.

    ``sim.run()`` advances to run.orbits, ``sim.run(to_orbits=x)`` to x orbits in all and ``sim.run(more_orbits=y)``
    by y more orbits, in the same LAMMPS instance; ``sim.state()`` gives the particles;
    ``sim.add_operation(op)`` adds a job of one's own to the run loop (ringlmp.lifecycle.operations);
    ``with Simulation(...) as sim:`` closes LAMMPS and frees the folder.
    """

    def __init__(self, config: Config | None = None, out_dir: str | Path = "ringlmp-run", *, resume: bool = False,
                 force: bool = False, progress: bool = True, plan: RunPlan | None = None,
                 start: ResumePoint | None = None):
        self.folder = RunFolder(out_dir)
        self.out_dir = self.folder.path
        self.show_progress = progress
        self.worker = os.environ.get(WORKER_ENV) == "1"
        self.lmp = None
        self.rank = int(os.environ.get("PMI_RANK", "0"))
        self.status: dict = {}  # status.json as this run keeps it (rank 0 writes it)
        self._stop_reason: str | None = None
        self._equilibrium: EquilibriumWatch | None = None  # run.stop_after_equilibrium's watch, set at start
        self._past_stop = False  # this run goes on past an earlier early stop: no watch
        self._user_operations: list[Operation] = []
        self._ranks: RankLauncher | None = None  # a multi-rank segment's launcher while it runs
        self._closed = False  # close() ends the Simulation: its lock is gone, so it may not write again
        self._reader: StateReader | None = None  # reads the State from LAMMPS once it runs
        self._given_start: ResumePoint | None = None  # an MPI worker's start, decided by its parent
        if plan is not None:  # an MPI worker: the parent checked the folder, owns its lock and says where to start
            self.plan, self.config, self.resume = plan, plan.config, True
            self._given_start = start or FRESH_START
            return
        if not resume and config is not None:  # before the lock would make the folder
            ranks = ranks_on_this_node(config.run.launcher, config.run.ranks)
            problem = memory_problem(config.physics.n_particles, ranks)
            if problem is not None:
                raise ConfigError(f"patch: {problem}; make the patch smaller (patch.size_lambda, patch.size_m) or "
                                  "run on a machine with more memory")
        if resume and not self.folder.config_file.is_file():  # before the lock would make the folder
            raise RunFolderError(f"cannot resume: {self.folder.config_file} does not exist (no run was started in "
                                 f"{self.out_dir})")
        if not self.worker:
            self.folder.lock.acquire()
        try:
            if resume:
                config = self.folder.resumed_config(config)
            elif config is None:
                raise ConfigError("Simulation needs a config (or resume=True with an existing run folder)")
            elif force:
                self.folder.clear()
            else:
                self.folder.refuse_overwrite(config.to_toml())
            self.config = config
            self.plan = make_plan(config)
        except Exception:
            self.folder.lock.release()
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
        self.folder.lock.release()

    def _refuse_if_closed(self) -> None:
        if self._closed:
            raise RuntimeError(f"this Simulation of {self.out_dir} is closed (its folder lock is released): "
                               f"open Simulation(None, {str(self.out_dir)!r}, resume=True) to go on")

    def request_stop(self, reason: str) -> None:
        """Stop after the current chunk (frame, checkpoint and status written), raising Stopped; safe to call from
        a signal handler. A multi-rank run passes the request on to its launcher (mpiexec, srun) as SIGTERM."""
        self._stop_reason = reason
        if self._ranks is not None:
            self._ranks.terminate()

    def add_operation(self, operation: Operation) -> None:
        """Add a job of one's own to the run loop (ringlmp.lifecycle.operations.Operation), after the frame writer
        and the equilibrium stop, before the checkpoint keeper. Single-rank runs only: with run.ranks > 1 the
        loop runs in other processes."""
        if not isinstance(operation, Operation):
            raise TypeError(f"add_operation({operation!r}): an operation is a ringlmp.lifecycle.operations."
                            "Operation")
        if self.config.run.ranks > 1:
            raise ConfigError(f"run.ranks = {self.config.run.ranks}: operations of one's own run in the process "
                              "that steps LAMMPS, and a multi-rank run steps it in other processes; use run.ranks = 1")
        self._user_operations.append(operation)

    @property
    def trajectory_path(self) -> Path:
        return self.folder.trajectory

    # ---- files -------------------------------------------------------------------------------------------------
    def render(self) -> Path:
        """Write config.toml, initial.data and the standalone deck in.lmp into out_dir; return the deck's path."""
        return self.folder.write_inputs(self.plan)

    def _trajectory_record(self, state) -> tuple:
        """What a trajectory file records of the run (h5md.create, h5md.rebuild): radii, masses, parameters,
        config TOML, ringlmp's version."""
        return (state.radii, state.masses, self.plan.trajectory_parameters(state.masses), self.config.to_toml(),
                __version__)

    # ---- LAMMPS ------------------------------------------------------------------------------------------------
    def _start_lammps(self, restart_file: str | None) -> None:
        from ringlmp.engine.runtime import new_lammps, required_styles
        self.lmp = new_lammps(["-log", "none", "-screen", "none"], required_styles=required_styles(self.plan))
        self.rank = self.lmp.extract_setting("world_rank")
        world = self.lmp.extract_setting("world_size")
        run = self.config.run
        if self.worker and world != run.ranks:  # e.g. srun without PMI: ranks that each write alone
            raise SimulationError(f"run.launcher = {run.launcher!r} started ranks that are not one MPI job of "
                                  f"run.ranks = {run.ranks} (this one is in a job of {world}); with a site's srun, "
                                  "pass --mpi=pmi2")
        self.command(f'log "{self.folder.log_file}"' + (" append" if restart_file else ""))
        self.command(deck.render_deck(self.plan, standalone=False, restart_file=restart_file,
                                      directory=self.out_dir))
        if self.plan.gravity is not None:
            self.command(f"print \"ringlmp: {' | '.join(self.plan.gravity.describe())} | gravity rRESPA: "
                         f"{self.plan.respa_inner} contact steps per gravity step\"")

    def command(self, text: str) -> None:
        """Run LAMMPS commands `text` in this run's LAMMPS; SimulationError with LAMMPS's message if they fail."""
        try:
            self.lmp.commands_string(text)
        except Exception as err:  # the lammps module raises plain Exception with LAMMPS's message
            message = str(err).strip()
            if "lost atoms" in message.lower():
                raise SimulationError(f"atoms lost in {self.out_dir}: {message} — particles left the box "
                                      "(vertical escape or too large a timestep); see log.lammps") from None
            if "could outrun the neighbor skin" in message:
                low, high = deck.skin_range(self.plan)
                allowed = f"fixed at {low:.3g} m" if low == high else f"{low:.3g}-{high:.3g} m, following the layer"
                needed = re.search(r"it needs (\S+) m", message)
                if needed and float(needed.group(1)) > SKIN_LIMIT:
                    remedy = (f"no skin allowed (run.neighbor_skin <= {SKIN_LIMIT:g} m) holds it: a particle this fast "
                              "means a wrong start (patch.initial_state) or too long a step (run.timestep)")
                else:
                    remedy = (f"resume with run.neighbor_skin = \"auto\" or a larger value (0 < skin <= "
                              f"{SKIN_LIMIT:g} m)")
                raise SimulationError(
                    f"stopped before a particle could outrun the neighbour lists in {self.out_dir}: {message} — "
                    f"run.neighbor_skin = {self.config.run.neighbor_skin!r} allows {allowed}; {remedy}; the last "
                    "checkpoint is kept") from None
            if "out of range atoms" in message.lower():
                step, skin = self.plan.schedule.lammps_dt, deck.neighbor_skin(self.config)
                raise SimulationError(
                    f"a particle outran the neighbour lists in {self.out_dir}: {message} — within one gravity step "
                    f"({step:.3g} s) it moved more than half the neighbour skin ({skin / 2:.3g} m) past its subdomain or "
                    f"the box's top or bottom, i.e. faster than {skin / (2 * step):.2g} m/s off the shear flow (a hot "
                    "layer's fastest particles, or one splashed far above the layer by colliding aggregates); resume "
                    f"with run.neighbor_skin = \"auto\" (it follows the layer) or a larger one (it started at {skin:.3g}"
                    f" m and allows skin / (2 x {step:.3g} s)); see log.lammps") from None
            raise SimulationError(f"LAMMPS failed in {self.out_dir}: {message}") from None

    def state(self) -> State:
        """The particles now (collective under MPI); starts LAMMPS (or resumes the folder's run) if needed."""
        self._refuse_if_closed()
        self._ensure_started()
        return self._reader.read()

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
        target = steps.target_step(done, self.config.run, to_orbits, more_orbits)
        if target <= done and done >= steps.n_lammps_steps and self._unfinished_at_end():
            self._finish_at_end(done)
            return self
        if target <= done:
            if self.rank == 0:
                print(f"ringlmp: {self.out_dir} is already at {steps.orbits(done):.4g} orbits (asked for "
                      f"{steps.orbits(target):.4g}); nothing to do, nothing changed", file=sys.stderr)
            return self
        return self.run_to_step(target)

    def _unfinished_at_end(self) -> bool:
        """Whether status.json records the run's last step (its frame, checkpoint and progress are written only
        after the step's chunk) but not its end: stopped, killed or failed between that write and "done" (a lost
        status.json records nothing: such a run is left as it is)."""
        if self.lmp is not None or self.worker:
            return False
        try:
            return self.folder.read_status().get("state") in ("running", "killed", "failed")
        except RunFolderError:
            return False

    def _finish_at_end(self, step: int) -> None:
        """End a run that reached its last step but not its "done": status done, the snapshot drawn."""
        if self.rank != 0:
            return
        SnapshotWriter().finish(self)  # first: a run whose snapshot failed stays failed if it fails again
        status = self.folder.read_status()
        was = status.get("state")
        status.pop("error", None)
        status.update(state="done", updated=time.time())
        self.folder.write_status(status)
        print(f"ringlmp: {self.out_dir} had reached its last step ({step}, {self.plan.schedule.orbits(step):.4g} "
              f"orbits) when it was {was}: its frames and checkpoint are complete; marked done", file=sys.stderr)

    def _ranks_reached(self, target_step: int) -> bool:
        """Whether the ranks of a multi-rank run ended their segment at `target_step` (status.json, theirs)."""
        try:
            status = self.folder.read_status()
        except RunFolderError:
            return False
        return status.get("state") in ("done", "paused") and int(status.get("step", -1)) >= target_step

    def _stopped_at_equilibrium(self) -> dict | None:
        """status.json's record of an early stop at equilibrium (None if the run never stopped so)."""
        if self.lmp is not None:
            return self.status.get("stopped_at_equilibrium")
        try:
            return self.folder.read_status().get("stopped_at_equilibrium")
        except RunFolderError:
            return None

    @property
    def lammps_step(self) -> int:
        """LAMMPS steps done so far (from LAMMPS if it runs, else from status.json, else the newest checkpoint's)."""
        if self.lmp is not None:
            return int(self.lmp.extract_global("ntimestep"))
        status = self.folder.read_status()
        if status.get("step") is not None:
            return int(status["step"])
        newest = self.folder.newest_checkpoint() if self.resume else None
        return checkpoint_step(newest) if newest is not None else 0

    def run_to_step(self, target_step: int) -> "Simulation":
        """Advance until LAMMPS step `target_step` (see run)."""
        self._refuse_if_closed()
        if self.resume and not self.worker and self.lmp is None:
            expand_parked_checkpoint(self.out_dir)  # a parked folder (committed resume state) goes on from it
            from ringlmp.engine.runtime import restart_problem
            self.folder.set_aside_unreadable_checkpoints(restart_problem)
        if self.config.run.ranks > 1 and not self.worker:
            return self._run_under_mpiexec(target_step)
        try:
            self._ensure_started()
            self._advance(target_step)
        except BaseException as err:
            self._record_failure(err)
            raise
        return self

    def _resume_point(self) -> ResumePoint:
        try:
            return self.folder.resume_point()
        except RunFolderError as err:
            raise SimulationError(str(err)) from None

    def _ensure_started(self) -> None:
        if self.lmp is not None:
            return
        start = self._given_start or (self._resume_point() if self.resume else FRESH_START)
        checkpoint = start.checkpoint
        self._intact_through = start.intact_through  # the last frame a resume keeps (those up to it stay as written)
        keeps_frames = self._intact_through is not None and self._intact_through >= 0
        if checkpoint is None and self.rank == 0:
            self.render()
            if not keeps_frames:
                self.folder.set_aside_trajectory()
        self._start_lammps(checkpoint)
        self._segment_start = int(self.lmp.extract_global("ntimestep"))
        # every rank, before the first state's collective gathers (rank 0 touches the trajectory only after them)
        self._reader = StateReader(self.lmp, self.plan, None if checkpoint is None else
                                   h5md.recorded_images(self.trajectory_path, self._segment_start))
        self.status = {**self.folder.read_status(), "pid": os.getpid()}  # every rank: the same reference energy
        self.status.pop("error", None)
        self.status["statepoint"] = statepoint_id(self.config)  # resumed_config has checked it against the run's
        state = self.state()
        margin = self.config.run.stop_after_equilibrium
        watching = margin is not False and not self._past_stop
        if checkpoint is None:
            self.status["reference_energy"] = reference_energy(state, self.config)
            if self.rank == 0:
                if keeps_frames:
                    self._prepare_trajectory(state)
                else:
                    h5md.create(self.trajectory_path, *self._trajectory_record(state)[:4],
                                creator_version=__version__, images=True)
                    self._record_recomputed(state)
            history = ((), ())
        else:
            self.status.setdefault("reference_energy", reference_energy(state, self.config))
            if self.rank == 0:
                try:
                    self.folder.refuse_a_foreign_checkpoint(checkpoint, state.step, state.positions, len(state.radii))
                except RunFolderError as err:
                    raise SimulationError(str(err)) from None
            state = self._mend_radial_image_velocities(state, checkpoint)
            if self.rank == 0:
                self._prepare_trajectory(state)
            history = self._kept_energy_history(state.step) if watching else None
        self._equilibrium = (EquilibriumWatch(margin, self.config.physics.omega_orbit, *history)
                             if watching and history is not None else None)
        if checkpoint is None:
            self._act_on_first_frame(state)
        if self.rank == 0:
            self.folder.config_file.write_text(self.config.to_toml())

    def _mend_radial_image_velocities(self, state: State, checkpoint: str) -> State:
        """The resumed state with the velocities the trajectory recorded at its step where a checkpoint written
        before fix hill wrapped the atoms at restart steps (2026-12-24) holds a particle just across the radial
        boundary: read_restart moved it into the box without remap v's velocity change, 1.5 Omega L_x in y. Without
        that frame (a parked state resumed on a fresh machine) such particles are read off the shear flow
        (unremapped_radial_crossings). Every rank reads the frame and sets the same velocities (collective)."""
        omega, length_radial = self.config.physics.omega_orbit, self.config.physics.patch_size[0]
        shift = image_velocity_shift(omega, length_radial)
        recorded = h5md.recorded_velocities(self.trajectory_path, state.step)
        if recorded is not None and recorded.shape == state.velocities.shape:
            slips, against = radial_image_slips(state.velocities, recorded, shift), f"the frame at step {state.step}"
        elif self.plan.respa_inner == 1:  # without rRESPA every step wraps the atoms before a checkpoint
            return state
        else:
            slips = unremapped_radial_crossings(state.positions, state.velocities, omega, length_radial,
                                                self.plan.schedule.lammps_dt)
            against = "the shear flow (no frame at its step)"
        if not slips.any():
            return state
        velocities = self._reader.gather("v", 3)
        velocities[:, 0] -= slips * shift  # Hill y is LAMMPS X
        self.lmp.scatter_atoms("v", 1, 3, np.ctypeslib.as_ctypes(velocities.ravel()))
        if self.rank == 0:
            print(f"ringlmp: {checkpoint}: {np.count_nonzero(slips)} particle(s) across the radial boundary had "
                  f"their velocity {shift:.3g} m/s off {against} (written before fix hill wrapped the atoms at "
                  "checkpoints); set back on it", file=sys.stderr)
        return self.state()

    def _act_on_first_frame(self, state: State) -> None:
        """A fresh run's starting frame through the frame operations (checked, written, watched)."""
        moment = Moment(step=state.step, time=state.time, orbits=state.orbits, frame=True, ending=False,
                        state=state, first=True)
        try:
            for operation in self._frame_operations():
                if operation.trigger(moment):
                    operation.act(self, moment)
        except BlowUp as err:
            raise SimulationError(f"the starting state of {self.out_dir} is not physical: {err}") from None

    def _frame_operations(self) -> list[Operation]:
        """The operations that act at frames, in order: the blow-up guard, the frame writer, the equilibrium stop
        (if watched), the user's."""
        watch = [self._equilibrium] if self._equilibrium is not None else []
        operations = [BlowUpGuard(), FrameWriter(self._intact_through), *watch, *self._user_operations]
        for operation in operations:
            if isinstance(operation.trigger, AtFrames):
                operation.trigger.output_every = self.plan.schedule.output_every
        return operations

    def _kept_energy_history(self, step: int):
        """(times [s], energies [J kg^-1]) of the frames up to `step` the resumed trajectory kept (or was rebuilt
        with), read by every rank after rank 0 has kept it: the collective gather is the barrier (rank 0 enters it
        only after _prepare_trajectory). Every rank then decides alike, as for check_frame: same frames, same code."""
        self._reader.gather("id", 1)
        times, energies = h5md.energy_history(self.trajectory_path, step)
        if len(times) == 0 and self.rank == 0:
            print(f"ringlmp: {self.trajectory_path} holds no kinetic energies before step {step}: the equilibrium "
                  "watch starts from the resumed frames only", file=sys.stderr)
        return times, energies

    def _prepare_trajectory(self, state: State) -> None:
        """Keep the trajectory's intact frames (the frames a resume found, else those up to the checkpoint), rebuilt
        if a crash left the file damaged; record the frames past them that the run had written as recomputed."""
        through = state.step if self._intact_through is None else self._intact_through
        self.folder.repair_trajectory(through, lambda: self._trajectory_record(state))
        self._record_recomputed(state)

    def _record_recomputed(self, state: State) -> None:
        """On a resume that lost frames (status.json's progress lies past the last intact frame), record in the
        trajectory that the frames after it are recomputed from the state at `state.step`."""
        progress = self.status.get("step")
        if self._intact_through is None or progress is None or int(progress) <= self._intact_through:
            return
        self.folder.mark_recomputed(self._intact_through + 1, int(progress), state.step)

    def _advance(self, target_step: int) -> None:
        """The run loop: chunks of LAMMPS steps to every frame step, and after each the operations that are due."""
        steps = self.plan.schedule
        step = int(self.lmp.extract_global("ntimestep"))
        if target_step <= step:
            return
        stop = max(target_step, steps.n_lammps_steps, self._segment_start + 1)
        self.status.update(state="running", total_steps=target_step, steps_per_orbit=steps.lammps_steps_per_orbit,
                           orbits_total=steps.orbits(target_step))
        if stale_stop(self.status.get("stopped_at_equilibrium")):  # another detector's stop, which this run's
            del self.status["stopped_at_equilibrium"]  # watch re-examines: it no longer holds
        self._write_status()
        progress = ProgressReport(steps.orbits(target_step), steps.orbits(step), self.show_progress and self.rank == 0)
        at_frames = [DiskGuard(SimulationError), *self._frame_operations()]
        closing = [CheckpointKeeper(steps.checkpoint_every, steps.retained_checkpoint_every), progress,
                   SnapshotWriter()]
        operations = at_frames + closing
        for operation in operations:
            operation.start(self)
        equilibrated = stopped = False
        try:
            while step < target_step:
                for operation in operations:
                    operation.before_chunk(self, step)
                chunk_end = min((step // steps.output_every + 1) * steps.output_every, target_step)
                if self.plan.respa_inner > 1:
                    self._run_respa_chunk(step, chunk_end)
                else:
                    self.command(f"run {chunk_end - step} start {self._segment_start} stop {stop} pre no post no")
                step = chunk_end
                equilibrated, stopped = self._after_chunk(step, target_step, at_frames, closing)
                if equilibrated or stopped:
                    break
        finally:
            progress.finish(self)
        if (stopped or self._stop_reason is not None) and not equilibrated and step < target_step:
            raise Stopped(self._stop_reason)  # a stop asked for in the last chunk ends a complete segment
        self.status.update(state="done" if step >= steps.n_lammps_steps or equilibrated else "paused")
        self._write_status()
        for operation in operations:
            if operation is not progress:
                operation.finish(self)

    def _run_respa_chunk(self, step: int, chunk_end: int) -> None:
        """LAMMPS steps `step` to `chunk_end` under rRESPA, as the deck's chunk loop takes them: each run set up anew
        (rRESPA refuses pre no) with the skin fix hill advises; a run fix hill ends early, before a particle could
        outrun the skin, is continued with a larger one."""
        stalled = False
        while step < chunk_end:
            self.command(deck.CHUNK_SKIN_COMMAND)
            self.command(f"run {chunk_end} upto post no")
            reached = int(self.lmp.extract_global("ntimestep"))
            if reached == step:  # ended at its setup: once when the lists were not set up yet, never twice
                if stalled:
                    raise SimulationError(f"fix hill ended the run at step {step} twice without a step in "
                                          f"{self.out_dir}: the advised neighbour skin does not hold (see log.lammps)")
                stalled = True
            step = reached

    def _after_chunk(self, step: int, target_step: int, at_frames: list[Operation], closing: list[Operation]):
        """Let the due operations act on the moment after the chunk ending at `step`, the frame's first, then the
        closing ones (checkpoint, progress); write status. A stop asked for until the frame's operations are done
        ends the segment here (its checkpoint is kept). (stopped at equilibrium, stopped on request)."""
        steps = self.plan.schedule
        at_frame = step % steps.output_every == 0 or step == target_step
        moment = Moment(step=step, time=steps.time(step), orbits=steps.orbits(step), frame=at_frame,
                        ending=step == target_step, state=self.state() if at_frame else None)
        requested = False
        try:
            for operation in at_frames:
                if operation.trigger(moment):
                    operation.act(self, moment)
            requested = self._stop_reason is not None  # sampled once: the checkpoint below and the loop agree
            moment.ending = moment.ending or requested
            for operation in closing:
                if operation.trigger(moment):
                    operation.act(self, moment)
        except BlowUp as err:
            self.folder.drop_partial_checkpoint(step)  # never kept
            good = self.status.get("checkpoint")
            kept = f"the last good checkpoint {good} is kept" if good else \
                "no checkpoint was written before it: fix the settings and start again (--force)"
            raise SimulationError(f"blow-up in {self.out_dir} at step {step} ({steps.orbits(step):.4g} orbits): "
                                  f"{err}; {kept}") from None
        self.status.update(step=step, orbits_done=steps.orbits(step), updated=time.time())
        record = self._equilibrium.record if self._equilibrium is not None else None
        if record is not None:
            self.status["stopped_at_equilibrium"] = {**record, "orbits_asked": self.config.run.orbits}
            self._past_stop = True  # a further run(more_orbits=x) of this instance extends the run
        self._write_status()
        if record is not None:
            if self.rank == 0:
                print(f"\nringlmp: kinetic energy in equilibrium since {record['equilibrium_orbits']:.4g} orbits: "
                      f"stopped at {steps.orbits(step):.4g} orbits (run.stop_after_equilibrium = "
                      f"{record['margin_orbits']:g})", file=sys.stderr)
            self._equilibrium = None
        return record is not None, requested

    def _write_status(self) -> None:
        if self.rank == 0:
            self.folder.write_status(self.status)

    def _record_failure(self, err: BaseException) -> None:
        """status.json says failed (or killed on an interrupt) with a one-line reason; best effort."""
        if self.rank != 0:
            return
        state = "killed" if isinstance(err, KeyboardInterrupt) else "failed"
        reason = str(err).strip().splitlines()[0] if str(err).strip() else type(err).__name__
        self.folder.record_failure(self.status, state, reason, time.time())

    def _run_under_mpiexec(self, target_step: int) -> "Simulation":
        if self.rank == 0 and not self.folder.status_file.is_file() and self.folder.newest_checkpoint() is None:
            self.render()
        start = self._resume_point() if self.resume else FRESH_START
        self._ranks = RankLauncher(self.folder, self.plan, quiet=not self.show_progress)
        if self._stop_reason is not None:  # asked for before the launcher existed to pass it on
            self._ranks.terminate()
        try:
            failure = self._ranks.run(target_step, start)
            if self._stop_reason is not None:
                if not self._ranks_reached(target_step):
                    raise Stopped(self._stop_reason)
                failure = None  # they had ended the segment when the stop came (srun may then kill them)
        except BaseException as err:
            self._record_failure(err)
            raise
        finally:
            self._ranks = None
        if failure is not None:
            raise SimulationError(failure)
        self.resume = True
        return self
