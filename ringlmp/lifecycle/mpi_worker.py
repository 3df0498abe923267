"""Entry point of each MPI rank of a multi-rank run:
`mpiexec -n N python -m ringlmp.lifecycle.mpi_worker DIR PLAN STEP [--checkpoint NAME] [--intact-through STEP]`.

Every rank receives the parent's run plan (a pickle the parent wrote; nothing is re-read from the folder's config)
and where to start (the parent decides it once: ringlmp.lifecycle.simulation.ResumePoint), and drives the same deck through
its own LAMMPS instance (LAMMPS splits the patch by domain decomposition); rank 0 alone writes the trajectory,
status and progress. The parent owns the folder's lock; a rank on the parent's host exits within seconds of the
parent's death (an orphan must not write the folder, and one waiting in a collective for a dead rank would wait
forever).
"""

from __future__ import annotations

import argparse
import os
import pickle
import socket
import sys
import threading
import time
from pathlib import Path

from ringlmp.engine.runtime import mpi_finalize
from ringlmp.lifecycle.run_folder import STATUS_NAME, RunFolderError, read_status, write_json_atomic
from ringlmp.lifecycle.simulation import PARENT_ENV, PARENT_HOST_ENV, ResumePoint, Simulation, SimulationError

PARENT_POLL_S = 0.5  # s between two looks at the parent
RANK0_FIRST_S = 2.0  # s the other ranks wait after seeing the parent gone, for rank 0 to write status.json
ORPHAN_EXIT_CODE = 3


def process_alive(pid: int) -> bool:
    """Whether process `pid` runs on this host (a zombie, killed but not yet reaped, does not)."""
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True  # another user's: alive
    try:
        state = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[1].split()[0]
    except (OSError, IndexError):
        return True  # no /proc: the signal's answer stands
    return state not in ("Z", "X")


def exit_when_orphaned(parent: int, rank: int, run_dir: Path) -> None:
    """Poll `parent` every PARENT_POLL_S; once it is gone, end this process at once (os._exit: a rank inside a
    LAMMPS collective never returns to Python), rank 0 recording why in status.json first. A frame or checkpoint
    cut short is what a resume repairs."""
    while process_alive(parent):
        time.sleep(PARENT_POLL_S)
    if rank != 0:
        time.sleep(RANK0_FIRST_S)  # rank 0 records why first: the first rank to exit makes hydra kill the others
        os._exit(ORPHAN_EXIT_CODE)
    try:
        status = read_status(run_dir)
    except RunFolderError:
        status = {}
    reason = (f"the ringlmp process that started this MPI run (pid {parent}) is gone: stopped after step "
              f"{status.get('step', 0)}; resume with `ringlmp run --resume {run_dir}`")
    try:
        write_json_atomic(run_dir / STATUS_NAME, {**status, "state": "failed", "error": reason, "updated": time.time()})
    finally:
        print(f"ringlmp: error: {reason}", file=sys.stderr, flush=True)
        os._exit(ORPHAN_EXIT_CODE)


def watch_parent(run_dir: Path) -> None:
    """Start exit_when_orphaned in a daemon thread if the parent runs on this host (on another node its pid means
    nothing; there the launcher ends the ranks once this node's are gone)."""
    parent, host = os.environ.get(PARENT_ENV), os.environ.get(PARENT_HOST_ENV)
    if parent and host == socket.gethostname():
        rank = int(os.environ.get("PMI_RANK", "0"))
        threading.Thread(target=exit_when_orphaned, args=(int(parent), rank, run_dir), daemon=True,
                         name="ringlmp-parent-watch").start()


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ringlmp.lifecycle.mpi_worker")
    parser.add_argument("run_dir")
    parser.add_argument("plan", help="pickled ringlmp.model.plan.RunPlan written by the parent")
    parser.add_argument("step", type=int, help="advance to this LAMMPS step")
    parser.add_argument("--checkpoint", help="start from this checkpoint of the run folder (default: step 0)")
    parser.add_argument("--intact-through", type=int,
                        help="the step of the last frame the trajectory keeps as written (-1: none)")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    watch_parent(Path(args.run_dir).resolve())
    plan = pickle.loads(Path(args.plan).read_bytes())
    simulation = Simulation(out_dir=args.run_dir, progress=not args.quiet, plan=plan,
                            start=ResumePoint(args.checkpoint, args.intact_through))
    try:
        simulation.run_to_step(args.step)
    except Exception as err:  # noqa: BLE001 - every failure is one line, as from the CLI
        message = " ".join(str(err).split()) or type(err).__name__
        if not isinstance(err, (SimulationError, RunFolderError)):
            message = f"{type(err).__name__}: {message}"
        print(f"ringlmp: error: {message}", file=sys.stderr)
        return 1  # no MPI_Finalize: the other ranks may be inside a collective; hydra tears them down
    finally:
        simulation.close()
    mpi_finalize()  # every rank waits here for rank 0's files; see lammps_runtime.mpi_finalize
    return 0


if __name__ == "__main__":
    sys.exit(main())
