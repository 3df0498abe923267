"""One Slurm array task: `python -m ringlmp.campaign.task MANIFEST INDEX` runs the manifest's run number INDEX.

The task looks at the run's own files: done -> nothing to do; killed (a checkpoint or a started status) -> resume;
pending -> start; failed -> resume (from its checkpoint, its files kept) only if the submission asked to retry
failures, else report it.

Near the walltime Slurm sends the task SIGUSR1 (the job script's `--signal=B:USR1@S`): the task passes it on to the
run as SIGTERM (the run stops after its current chunk, with a checkpoint) and, once the run has stopped having
written a newer checkpoint than it started from, submits its own task again (ringlmp.campaign.slurm.resubmit_task),
whose job resumes the run. A job that reached no new checkpoint is not resubmitted (it would only repeat itself):
its run stays killed, with the reason.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
from pathlib import Path

from ringlmp.campaign import run_states, slurm
from ringlmp.campaign.spec import CampaignError, Statepoint
from ringlmp.config import load_record
from ringlmp.lifecycle.run_folder import RunFolder, RunFolderError


class WalltimeWarning:
    """SIGUSR1 handler: remember the warning and ask the run to stop (SIGTERM), also if it starts later."""

    def __init__(self):
        self.received = False
        self.process: subprocess.Popen | None = None
        signal.signal(signal.SIGUSR1, self._handle)  # before anything else: SIGUSR1's default action kills

    def watch(self, process: subprocess.Popen) -> None:
        self.process = process
        if self.received:
            self._stop_run()

    def _handle(self, _signum, _frame) -> None:
        self.received = True
        self._stop_run()

    def _stop_run(self) -> None:
        if self.process is not None and self.process.poll() is None:
            self.process.send_signal(signal.SIGTERM)


def checkpoint_step(directory: Path) -> int:
    """Step of the run's last complete checkpoint (status.json), -1 if none."""
    try:
        return int(RunFolder(directory).read_status().get("checkpoint_step", -1))
    except (RunFolderError, TypeError, ValueError):
        return -1


def resubmit_after_warning(manifest_path: Path, index: int, directory: Path, started_from: int) -> int:
    """The walltime is near and the run stopped: submit this task again if the run reached a newer checkpoint."""
    reached = checkpoint_step(directory)
    if reached <= started_from:
        print(f"ringlmp task {index}: the walltime warning came before {directory} reached a new checkpoint (step "
              f"{started_from}): not resubmitted; give the jobs a longer slurm.walltime or the runs a shorter "
              "run.checkpoint_interval", file=sys.stderr, flush=True)
        return 1
    try:
        job_id = slurm.resubmit_task(manifest_path, index)
    except CampaignError as err:
        print(f"ringlmp task {index}: stopped at step {reached} before the walltime; could not resubmit ({err}): "
              "resubmit with ringlmp sweep --executor slurm", file=sys.stderr, flush=True)
        return 1
    print(f"ringlmp task {index}: stopped at step {reached} before the walltime; resubmitted as job {job_id}, "
          "which resumes the run", flush=True)
    return 0


def run_task(manifest_path: Path, index: int, python: str = sys.executable) -> int:
    warning = WalltimeWarning()
    manifest = run_states.read_json(manifest_path)
    runs = manifest.get("runs", [])
    if not 0 <= index < len(runs):
        print(f"ringlmp task: index {index} outside manifest {manifest_path} ({len(runs)} runs)", file=sys.stderr)
        return 2
    directory = Path(runs[index]["directory"])
    statepoint_file = run_states.read_json(directory / run_states.STATEPOINT_NAME)
    statepoint = Statepoint(index, load_record(RunFolder(directory).config_file), statepoint_file.get("values", {}))
    run = run_states.directory_state(directory, statepoint)
    print(f"ringlmp task {index}: {directory} is {run.state} ({run.progress}) in job {os.environ.get('SLURM_JOB_ID')}",
          flush=True)
    if run.state in ("done", "running"):
        return 0
    if run.state == "failed" and not manifest.get("retry_failed"):
        print(f"ringlmp task {index}: not retried: {run.error}", file=sys.stderr)
        return 1
    started_from = checkpoint_step(directory)
    process = run_states.launch(run, python, "slurm", job_id=os.environ.get("SLURM_ARRAY_JOB_ID"),
                           task_id=os.environ.get("SLURM_ARRAY_TASK_ID"))
    warning.watch(process)
    code = process.wait()
    run_states.record_exit(directory, code)
    final = run_states.directory_state(directory, statepoint)
    print(f"ringlmp task {index}: {directory} {final.state}" + (f": {final.error}" if final.error else ""),
          flush=True)
    if final.state == "done":
        return 0
    if warning.received and final.state == "killed":
        return resubmit_after_warning(manifest_path, index, directory, started_from)
    return 1


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2 or not argv[1].isdigit():
        print("usage: python -m ringlmp.campaign.task MANIFEST INDEX", file=sys.stderr)
        return 2
    return run_task(Path(argv[0]), int(argv[1]))


if __name__ == "__main__":
    sys.exit(main())
