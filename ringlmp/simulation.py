"""One ring-patch run: owns the rendered deck, the plugin location and the LAMMPS handle; `run()` advances it.

The driver runs exactly the deck `ringlmp render` writes (less its dump and final `run`), in chunks that end at
every output and checkpoint step. Chunks after the first use `run N start S stop E pre no post no`, so LAMMPS is
not re-initialised between them and fix deform sees one continuous run: the trajectory is bitwise that of
`lmp -in in.lmp`. Checkpoints are LAMMPS restart files written by the deck's `restart` command; status.json records
the last complete one, so a killed run resumes from it with no lost or duplicated frames.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from ringlmp import deck, h5md_writer
from ringlmp.analysis.h5md_io import frame_observables
from ringlmp.config import Config, ConfigError, load
from ringlmp.constants import G
from ringlmp.frames import hill_box_edges, lammps_to_hill, wrap_into_patch
from ringlmp.initial_state import initial_particles
from ringlmp.progress import Progress

CONFIG_NAME = "config.toml"
TRAJECTORY_NAME = "trajectory.h5"
STATUS_NAME = "status.json"
LOG_NAME = "log.lammps"
SNAPSHOT_NAME = "snapshot.png"


class SimulationError(RuntimeError):
    """A run failed (lost atoms, LAMMPS error) or cannot be resumed."""


def _write_json_atomic(path: Path, data: dict) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    tmp.write_text(json.dumps(data, indent=2))
    os.replace(tmp, path)


def read_status(out_dir: Path) -> dict:
    """The run's status.json ({} if absent)."""
    path = Path(out_dir) / STATUS_NAME
    return json.loads(path.read_text()) if path.is_file() else {}


class Simulation:
    """A ring patch simulated by LAMMPS, written to `out_dir` (trajectory.h5, config.toml, in.lmp, log.lammps).

    config: the run's physics and run control; out_dir: its directory; resume: continue the run in out_dir from
    its last checkpoint (config is then read from out_dir/config.toml; a given config must match its physics).
    """

    def __init__(self, config: Config | None, out_dir: str | Path, *, resume: bool = False, progress: bool = True):
        self.out_dir = Path(out_dir).resolve()
        self.resume = resume
        self.show_progress = progress
        if resume:
            saved = self.out_dir / CONFIG_NAME
            if not saved.is_file():
                raise SimulationError(f"cannot resume: {saved} does not exist (no run was started in {self.out_dir})")
            stored = load(saved)
            if config is not None and {k: v for k, v in config.to_dict().items() if k != "run"} != \
                    {k: v for k, v in stored.to_dict().items() if k != "run"}:
                raise SimulationError(f"cannot resume {self.out_dir}: the given config's physics differs from "
                                      f"{saved}")
            config = stored if config is None else stored.replace(run={"orbits": config.run.orbits})
        if config is None:
            raise ConfigError("Simulation needs a config (or resume=True with an existing run directory)")
        self.config = config
        self.interactions = deck.interactions(config)
        self.lmp = None
        self.rank = int(os.environ.get("PMI_RANK", "0"))  # set by mpiexec (mpich) for each rank

    # ---- files -------------------------------------------------------------------------------------------------
    @property
    def trajectory_path(self) -> Path:
        return self.out_dir / TRAJECTORY_NAME

    def _required_styles(self):
        from ringlmp.lammps_runtime import CORE_STYLES
        styles = list(CORE_STYLES) + [("fix", "hill")]
        if self.config.cohesion.model == "bridge":
            styles.append(("pair", "cohesion/bridge"))
        if self.config.gravity.enabled:
            styles += [("pair", "coul/long"), ("kspace", "pppm")]
        return tuple(styles)

    def render(self) -> Path:
        """Write config.toml, initial.data and the standalone deck in.lmp into out_dir; return the deck's path."""
        self.out_dir.mkdir(parents=True, exist_ok=True)
        particles = initial_particles(self.config)
        (self.out_dir / CONFIG_NAME).write_text(self.config.to_toml())
        deck.write_data_file(self.out_dir / deck.DATA_NAME, self.config, particles,
                             self.interactions.charge_per_mass)
        deck_path = self.out_dir / deck.DECK_NAME
        deck_path.write_text(deck.render_deck(self.config, self.interactions, standalone=True))
        return deck_path

    def _parameters(self) -> dict:
        cfg = self.config
        return {"omega_orbit": cfg.omega_orbit, "surface_density": cfg.surface_density,
                "toomre_wavelength": cfg.toomre_wavelength,
                "patch_size": np.array([*cfg.patch_size, cfg.box_height]), "n_particles": cfg.n_particles,
                "timestep": self.interactions.schedule.timestep, "contact_timestep": cfg.timestep, "G": G,
                "k_n": cfg.k_n, "respa_inner": self.interactions.respa_inner}

    # ---- LAMMPS ------------------------------------------------------------------------------------------------
    def _start_lammps(self, restart_file: str | None) -> None:
        from ringlmp.lammps_runtime import new_lammps
        self.lmp = new_lammps(["-log", "none", "-screen", "none"], required_styles=self._required_styles())
        self.rank = self.lmp.extract_setting("world_rank")
        self._execute(f"log {LOG_NAME}" + (" append" if restart_file else ""))
        text = deck.render_deck(self.config, self.interactions, standalone=False, restart_file=restart_file)
        self._execute(text)
        self._execute(f"print \"ringlmp: {self.interactions.gravity_summary}\"")

    def _execute(self, text: str) -> None:
        try:
            self.lmp.commands_string(text)
        except Exception as err:  # the lammps module raises plain Exception with LAMMPS's message
            message = str(err)
            if "Lost atoms" in message or "lost atoms" in message.lower():
                raise SimulationError(f"atoms lost in {self.out_dir}: {message.strip()} — particles left the box "
                                      "(vertical escape or too large a timestep); see log.lammps") from None
            raise SimulationError(f"LAMMPS failed in {self.out_dir}: {message.strip()}") from None

    def _gather(self, name: str, count: int) -> np.ndarray:
        """Per-atom double property `name` of all atoms, sorted by id: (N, count), or (N,) for count 1 (collective)."""
        values = np.array(np.ctypeslib.as_array(self.lmp.gather_atoms(name, 1, count)), dtype=float)
        return values.reshape(self.lmp.get_natoms(), count) if count > 1 else values

    def state_hill(self) -> dict[str, np.ndarray]:
        """Current particles in the Hill frame, sorted by atom id: position, velocity, angular_velocity, radius,
        mass (SI), id, and the box edges (rows = lattice vectors)."""
        boxlo, boxhi, xy, _yz, _xz, _periodicity, _changed = self.lmp.extract_box()
        lengths = [hi - lo for lo, hi in zip(boxlo, boxhi)]
        edges = hill_box_edges(lengths[0], lengths[1], lengths[2], xy)
        positions, velocities = wrap_into_patch(lammps_to_hill(self._gather("x", 3)),
                                                lammps_to_hill(self._gather("v", 3)), edges, self.config.omega_orbit)
        return {"position": positions, "velocity": velocities,
                "angular_velocity": lammps_to_hill(self._gather("omega", 3)),
                "radius": self._gather("radius", 1), "mass": self._gather("rmass", 1),
                "id": np.arange(1, self.lmp.get_natoms() + 1, dtype=np.int64), "box/edges": edges}

    def _write_frame(self) -> None:
        state = self.state_hill()
        if self.rank != 0:
            return
        step = self.lmp.extract_global("ntimestep")
        observables = frame_observables(state["position"], state["velocity"], state["angular_velocity"],
                                        state["mass"], state["radius"], self.config.omega_orbit)
        h5md_writer.append_frame(self.trajectory_path, step, step * self.interactions.schedule.timestep, state,
                                 observables)

    # ---- running -----------------------------------------------------------------------------------------------
    def run(self) -> "Simulation":
        """Advance to `run.orbits` (on `run.ranks` MPI ranks), writing frames and checkpoints; return self."""
        if self.config.run.ranks > 1 and os.environ.get("RINGLMP_MPI_WORKER") != "1":
            return self._run_under_mpiexec()
        self._run_in_process()
        return self

    def _run_under_mpiexec(self) -> "Simulation":
        from ringlmp.lammps_runtime import mpiexec
        if not self.resume:
            self.render()
        env = dict(os.environ, RINGLMP_MPI_WORKER="1")
        command = [str(mpiexec()), "-n", str(self.config.run.ranks), sys.executable, "-m", "ringlmp.mpi_worker",
                   str(self.out_dir), "--resume", "--orbits", repr(self.config.run.orbits)]
        if not self.show_progress:
            command.append("--quiet")
        result = subprocess.run(command, env=env)
        if result.returncode != 0:
            status = read_status(self.out_dir)
            raise SimulationError(status.get("error") or f"MPI run in {self.out_dir} failed "
                                  f"(exit code {result.returncode}); see {self.out_dir / LOG_NAME}")
        # rank 0 of the workers writes the snapshot too, but in the full test suite it has come out empty (0 bytes,
        # cause not found); the parent's figure is the one that counts
        self._write_snapshot()
        return self

    def _run_in_process(self) -> None:
        # The deck names its files relative to the run directory, as `lmp -in in.lmp` run there would.
        previous_cwd = os.getcwd()
        self.out_dir.mkdir(parents=True, exist_ok=True)
        os.chdir(self.out_dir)
        try:
            self._run_here()
        finally:
            os.chdir(previous_cwd)

    def _run_here(self) -> None:
        status = read_status(self.out_dir) if self.resume else {}
        restart_file = status.get("checkpoint")
        if self.resume and restart_file and not (self.out_dir / restart_file).is_file():
            raise SimulationError(f"cannot resume {self.out_dir}: checkpoint {restart_file} is missing")
        if self.rank == 0:
            if not self.resume or not (self.out_dir / deck.DATA_NAME).is_file():
                self.render()
            (self.out_dir / CONFIG_NAME).write_text(self.config.to_toml())
        fresh = restart_file is None
        self._start_lammps(None if fresh else restart_file)
        start_step = self.lmp.extract_global("ntimestep")
        if self.rank == 0:
            if fresh:
                state = self.state_hill()
                h5md_writer.create(self.trajectory_path, state["radius"], state["mass"], self._parameters(),
                                   self.config.to_toml())
            else:
                h5md_writer.truncate_after(self.trajectory_path, start_step)
        elif fresh:
            self.state_hill()  # gather is collective
        try:
            self._advance(start_step, write_first=fresh, status=status)
        except SimulationError as err:
            if self.rank == 0:
                _write_json_atomic(self.out_dir / STATUS_NAME, {**read_status(self.out_dir), "state": "failed",
                                                                "error": str(err)})
            raise
        finally:
            self.lmp.close()
            self.lmp = None

    def _advance(self, start_step: int, *, write_first: bool, status: dict) -> None:
        cfg = self.config
        plan = self.interactions.schedule
        total, out_every, ckpt_every = plan.total_steps, plan.output_every, plan.checkpoint_every
        status = {**status, "state": "running", "total_steps": total, "steps_per_orbit": plan.steps_per_orbit,
                  "pid": os.getpid()}
        status.pop("error", None)
        if write_first:
            self._write_frame()
        progress = Progress(total_orbits=cfg.run.orbits, start_orbits=start_step / plan.steps_per_orbit,
                            enabled=self.show_progress and self.rank == 0)
        step = start_step
        self._segment_start = start_step
        first_chunk = True
        while step < total:
            target = min((step // out_every + 1) * out_every, total)  # checkpoints fall on output steps
            options = "" if first_chunk else self._continuation
            if first_chunk and self.interactions.respa_inner == 1:
                options = f" start {start_step} stop {total}"
            self._execute(f"run {target - step}{options}")
            first_chunk = False
            step = target
            if step % out_every == 0 or step == total:
                self._write_frame()
            if self.rank == 0:
                if step % ckpt_every == 0:
                    status["checkpoint"] = f"{deck.CHECKPOINT_STEM}.{step}.restart"
                    status["checkpoint_step"] = step
                    self._remove_old_checkpoints(keep=status["checkpoint"])
                status.update(step=step, orbits_done=step / plan.steps_per_orbit, updated=time.time())
                _write_json_atomic(self.out_dir / STATUS_NAME, status)
                progress.update(step / plan.steps_per_orbit)
        progress.close()
        if self.rank == 0:
            status.update(state="done", step=step, orbits_done=step / plan.steps_per_orbit)
            _write_json_atomic(self.out_dir / STATUS_NAME, status)
            self._write_snapshot()

    @property
    def _continuation(self) -> str:
        """Options of `run` for a chunk that continues the previous one.

        Verlet: no re-initialisation (pre no), and start/stop of the whole segment so fix deform's tilt is that of
        one continuous run. rRESPA refuses pre no, so each chunk is set up anew (as the standalone deck's
        `run N every M NULL` does); fix deform then restarts its constant tilt velocity from the current tilt,
        which is the same motion."""
        if self.interactions.respa_inner > 1:
            return " post no"
        return f" start {self._segment_start} stop {self.interactions.schedule.total_steps} pre no post no"

    def _remove_old_checkpoints(self, keep: str) -> None:
        for path in self.out_dir.glob(f"{deck.CHECKPOINT_STEM}.*.restart"):
            if path.name != keep:
                path.unlink(missing_ok=True)

    def _write_snapshot(self) -> None:
        from ringlmp.analysis.figures import plot_snapshot
        import h5py
        with h5py.File(self.trajectory_path, "r") as h5file:
            ring = h5file[h5md_writer.PARTICLE_GROUP]
            plot_snapshot(ring["position/value"][-1], ring["radius"][:], ring["box/edges/value"][-1],
                          self.out_dir / SNAPSHOT_NAME)
