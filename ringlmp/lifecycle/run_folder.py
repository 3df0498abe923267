"""A run folder: the one object that owns its files (names from ringlmp.io.folder_layout), its lock, its status,
its checkpoints (kept, set aside, refused when foreign) and the repair of its trajectory after a crash, with the
rules that keep them safe: one writer (a lock), no silent overwrite, status updates that are atomic and never left
half written, and the checks a resume must pass (docs/design.md, "Guarantees").
"""

from __future__ import annotations

import fcntl
import json
import os
import shutil
import sys
import threading
import tomllib
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ringlmp.config import Config, ConfigError, from_record, load_record
from ringlmp.io import folder_layout as layout
from ringlmp.io import h5md
from ringlmp.io.h5md import TrajectoryError, recorded_config_toml
from ringlmp.model.statepoint import statepoint_id

CHECKPOINT_POSITION_TOLERANCE = 1e-6  # m, a checkpoint's positions against the frame written at its step
DISK_MARGIN_BYTES = 1 << 20  # log.lammps, status.json and snapshot.png growth beyond a frame and a checkpoint


class RunFolderError(RuntimeError):
    """A run folder is in use, would be overwritten, or cannot be resumed as asked."""


# the fields of status.json that resume arithmetic reads, and their JSON types
STATUS_FIELD_TYPES = {"step": (int, float), "checkpoint": (str,), "state": (str,), "orbits_done": (int, float),
                      "statepoint": (str,)}
# what a resume may change: run control (the ranks and their launcher too), the contact kernel (the same forces;
# its history carries over), the viscosity measurement (it changes no force), the early stop at equilibrium and the
# neighbour skin (the same pairs interact; a hot layer's resume needs a larger one)
RUN_CONTROL_FIELDS = ("orbits", "output_interval", "checkpoint_interval", "ranks", "launcher", "contact_kernel",
                      "viscosity", "stop_after_equilibrium", "neighbor_skin")
PHYSICS_CHANGE_HINT = "a resume continues the same physics; start a new run folder for new physics"


@dataclass(frozen=True)
class ResumePoint:
    """Where a segment starts: from `checkpoint` (a file name in the run folder; None: from the rendered initial
    state at step 0), keeping the trajectory's frames up to step `intact_through` as written (None: the frames up to
    the checkpoint; -1: none). Decided once per segment by the process that holds the folder's lock, before any
    rank starts: ranks that each read the folder race rank 0's repairs of it."""
    checkpoint: str | None
    intact_through: int | None

    def worker_arguments(self) -> list[str]:
        """The point as ringlmp.lifecycle.mpi_worker's options."""
        return ([f"--checkpoint={self.checkpoint}"] if self.checkpoint else []) + \
            ([f"--intact-through={self.intact_through}"] if self.intact_through is not None else [])


FRESH_START = ResumePoint(None, None)


STATUS_WRITES = threading.RLock()  # one status.json writer at a time in this process (the orphan guard keeps it)


def write_json_atomic(path: Path, data: dict) -> None:
    """Replace `path` by `data` as JSON in one rename (a temporary name per process and thread); the temporary file
    is removed if writing fails."""
    tmp = path.with_name(f"{path.name}.{os.getpid()}.{threading.get_ident()}.tmp")
    try:
        tmp.write_text(json.dumps(data, indent=2))
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


def write_json_in_place(path: Path, data: dict) -> None:
    """Overwrite `path` with `data` as JSON without a temporary file: the fallback of a full disk, where a status
    of a few hundred bytes still fits in the blocks the old one holds (not atomic; read_status names a torn one)."""
    with open(path, "r+" if path.exists() else "w") as handle:
        handle.write(json.dumps(data, indent=2))
        handle.truncate()


class FolderLock:
    """An exclusive lock on a run folder (flock on .lock): one process writes a run folder at a time."""

    def __init__(self, out_dir: Path):
        self.path = Path(out_dir) / layout.LOCK_NAME
        self._handle = None

    def acquire(self) -> None:
        try:
            self.path.parent.mkdir(parents=True, exist_ok=True)
            handle = open(self.path, "a+")
        except OSError as err:
            raise RunFolderError(f"cannot write {self.path.parent} ({err.strerror}): a run needs a writable folder; "
                                 "copy a run folder somewhere writable to resume it, or choose another --out") from None
        try:
            fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            handle.seek(0)
            owner = handle.read().strip() or "another process"
            handle.close()
            raise RunFolderError(f"{self.path.parent} is in use by {owner}: one run writes a folder at a time "
                                 "(wait for it, or choose another --out)") from None
        handle.seek(0)
        handle.truncate()
        handle.write(f"pid {os.getpid()}")
        handle.flush()
        self._handle = handle

    def release(self) -> None:
        if self._handle is not None:
            self._handle.close()
            self._handle = None

    def fileno(self) -> int:
        """The locked descriptor (a child given it keeps the folder locked while it lives)."""
        return self._handle.fileno()

    @property
    def held(self) -> bool:
        return self._handle is not None


class RunFolder:
    """The files of one run folder and what may be done to them (path: the folder; it need not exist yet)."""

    def __init__(self, path: str | Path):
        self.path = Path(path).resolve()
        self.lock = FolderLock(self.path)

    def __repr__(self) -> str:
        return f"RunFolder({str(self.path)!r})"

    # ---- names -------------------------------------------------------------------------------------------------
    @property
    def config_file(self) -> Path:
        return self.path / layout.CONFIG_NAME

    @property
    def deck_file(self) -> Path:
        return self.path / layout.DECK_NAME

    @property
    def data_file(self) -> Path:
        return self.path / layout.DATA_NAME

    @property
    def trajectory(self) -> Path:
        return self.path / layout.TRAJECTORY_NAME

    @property
    def status_file(self) -> Path:
        return self.path / layout.STATUS_NAME

    @property
    def log_file(self) -> Path:
        return self.path / layout.LOG_NAME

    @property
    def snapshot_file(self) -> Path:
        return self.path / layout.SNAPSHOT_NAME

    @property
    def plan_file(self) -> Path:
        return self.path / layout.PLAN_NAME

    def checkpoint(self, step: int | str, partial: bool = False) -> Path:
        """checkpoint.<step>.restart (.partial while LAMMPS writes it; step "*" gives the deck's pattern)."""
        return self.path / layout.checkpoint_name(step, partial)

    def write_inputs(self, plan) -> Path:
        """config.toml, initial.data and the standalone deck in.lmp of `plan` (a model.plan.RunPlan); the deck's
        path."""
        from ringlmp.engine import deck  # the deck's templates and the start's readers: not for `sweep status`
        from ringlmp.model.initial_state import initial_particles
        self.path.mkdir(parents=True, exist_ok=True)
        self.config_file.write_text(plan.config.to_toml())
        deck.write_data_file(self.data_file, plan, initial_particles(plan.config))
        self.deck_file.write_text(deck.render_deck(plan, standalone=True))
        return self.deck_file

    # ---- status ------------------------------------------------------------------------------------------------
    def read_status(self) -> dict:
        """The run's status.json ({} if absent); RunFolderError naming the file if it is corrupt."""
        path = self.status_file
        if not path.is_file():
            return {}
        try:
            status = json.loads(path.read_text())
        except (OSError, ValueError) as err:
            raise RunFolderError(f"{path} is corrupt ({err}); move it away to resume from the newest "
                                 "checkpoint") from None
        if not isinstance(status, dict):
            raise RunFolderError(f"{path} is corrupt (not a JSON object); move it away to resume from the newest "
                                 "checkpoint")
        for key, kinds in STATUS_FIELD_TYPES.items():
            if status.get(key) is not None and (not isinstance(status[key], kinds) or isinstance(status[key], bool)):
                raise RunFolderError(f"{path} is corrupt ({key} = {status[key]!r}: must be "
                                     f"{' or '.join(kind.__name__ for kind in kinds)}); move it away to resume from "
                                     "the newest checkpoint")
        return status

    def write_status(self, status: dict) -> None:
        """Replace status.json in one rename (one writer at a time: STATUS_WRITES)."""
        with STATUS_WRITES:
            write_json_atomic(self.status_file, status)

    def record_failure(self, status: dict, state: str, reason: str, when: float) -> None:
        """status.json with `status` (over what is on disk) marked `state` ("failed", "killed") for `reason`; best
        effort: in place when a full disk refuses the temporary file, silent when even that fails."""
        try:
            status = {**self.read_status(), **status}
        except RunFolderError:
            status = dict(status)
        status.update(state=state, error=reason, updated=when)
        with STATUS_WRITES:
            try:
                write_json_atomic(self.status_file, status)
            except OSError:
                try:
                    write_json_in_place(self.status_file, status)
                except OSError:
                    pass

    # ---- checkpoints -------------------------------------------------------------------------------------------
    def kept_checkpoints(self) -> list[Path]:
        """The folder's checkpoint files checkpoint.<step>.restart (the newest and the sparse older set), by step."""
        return sorted((p for p in self.path.glob(layout.CHECKPOINT_GLOB) if layout.checkpoint_step(p) is not None),
                      key=layout.checkpoint_step)

    def newest_checkpoint(self) -> Path | None:
        """The checkpoint file with the highest step in the folder (None if there is none)."""
        kept = self.kept_checkpoints()
        return kept[-1] if kept else None

    def keep_checkpoint(self, step: int, retained_every: int, status: dict) -> None:
        """Give the complete restart file (LAMMPS wrote it as .partial) its name, on disk before the rename, so a
        checkpoint.<step>.restart is never a half-written one; `status` names it and is written, then the older
        ones go but every `retained_every`-th step's, from which frames a crash cut away are recomputed."""
        name = layout.checkpoint_name(step)
        partial = self.checkpoint(step, partial=True)
        with open(partial, "rb") as handle:
            os.fsync(handle.fileno())
        os.replace(partial, self.path / name)
        status.update(checkpoint=name, checkpoint_step=step)
        self.write_status(status)  # status names the new checkpoint before the old one goes
        for path in self.kept_checkpoints():
            if path.name != name and layout.checkpoint_step(path) % retained_every != 0:
                path.unlink(missing_ok=True)

    def drop_partial_checkpoint(self, step: int) -> None:
        """Remove the restart file LAMMPS wrote at `step` before it was kept (a blow-up: never resumed from)."""
        self.checkpoint(step, partial=True).unlink(missing_ok=True)

    def set_aside_unreadable_checkpoints(self, restart_problem) -> None:
        """Remove leftover .partial checkpoints. Without a status.json naming the checkpoint (it was lost), the
        newest checkpoint may be one a crash or a full disk cut short: rename each that LAMMPS cannot read
        (`restart_problem(path)`: the reason, or None), newest first, to <name>.unreadable until one reads, so the
        run resumes from the newest good one and nothing is deleted."""
        for partial in self.path.glob(layout.checkpoint_name("*", partial=True)):
            partial.unlink()  # a write a kill cut short (or finished but never named): never resumed from
        if self.read_status().get("checkpoint"):
            return
        while (newest := self.newest_checkpoint()) is not None:
            problem = restart_problem(newest)
            if problem is None:
                return
            aside = newest.with_name(newest.name + layout.UNREADABLE_SUFFIX)
            os.replace(newest, aside)
            print(f"ringlmp: {newest} cannot be read ({problem}); kept as {aside.name}, trying the one before",
                  file=sys.stderr)

    def resume_point(self) -> ResumePoint:
        """Where a resume starts: status.json's checkpoint, else the newest in the folder; if the trajectory lost
        frames past an older step (a cut, a crash mid-write), the newest kept checkpoint at or before its last
        intact frame, so every lost frame is recomputed; from step 0 if there is no checkpoint or none early
        enough. RunFolderError if status.json names a checkpoint that is gone."""
        name = self.read_status().get("checkpoint")
        if name and not (self.path / name).is_file():
            raise RunFolderError(f"cannot resume {self.path}: its checkpoint {name} is missing")
        if not name:
            newest = self.newest_checkpoint()
            name = newest.name if newest is not None else None
        steps = h5md.frame_steps(self.trajectory)  # None: no trajectory (a parked run): frames are not sought
        intact_through = None if steps is None else int(steps[-1]) if len(steps) else -1
        if steps is None or (name is not None and layout.checkpoint_step(name) <= intact_through):
            return ResumePoint(name, intact_through)
        early = [path for path in self.kept_checkpoints() if layout.checkpoint_step(path) <= intact_through]
        return ResumePoint(early[-1].name if early else None, intact_through)  # kept_checkpoints: in step order

    def refuse_a_foreign_checkpoint(self, checkpoint: str, step: int, positions: np.ndarray, n_particles: int) -> None:
        """RunFolderError before the trajectory is touched if the checkpoint is not this run's: the state it gave
        (at `step`, `positions` in m, Hill frame) is not at the step its name says, or not the particles the
        trajectory recorded at that step (another run's checkpoint copied in). Positions are compared to
        CHECKPOINT_POSITION_TOLERANCE: the frame was written from this very state."""
        named = layout.checkpoint_step(checkpoint)
        refusal = f"cannot resume {self.path} from {checkpoint}"
        keep = "nothing was changed; move that checkpoint away to resume from an older one"
        if named is not None and named != step:
            raise RunFolderError(f"{refusal}: it holds step {step}, not {named}; {keep}")
        try:
            recorded = h5md.Trajectory(self.trajectory)
            steps, n_recorded = recorded.steps, len(recorded.radius)
        except (OSError, KeyError, ValueError, TrajectoryError):
            return  # no readable record to compare with: the trajectory is rebuilt from the checkpoint
        if n_recorded != n_particles:
            raise RunFolderError(f"{refusal}: it holds {n_particles} particles, the trajectory "
                                 f"{n_recorded}; {keep}")
        at_step = np.flatnonzero(steps == step)
        if len(at_step):
            offset = np.max(np.abs(recorded[int(at_step[-1])].positions_hill - positions))
            if offset > CHECKPOINT_POSITION_TOLERANCE:
                raise RunFolderError(f"{refusal}: its particles are up to {offset:.3g} m from the trajectory's "
                                     f"frame at step {step} (another run's checkpoint?); {keep}")

    # ---- the trajectory ----------------------------------------------------------------------------------------
    def set_aside_trajectory(self) -> None:
        """A run that starts from step 0 keeps a trajectory already there with no intact frame (a resume that found
        no checkpoint and an unreadable file) as trajectory.before-restart-<n>.h5: nothing written is lost."""
        if not self.trajectory.exists():
            return
        n = 0
        while (aside := self.path / layout.TRAJECTORY_ASIDE.format(n=n)).exists():
            n += 1
        os.replace(self.trajectory, aside)
        print(f"ringlmp: {self.path} has no checkpoint to resume from: starting at step 0, its trajectory kept as "
              f"{aside.name}", file=sys.stderr)

    def repair_trajectory(self, through: int, rebuild_record) -> None:
        """Keep the trajectory's frames up to step `through` (a crash's half-written one goes); copy them into a
        fresh file if the crash left the file cut short, open or damaged. rebuild_record: (radii, masses,
        parameters, config_toml, creator_version) of the fresh file's record, asked only when one is needed."""
        path = self.trajectory
        reason = None if path.is_file() else "missing"
        if reason is None and h5md.needs_salvage(path):
            reason = "cut short or left open by a crash"
        if reason is None:
            try:
                h5md.truncate_after(path, through)
            except (OSError, KeyError, ValueError, TrajectoryError) as err:
                reason = f"damaged ({str(err).splitlines()[0]})"
        if reason is not None:
            radii, masses, parameters, config_toml, creator_version = rebuild_record()
            kept = h5md.rebuild(path, through, radii, masses, parameters, config_toml,
                                creator_version=creator_version)
            unread = f"; {kept.unreadable} could not be read" if kept.unreadable else ""
            print(f"ringlmp: {path} was {reason}; kept aside as {kept.damaged.name}, rebuilt with its "
                  f"{kept.frames} intact frames{unread}", file=sys.stderr)

    def mark_recomputed(self, first_step: int, last_step: int, checkpoint_step: int) -> None:
        """Record in the trajectory that its frames first_step..last_step are recomputed from checkpoint_step's."""
        h5md.mark_recomputed(self.trajectory, first_step, last_step, checkpoint_step)
        print(f"ringlmp: {self.trajectory} lost its frames after step {first_step - 1}: recomputing them from step "
              f"{checkpoint_step} (recorded in /particles/ring attrs 'recomputed')", file=sys.stderr)

    # ---- a fresh run, a resume ---------------------------------------------------------------------------------
    def disk_space_problem(self, frame_bytes: int, checkpoint_bytes: int) -> str | None:
        """Why the next output may not fit on the folder's disk (None if it fits): a frame and a checkpoint (the
        new one is written before the old one goes), twice over, plus DISK_MARGIN_BYTES."""
        free = shutil.disk_usage(self.path).free
        needed = 2 * (frame_bytes + checkpoint_bytes) + DISK_MARGIN_BYTES
        if free >= needed:
            return None
        return (f"the disk of {self.path} is nearly full ({free / 2**20:.2f} MiB free, the next frame and "
                f"checkpoint need {needed / 2**20:.2f} MiB with margin)")

    def existing_run_files(self, config_toml: str | None = None) -> list[str]:
        """Names of files a fresh run would overwrite or delete: results and checkpoints, and the inputs
        (config.toml, in.lmp, initial.data) unless config.toml already holds `config_toml` (the same run's input,
        e.g. a campaign's)."""
        names = [name for name in layout.RESULT_FILES if (self.path / name).exists()]
        names += sorted(p.name for p in self.path.glob(layout.CHECKPOINT_GLOB))
        same_input = (config_toml is not None and self.config_file.is_file()
                      and self.config_file.read_text() == config_toml)
        if not same_input:
            names += [name for name in layout.INPUT_FILES if (self.path / name).exists()]
        return names

    def refuse_overwrite(self, config_toml: str | None = None) -> None:
        """RunFolderError if a fresh run (of a config with TOML text `config_toml`) would overwrite files here."""
        present = self.existing_run_files(config_toml)
        if present:
            state = ""
            try:
                state = self.read_status().get("state", "")
            except RunFolderError:
                pass
            what = f"a {state} run" if state else "run files"
            raise RunFolderError(f"{self.path} already holds {what} ({', '.join(present[:4])}"
                                 f"{', ...' if len(present) > 4 else ''}): resume it with `ringlmp run --resume "
                                 f"{self.path}`, choose another --out, or pass --force to replace it")

    def clear(self) -> None:
        """Remove the run files of a previous run (asked for with --force)."""
        partial = [p.name for p in self.path.glob(layout.checkpoint_name("*", partial=True))]
        for name in self.existing_run_files() + partial + [layout.SNAPSHOT_NAME, layout.DUMP_NAME, layout.PLAN_NAME]:
            (self.path / name).unlink(missing_ok=True)

    def resumed_config(self, requested: Config | None) -> Config:
        """The config to resume with: the folder's stored config, with the run control (orbits, output, checkpoint
        intervals, ranks) of `requested` if given. RunFolderError naming the first field if `requested` changes
        the physics or the timestep, or if the stored config was edited into different physics than the
        trajectory's."""
        saved = self.config_file
        if not saved.is_file():
            raise RunFolderError(f"cannot resume: {saved} does not exist (no run was started in {self.path})")
        try:
            stored = load_record(saved)
        except ConfigError as err:
            raise RunFolderError(f"cannot resume {self.path}: its {layout.CONFIG_NAME} is invalid: {err}") from None
        recorded = self._recorded_config()
        if recorded is not None:
            _refuse_changes(recorded, stored, f"{saved} was edited after the run started")
        started_as = self.read_status().get("statepoint")
        if started_as is not None and started_as != statepoint_id(stored):
            raise RunFolderError(f"cannot resume: {saved} was edited after the run started (its physics has "
                                 f"statepoint {statepoint_id(stored)}, the run's is {started_as}, status.json); "
                                 f"{PHYSICS_CHANGE_HINT}")
        if requested is None:
            return stored
        _refuse_changes(stored, requested, "the given config differs from the run's")
        run = requested.to_dict()["run"]
        return stored.replace(run={key: run[key] for key in RUN_CONTROL_FIELDS})

    def _recorded_config(self) -> Config | None:
        """The config the run started with, from the trajectory's /parameters (None if unreadable)."""
        text = recorded_config_toml(self.trajectory)  # also from a file cut short
        if text is None:
            return None
        try:
            return from_record(tomllib.loads(text))
        except Exception:  # noqa: BLE001 - an unreadable record is checked no further (the trajectory is rebuilt)
            return None


def _refuse_changes(before: Config, after: Config, why: str) -> None:
    old, new = before.to_dict(), after.to_dict()
    for section, values in old.items():
        fields = values.keys() if section != "run" else ("timestep",)
        for key in fields:
            if values.get(key) != new.get(section, {}).get(key):
                raise RunFolderError(f"cannot resume: {section}.{key} = {new.get(section, {}).get(key)!r} but the "
                                     f"run has {values.get(key)!r} ({why}); {PHYSICS_CHANGE_HINT}")
