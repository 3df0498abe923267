"""One Slurm array task: `python -m ringlmp.campaign.task MANIFEST INDEX` runs the manifest's run number INDEX.

The task looks at the run's own files: done -> nothing to do; killed (a checkpoint or a started status) -> resume;
pending -> start; failed -> resume (from its checkpoint, its files kept) only if the submission asked to retry
failures, else report it.
"""

from __future__ import annotations

import os
import sys
from pathlib import Path

from ringlmp.campaign import store
from ringlmp.campaign.spec import Statepoint
from ringlmp.config import load_record
from ringlmp.run_folder import CONFIG_NAME


def run_task(manifest_path: Path, index: int, python: str = sys.executable) -> int:
    manifest = store.read_json(manifest_path)
    runs = manifest.get("runs", [])
    if not 0 <= index < len(runs):
        print(f"ringlmp task: index {index} outside manifest {manifest_path} ({len(runs)} runs)", file=sys.stderr)
        return 2
    directory = Path(runs[index]["directory"])
    statepoint_file = store.read_json(directory / store.STATEPOINT_NAME)
    statepoint = Statepoint(index, load_record(directory / CONFIG_NAME), statepoint_file.get("values", {}))
    run = store.directory_state(directory, statepoint)
    print(f"ringlmp task {index}: {directory} is {run.state} ({run.progress})", flush=True)
    if run.state in ("done", "running"):
        return 0
    if run.state == "failed" and not manifest.get("retry_failed"):
        print(f"ringlmp task {index}: not retried: {run.error}", file=sys.stderr)
        return 1
    process = store.launch(run, python, "slurm", job_id=os.environ.get("SLURM_ARRAY_JOB_ID"),
                           task_id=os.environ.get("SLURM_ARRAY_TASK_ID"))
    code = process.wait()
    store.record_exit(directory, code)
    final = store.directory_state(directory, statepoint)
    print(f"ringlmp task {index}: {directory} {final.state}" + (f": {final.error}" if final.error else ""),
          flush=True)
    return 0 if final.state == "done" else 1


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if len(argv) != 2 or not argv[1].isdigit():
        print("usage: python -m ringlmp.campaign.task MANIFEST INDEX", file=sys.stderr)
        return 2
    return run_task(Path(argv[0]), int(argv[1]))


if __name__ == "__main__":
    sys.exit(main())
