"""A run folder's files and the rules that keep them safe: one writer (a lock), no silent overwrite, status updates
that are atomic and never left half written, and the checks a resume must pass (docs/design.md, "Guarantees").

Layout: config.toml (the run's config, absolute paths), in.lmp + initial.data (the standalone deck), trajectory.h5,
log.lammps, status.json (progress, and the statepoint id of the physics the run started with: a resume refuses a
config.toml edited into other physics even when the trajectory is gone), checkpoint.<step>.restart (the last good
one), snapshot.png, and .lock while a process owns the folder.
"""

from __future__ import annotations

import fcntl
import json
import os
import threading
import shutil
import tomllib
from pathlib import Path

from ringlmp.config import Config, ConfigError, from_record, load_record
from ringlmp.io.h5md import recorded_config_toml
from ringlmp.model.statepoint import statepoint_id

CONFIG_NAME = "config.toml"
TRAJECTORY_NAME = "trajectory.h5"
STATUS_NAME = "status.json"
LOG_NAME = "log.lammps"
SNAPSHOT_NAME = "snapshot.png"
LOCK_NAME = ".lock"
CHECKPOINT_GLOB = "checkpoint.*.restart"


class RunFolderError(RuntimeError):
    """A run folder is in use, would be overwritten, or cannot be resumed as asked."""


# the fields of status.json that resume arithmetic reads, and their JSON types
STATUS_FIELD_TYPES = {"step": (int, float), "checkpoint": (str,), "state": (str,), "orbits_done": (int, float),
                      "statepoint": (str,)}


def read_status(out_dir: Path) -> dict:
    """The run's status.json ({} if absent); RunFolderError naming the file if it is corrupt."""
    path = Path(out_dir) / STATUS_NAME
    if not path.is_file():
        return {}
    try:
        status = json.loads(path.read_text())
    except (OSError, ValueError) as err:
        raise RunFolderError(f"{path} is corrupt ({err}); move it away to resume from the newest checkpoint") from None
    if not isinstance(status, dict):
        raise RunFolderError(f"{path} is corrupt (not a JSON object); move it away to resume from the newest "
                             "checkpoint")
    for key, kinds in STATUS_FIELD_TYPES.items():
        if status.get(key) is not None and (not isinstance(status[key], kinds) or isinstance(status[key], bool)):
            raise RunFolderError(f"{path} is corrupt ({key} = {status[key]!r}: must be "
                                 f"{' or '.join(kind.__name__ for kind in kinds)}); move it away to resume from the "
                                 "newest checkpoint")
    return status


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


DISK_MARGIN_BYTES = 1 << 20  # log.lammps, status.json and snapshot.png growth beyond a frame and a checkpoint


def disk_space_problem(out_dir: Path, frame_bytes: int, checkpoint_bytes: int) -> str | None:
    """Why the next output may not fit on the disk of `out_dir` (None if it fits): a frame and a checkpoint (the
    new one is written before the old one goes), twice over, plus DISK_MARGIN_BYTES."""
    free = shutil.disk_usage(out_dir).free
    needed = 2 * (frame_bytes + checkpoint_bytes) + DISK_MARGIN_BYTES
    if free >= needed:
        return None
    return (f"the disk of {out_dir} is nearly full ({free / 2**20:.2f} MiB free, the next frame and checkpoint "
            f"need {needed / 2**20:.2f} MiB with margin)")


def checkpoint_step(path: Path) -> int | None:
    """The LAMMPS step in a checkpoint's name checkpoint.<step>.restart, or None for another name."""
    parts = Path(path).name.split(".")
    return int(parts[1]) if len(parts) == 3 and parts[1].isdigit() else None


def kept_checkpoints(out_dir: Path) -> list[Path]:
    """The folder's checkpoint files checkpoint.<step>.restart (the newest and the sparse older set), by step."""
    return sorted((p for p in Path(out_dir).glob(CHECKPOINT_GLOB) if checkpoint_step(p) is not None),
                  key=checkpoint_step)


def newest_checkpoint(out_dir: Path) -> Path | None:
    """The checkpoint file with the highest step in the folder (None if there is none)."""
    kept = kept_checkpoints(out_dir)
    return kept[-1] if kept else None


class FolderLock:
    """An exclusive lock on a run folder (flock on .lock): one process writes a run folder at a time."""

    def __init__(self, out_dir: Path):
        self.path = Path(out_dir) / LOCK_NAME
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


RESULT_FILES = (TRAJECTORY_NAME, STATUS_NAME, LOG_NAME)
INPUT_FILES = (CONFIG_NAME, "in.lmp", "initial.data")


def existing_run_files(out_dir: Path, config_toml: str | None = None) -> list[str]:
    """Names of files a fresh run would overwrite or delete: results and checkpoints, and the inputs (config.toml,
    in.lmp, initial.data) unless config.toml already holds `config_toml` (the same run's input, e.g. a campaign's)."""
    out_dir = Path(out_dir)
    names = [name for name in RESULT_FILES if (out_dir / name).exists()]
    names += sorted(p.name for p in out_dir.glob(CHECKPOINT_GLOB))
    config_path = out_dir / CONFIG_NAME
    same_input = config_toml is not None and config_path.is_file() and config_path.read_text() == config_toml
    if not same_input:
        names += [name for name in INPUT_FILES if (out_dir / name).exists()]
    return names


def refuse_overwrite(out_dir: Path, config_toml: str | None = None) -> None:
    """RunFolderError if a fresh run (of a config with TOML text `config_toml`) would overwrite files in `out_dir`."""
    present = existing_run_files(out_dir, config_toml)
    if present:
        state = ""
        try:
            state = read_status(out_dir).get("state", "")
        except RunFolderError:
            pass
        what = f"a {state} run" if state else "run files"
        raise RunFolderError(f"{out_dir} already holds {what} ({', '.join(present[:4])}"
                             f"{', ...' if len(present) > 4 else ''}): resume it with `ringlmp run --resume "
                             f"{out_dir}`, choose another --out, or pass --force to replace it")


def clear_run_files(out_dir: Path) -> None:
    """Remove the run files of a previous run (asked for with --force)."""
    out_dir = Path(out_dir)
    partial = [p.name for p in out_dir.glob(f"{CHECKPOINT_GLOB}.partial")]
    for name in existing_run_files(out_dir) + partial + [SNAPSHOT_NAME, "dump.lammpstrj", ".plan.pickle"]:
        (out_dir / name).unlink(missing_ok=True)


# what a resume may change: run control (the ranks and their launcher too), the contact kernel (the same forces;
# its history carries over), the viscosity measurement (it changes no force) and the early stop at equilibrium
RUN_CONTROL_FIELDS = ("orbits", "output_interval", "checkpoint_interval", "ranks", "launcher", "contact_kernel",
                      "viscosity", "stop_after_equilibrium")
PHYSICS_CHANGE_HINT = "a resume continues the same physics; start a new run folder for new physics"


def resumed_config(out_dir: Path, requested: Config | None) -> Config:
    """The config to resume with: the folder's stored config, with the run control (orbits, output, checkpoint
    intervals, ranks) of `requested` if given. RunFolderError naming the first field if `requested` changes the
    physics or the timestep, or if the stored config was edited into different physics than the trajectory's."""
    saved = Path(out_dir) / CONFIG_NAME
    if not saved.is_file():
        raise RunFolderError(f"cannot resume: {saved} does not exist (no run was started in {out_dir})")
    try:
        stored = load_record(saved)
    except ConfigError as err:
        raise RunFolderError(f"cannot resume {out_dir}: its {CONFIG_NAME} is invalid: {err}") from None
    recorded = _recorded_config(out_dir)
    if recorded is not None:
        _refuse_changes(recorded, stored, f"{saved} was edited after the run started")
    started_as = read_status(out_dir).get("statepoint")
    if started_as is not None and started_as != statepoint_id(stored):
        raise RunFolderError(f"cannot resume: {saved} was edited after the run started (its physics has statepoint "
                             f"{statepoint_id(stored)}, the run's is {started_as}, status.json); "
                             f"{PHYSICS_CHANGE_HINT}")
    if requested is None:
        return stored
    _refuse_changes(stored, requested, "the given config differs from the run's")
    run = requested.to_dict()["run"]
    return stored.replace(run={key: run[key] for key in RUN_CONTROL_FIELDS})


def _recorded_config(out_dir: Path) -> Config | None:
    """The config the run started with, from the trajectory's /parameters (None if unreadable)."""
    text = recorded_config_toml(Path(out_dir) / TRAJECTORY_NAME)  # also from a file cut short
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
