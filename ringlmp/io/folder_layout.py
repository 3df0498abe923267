"""The names of a run folder's files, in one place: every module that opens a file of a run folder asks this layout
(ringlmp.lifecycle.run_folder.RunFolder adds the rules that keep them safe: lock, status, checkpoints, repair).

config.toml (the run's config, absolute paths), in.lmp + initial.data (the standalone deck and its particles),
trajectory.h5, log.lammps, status.json (progress, the statepoint id, the checkpoint to resume from),
checkpoint.<step>.restart (the newest and one per retained interval; written as .partial and renamed once
complete), snapshot.png, .plan.pickle (the run plan handed to MPI ranks), .lock while a process owns the folder; a
parked folder holds checkpoint.<step>.restart.xz instead of the restart file, a done run's parked record its last
frame (last_frame.h5.xz: a one-frame trajectory, last_frame.h5 once taken back into a run folder).
"""

from __future__ import annotations

from pathlib import Path

CONFIG_NAME = "config.toml"
DECK_NAME = "in.lmp"
DATA_NAME = "initial.data"
TRAJECTORY_NAME = "trajectory.h5"
LAST_FRAME_NAME = "last_frame.h5"  # a done run's last frame alone, kept with its parked record
STATUS_NAME = "status.json"
LOG_NAME = "log.lammps"
SNAPSHOT_NAME = "snapshot.png"
PLAN_NAME = ".plan.pickle"
LOCK_NAME = ".lock"
DUMP_NAME = "dump.lammpstrj"  # the standalone deck's dump
CHECKPOINT_STEM = "checkpoint"
CHECKPOINT_SUFFIX = ".restart"
PARTIAL_SUFFIX = ".partial"  # the driver's LAMMPS writes checkpoint.<step>.restart.partial; renamed once complete
UNREADABLE_SUFFIX = ".unreadable"  # a checkpoint LAMMPS cannot read, kept aside
PARKED_SUFFIX = ".xz"  # a parked (committed) checkpoint, compressed
CHECKPOINT_GLOB = f"{CHECKPOINT_STEM}.*{CHECKPOINT_SUFFIX}"
TRAJECTORY_ASIDE = "trajectory.before-restart-{n}.h5"  # a trajectory a restart from step 0 keeps aside

RESULT_FILES = (TRAJECTORY_NAME, STATUS_NAME, LOG_NAME)
INPUT_FILES = (CONFIG_NAME, DECK_NAME, DATA_NAME)


def checkpoint_name(lammps_step: int | str, partial: bool = False) -> str:
    """checkpoint.<step>.restart (with .partial while LAMMPS writes it); step "*" gives the deck's pattern."""
    return f"{CHECKPOINT_STEM}.{lammps_step}{CHECKPOINT_SUFFIX}" + (PARTIAL_SUFFIX if partial else "")


def checkpoint_step(path: Path | str) -> int | None:
    """The LAMMPS step in a checkpoint's name checkpoint.<step>.restart, or None for another name."""
    parts = Path(path).name.split(".")
    return int(parts[1]) if len(parts) == 3 and parts[0] == CHECKPOINT_STEM and parts[1].isdigit() else None


def trajectory_in(path: Path | str) -> Path:
    """The trajectory of a run folder, or `path` itself if it is not a folder (a trajectory file)."""
    path = Path(path)
    return path / TRAJECTORY_NAME if path.is_dir() else path
