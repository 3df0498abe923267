"""Entry point of each MPI rank of a multi-rank run:
`mpiexec -n N python -m ringlmp.lifecycle.mpi_worker DIR PLAN STEP [--checkpoint NAME] [--intact-through STEP]`.

Every rank receives the parent's run plan (a pickle the parent wrote; nothing is re-read from the folder's config)
and where to start (the parent decides it once: ringlmp.lifecycle.run_folder.ResumePoint), and drives the same deck through
its own LAMMPS instance (LAMMPS splits the patch by domain decomposition); rank 0 alone writes the trajectory,
status and progress. The parent owns the folder's lock; a rank on the parent's host exits within seconds of the
parent's death (operations.OrphanGuard).
"""

from __future__ import annotations

import argparse
import pickle
import sys
from pathlib import Path

from ringlmp.engine.runtime import mpi_finalize
from ringlmp.lifecycle.operations import OrphanGuard
from ringlmp.lifecycle.ranks import PARENT_ENV, PARENT_HOST_ENV
from ringlmp.lifecycle.run_folder import ResumePoint, RunFolderError
from ringlmp.lifecycle.simulation import Simulation, SimulationError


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
    guard = OrphanGuard.for_this_rank(Path(args.run_dir).resolve(), PARENT_ENV, PARENT_HOST_ENV)
    if guard is not None:
        guard.start()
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
    mpi_finalize()  # every rank waits here for rank 0's files; see ringlmp.engine.runtime.mpi_finalize
    return 0


if __name__ == "__main__":
    sys.exit(main())
