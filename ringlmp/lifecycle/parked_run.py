"""A run's resume state, small enough to commit: a *parked* run folder holds the run's config.toml, its status.json
(without the process that wrote it) and its newest checkpoint compressed (checkpoint.<step>.restart.xz). It is a
run folder: `ringlmp run --resume` on it (or on a run folder it was unparked into) expands the checkpoint and goes
on from that step with the same statepoint id, on any machine; the trajectory's frames before the step stay where
they were committed (the campaign's per-frame rows), the resumed trajectory starts at the step.

Parking again replaces the folder's checkpoint with the newer one, so a folder kept in git holds one state per run.
A finished run parks as its record (config.toml and status.json, state "done", no checkpoint): a fresh clone
then knows it is done and does not run it again. The record keeps the run's last frame too (last_frame.h5.xz, a
one-frame trajectory, ~2.5 MB for 30 000 particles, written once per finished state), so the state a run ended in
(a report's snapshot grid, any analysis of one frame) outlives the machine that has its trajectory.
"""

from __future__ import annotations

import lzma
import os
import shutil
import tempfile
from pathlib import Path

from ringlmp.io.folder_layout import (CHECKPOINT_GLOB, LAST_FRAME_NAME, PARKED_SUFFIX, TRAJECTORY_NAME,
                                      checkpoint_step)
from ringlmp.io import h5md
from ringlmp.lifecycle.run_folder import RunFolder, RunFolderError, write_json_atomic

PARKED_GLOB = CHECKPOINT_GLOB + PARKED_SUFFIX
PARKED_LAST_FRAME = LAST_FRAME_NAME + PARKED_SUFFIX
LAST_FRAME_OF = "last_frame_of_step"  # a done record's status field: the run's step when its last frame was parked
PROCESS_FIELDS = ("pid", "host")  # status.json fields of the process that wrote it: meaningless on another machine
CHUNK_BYTES = 1 << 22


def parked_checkpoint(folder: Path) -> Path | None:
    """The newest compressed checkpoint in `folder` (None if there is none)."""
    found = [(checkpoint_step(p.with_suffix("")), p) for p in Path(folder).glob(PARKED_GLOB)]
    found = [(step, p) for step, p in found if step is not None]
    return max(found)[1] if found else None


def parked_step(folder: Path) -> int | None:
    """The LAMMPS step of the folder's parked checkpoint (None if there is none)."""
    path = parked_checkpoint(folder)
    return None if path is None else checkpoint_step(path.with_suffix(""))


def _copy_compressed(source: Path, target: Path) -> None:
    partial = target.with_name(target.name + ".partial")
    try:
        with open(source, "rb") as raw, lzma.open(partial, "wb", preset=6) as packed:
            shutil.copyfileobj(raw, packed, CHUNK_BYTES)
        os.replace(partial, target)
    finally:
        partial.unlink(missing_ok=True)  # a failed copy leaves nothing beside the target


def _copy_expanded(source: Path, target: Path) -> None:
    partial = target.with_name(target.name + ".partial")
    try:
        with lzma.open(source, "rb") as packed, open(partial, "wb") as raw:
            shutil.copyfileobj(packed, raw, CHUNK_BYTES)
        os.replace(partial, target)
    finally:
        partial.unlink(missing_ok=True)


def park(run_dir: Path, into: Path, failure: str | None = None) -> Path:
    """Write the resume state of the stopped run in `run_dir` into the folder `into` (created; its older parked
    checkpoints removed); return the compressed checkpoint. failure: the run failed, for this reason (what the
    campaign's launch record says when the run's own status could not record it, e.g. an MPI rank that died).
    RunFolderError if a process holds the run or it has no checkpoint."""
    run, into = RunFolder(run_dir), Path(into)
    run.lock.acquire()  # refuses a run that is still going: park a stopped run (ringlmp sweep park stops it first)
    try:
        checkpoint = run.newest_checkpoint()
        status = run.read_status()
        if status.get("checkpoint"):
            named = run.path / str(status["checkpoint"])
            checkpoint = named if named.is_file() else checkpoint
        if checkpoint is None:
            raise RunFolderError(f"cannot park {run.path}: it has no checkpoint")
        into.mkdir(parents=True, exist_ok=True)
        target = into / (checkpoint.name + PARKED_SUFFIX)
        if not target.is_file():
            _copy_compressed(checkpoint, target)
        # a failed run stays failed (with its error): a fresh clone's sweep skips it as this machine's does, unless
        # asked to retry (--retry-failed); every other stopped run resumes there
        if failure is not None:
            status = {**status, "state": "failed", "error": failure}
        state = status.get("state") if status.get("state") in ("done", "failed") else "killed"
        _write_record(run, into, {**status, "checkpoint": checkpoint.name, "step": checkpoint_step(checkpoint),
                                      "state": state}, keep=target)
        (into / PARKED_LAST_FRAME).unlink(missing_ok=True)  # a done record's frame, from before the run went on
        return target
    finally:
        run.lock.release()


def park_done(run_dir: Path, into: Path) -> Path | None:
    """Record the finished run of `run_dir` in the folder `into`: its config.toml and status.json (state "done",
    without the process), its last frame (last_frame.h5.xz, made once per finished state from its trajectory if
    that is here and its last frame reads; a frame of an earlier state is dropped), any parked checkpoint removed;
    return the parked last frame (None if there is none). RunFolderError if the run is not done."""
    run, into = RunFolder(run_dir), Path(into)
    status = {key: value for key, value in run.read_status().items() if key != LAST_FRAME_OF}
    if status.get("state") != "done":
        raise RunFolderError(f"cannot record {run.path} as done: its state is {status.get('state')!r}")
    into.mkdir(parents=True, exist_ok=True)
    frame = into / PARKED_LAST_FRAME
    if not (frame.is_file() and _frame_of_step(into) == status.get("step")):  # the same bytes are not rewritten
        frame.unlink(missing_ok=True)
        _park_last_frame(run.path, frame)
    kept = frame.is_file()
    _write_record(run, into, {**status, LAST_FRAME_OF: status.get("step")} if kept else status, keep=None)
    return frame if kept else None


def _frame_of_step(record: Path):
    """The run's step when the record's last frame was parked (None if unknown or the record unreadable)."""
    try:
        return RunFolder(record).read_status().get(LAST_FRAME_OF)
    except (OSError, ValueError, RunFolderError):
        return None


def _park_last_frame(run_dir: Path, frame: Path) -> None:
    """`frame` (last_frame.h5.xz): the last frame alone of the run's trajectory, compressed, made in the run folder
    (never in the record's); nothing if the trajectory is not on this machine or its last frame does not read, or
    the copy fails: the record matters more than its picture, and parking goes on."""
    trajectory = run_dir / TRAJECTORY_NAME
    if not trajectory.is_file():
        return
    try:
        with tempfile.TemporaryDirectory(dir=run_dir) as scratch:
            plain = Path(scratch) / LAST_FRAME_NAME
            h5md.last_frame(trajectory, plain)
            _copy_compressed(plain, frame)
    except (OSError, KeyError, ValueError, lzma.LZMAError):
        frame.unlink(missing_ok=True)


def _write_record(run: RunFolder, into: Path, status: dict, keep: Path | None) -> None:
    """`into`'s config.toml from the run's, its status.json (`status` without the process fields), and no parked
    checkpoint but `keep`."""
    parked = RunFolder(into)
    shutil.copyfile(run.config_file, parked.config_file)
    write_json_atomic(parked.status_file, {key: value for key, value in status.items() if key not in PROCESS_FIELDS})
    for old in into.glob(PARKED_GLOB):
        if old != keep:
            old.unlink()


def parked_done(folder: Path) -> bool:
    """Whether `folder` records a finished run (park_done)."""
    parked = RunFolder(folder)
    return parked.status_file.is_file() and parked.read_status().get("state") == "done" \
        and parked_checkpoint(parked.path) is None


def expand(run_dir: Path) -> Path | None:
    """Decompress the folder's parked checkpoint beside it if no plain checkpoint is as new; return the plain one
    (None if nothing was parked or a newer plain checkpoint exists)."""
    run_dir = Path(run_dir)
    packed = parked_checkpoint(run_dir)
    if packed is None:
        return None
    plain = RunFolder(run_dir).newest_checkpoint()
    if plain is not None and checkpoint_step(plain) >= checkpoint_step(packed.with_suffix("")):
        return None
    target = packed.with_suffix("")
    _copy_expanded(packed, target)
    return target


def unpark(parked_dir: Path, run_dir: Path) -> bool:
    """Give the run folder `run_dir` the parked state of `parked_dir` unless it already has a checkpoint at or past
    the parked step (a finished run's record: unless it has a status of its own); return whether it did. The
    campaign's own config.toml in run_dir, if any, is kept (its run control may ask for more orbits; its physics is
    the parked run's, the statepoint id says so)."""
    parked, run = RunFolder(parked_dir), RunFolder(run_dir)
    parked_dir, run_dir = parked.path, run.path
    if parked_done(parked_dir):
        if run.status_file.is_file():
            return False  # the run folder has its own record (this machine ran it, or runs it now)
        run_dir.mkdir(parents=True, exist_ok=True)
    else:
        step = parked_step(parked_dir)
        if step is None:
            return False
        plain = run.newest_checkpoint()
        if plain is not None and checkpoint_step(plain) >= step:
            return False
        run_dir.mkdir(parents=True, exist_ok=True)
        packed = parked_checkpoint(parked_dir)
        _copy_expanded(packed, run_dir / packed.with_suffix("").name)
    if not run.config_file.is_file():
        shutil.copyfile(parked.config_file, run.config_file)
    run.write_status(parked.read_status())
    if parked_done(parked_dir) and (parked_dir / PARKED_LAST_FRAME).is_file():
        try:  # after the record: a damaged frame costs the picture, never the record
            _copy_expanded(parked_dir / PARKED_LAST_FRAME, run_dir / LAST_FRAME_NAME)
        except (OSError, EOFError, lzma.LZMAError):
            (run_dir / LAST_FRAME_NAME).unlink(missing_ok=True)
    return True
