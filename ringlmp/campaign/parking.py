"""Parking a campaign between machines: its unfinished runs stopped at their last checkpoint and their resume
states (ringlmp.lifecycle.parked_run) written where git keeps them, and taken back into the run directories on the next
machine before `ringlmp sweep` goes on. A parked state holds one checkpoint per run (the newest replaces the older),
so what a session adds to the repository is about one compressed checkpoint per unfinished run.

The parked states of a campaign file CAMPAIGN.toml live in parked/<campaign name>/<statepoint id>/ beside it, or
where --parked says.
"""

from __future__ import annotations

import os
import signal
import time
from dataclasses import dataclass
from pathlib import Path

from ringlmp.lifecycle import parked_run
from ringlmp.campaign import run_states
from ringlmp.campaign.spec import Campaign
from ringlmp.lifecycle.run_folder import RunFolder, RunFolderError

PARKED_DIRECTORY = "parked"
STOP_POLL_SECONDS = 2.0


@dataclass(frozen=True)
class ParkedRun:
    """One run's parked state: its statepoint id, the compressed checkpoint and its size in bytes."""

    statepoint: str
    checkpoint: Path
    size: int


def default_directory(campaign: Campaign) -> Path:
    """parked/<name> beside the campaign file (beside the campaign directory for an in-memory campaign)."""
    base = campaign.source.parent if campaign.source is not None else campaign.directory.parent
    return base / PARKED_DIRECTORY / campaign.name


def _process_ids(run: run_states.RunState) -> set[int]:
    """The pids that may still be running the run: its own (status.json, launch.json) and its executor's."""
    status = run_states.read_json(RunFolder(run.directory).status_file)
    launch = run_states.read_json(run.directory / run_states.LAUNCH_NAME)
    pids = {status.get("pid"), launch.get("pid"), launch.get("executor_pid")}
    return {int(pid) for pid in pids if isinstance(pid, int) and pid != os.getpid()}


def stop_runs(campaign: Campaign, timeout: float, log=print) -> None:
    """SIGTERM the campaign's live runs and their executors (a run stops after its current chunk, status
    "killed", at its last checkpoint) and wait until none lives; RunFolderError after `timeout` seconds."""
    live = {pid for run in run_states.states(campaign) if run.state == "running" for pid in _process_ids(run)
            if run_states.pid_alive(pid)}
    for pid in sorted(live):
        log(f"ringlmp sweep park: stopping process {pid}")
        try:
            os.kill(pid, signal.SIGTERM)
        except ProcessLookupError:
            pass
    deadline = time.monotonic() + timeout
    while any(run_states.pid_alive(pid) for pid in live):
        if time.monotonic() > deadline:
            raise RunFolderError(f"ringlmp sweep park: processes {sorted(p for p in live if run_states.pid_alive(p))} "
                                 f"still run after {timeout:g} s; stop them and park again")
        time.sleep(STOP_POLL_SECONDS)


def park(campaign: Campaign, into: Path | None = None, timeout: float = 3600.0, log=print) -> list[ParkedRun]:
    """Stop the campaign's live runs and park every run that has a checkpoint and is not done into
    `into`/<id>/ (default_directory; a failed one stays failed); a finished run leaves its record there instead (parked_run.park_done, so a
    fresh clone does not run it again). Return what was parked."""
    into = Path(into) if into is not None else default_directory(campaign)
    stop_runs(campaign, timeout, log)
    parked = []
    for run in run_states.states(campaign):
        if run.state == "done" and run.directory.is_dir():
            frame = parked_run.park_done(run.directory, into / run.statepoint.id)
            kept = f"with its last frame ({frame.stat().st_size / 1e6:.1f} MB)" if frame else "without a last frame"
            log(f"ringlmp sweep park: {run.statepoint.id} done at {run.orbits_done:.3g} orbits -> its record in "
                f"{into / run.statepoint.id}, {kept}")
            continue
        if not run.has_checkpoint:
            continue
        checkpoint = parked_run.park(run.directory, into / run.statepoint.id,
                                     failure=run.error if run.state == "failed" else None)
        parked.append(ParkedRun(run.statepoint.id, checkpoint, checkpoint.stat().st_size))
        failed = " — failed, and parked as failed: a sweep resumes it only with --retry-failed" \
            if run.state == "failed" else ""
        log(f"ringlmp sweep park: {run.statepoint.id} at {run.orbits_done:.3g} of {run.orbits_total:g} orbits -> "
            f"{checkpoint} ({checkpoint.stat().st_size / 1e6:.1f} MB){failed}")
    total = sum(run.size for run in parked)
    log(f"ringlmp sweep park: {len(parked)} runs parked in {into}, {total / 1e6:.1f} MB")
    return parked


def unpark(campaign: Campaign, source: Path | None = None, log=print) -> int:
    """Give each run directory of the campaign its parked state from `source`/<id>/ (default_directory) unless it
    already holds a checkpoint as new; return how many were taken back."""
    source = Path(source) if source is not None else default_directory(campaign)
    taken = 0
    for statepoint in campaign.statepoints:
        folder = source / statepoint.id
        if folder.is_dir() and parked_run.unpark(folder, campaign.run_directory(statepoint)):
            taken += 1
            log(f"ringlmp sweep: {statepoint.id} is done (its record in {folder})" if parked_run.parked_done(folder)
                else f"ringlmp sweep: {statepoint.id} resumes from its parked state at step "
                f"{parked_run.parked_step(folder)} ({folder})")
    return taken


def parked_notes(campaign: Campaign, runs: list[run_states.RunState], source: Path | None = None) -> dict[str, str]:
    """Per pending run that has a parked state in `source` (default_directory): what `sweep run` will take back —
    its finished record, or the step and orbits it resumes from (a fresh clone has no run folders yet)."""
    source = Path(source) if source is not None else default_directory(campaign)
    notes = {}
    for run in runs:
        folder = source / run.statepoint.id
        if run.state != "pending" or not folder.is_dir():
            continue
        try:
            orbits = float(RunFolder(folder).read_status().get("orbits_done") or 0.0)
        except RunFolderError:
            continue
        if parked_run.parked_done(folder):
            notes[run.statepoint.id] = f"parked done at {orbits:.4g} orbits: `sweep run` takes its record back"
        elif parked_run.parked_step(folder) is not None:
            notes[run.statepoint.id] = (f"parked at {orbits:.4g} orbits (step {parked_run.parked_step(folder)}): "
                                        "`sweep run` resumes it there")
    return notes


def unparked_notes(campaign: Campaign, runs: list[run_states.RunState], into: Path | None = None) -> dict[str, str]:
    """Per run whose progress on this machine is ahead of its parked state in `into` (default_directory): what
    would be lost with the machine — a finished record, or a checkpoint, that `sweep park` has not written yet."""
    into = Path(into) if into is not None else default_directory(campaign)
    notes = {}
    for run in runs:
        if run.state == "pending" or not run.directory.is_dir():
            continue
        folder = into / run.statepoint.id
        if run.state == "done":
            if not parked_run.parked_done(folder):
                notes[run.statepoint.id] = "done on this machine only: `sweep park` keeps its record"
            continue
        if not run.has_checkpoint:
            continue
        try:
            here = RunFolder(run.directory).read_status().get("checkpoint_step")
        except RunFolderError:
            continue
        parked = parked_run.parked_step(folder)
        if parked is None or (here is not None and parked < here):
            where = "nothing parked" if parked is None else f"parked at step {parked}"
            notes[run.statepoint.id] = (f"its checkpoint at step {here} is on this machine only ({where}): "
                                        "`sweep park` before the machine goes")
    return notes
