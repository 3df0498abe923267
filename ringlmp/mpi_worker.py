"""Entry point of each MPI rank of a multi-rank run: `mpiexec -n N python -m ringlmp.mpi_worker DIR PLAN STEP`.

Every rank receives the parent's run plan (a pickle the parent wrote; nothing is re-read from the folder's config)
and drives the same deck through its own LAMMPS instance (LAMMPS splits the patch by domain decomposition); rank 0
alone writes the trajectory, status and progress. The parent owns the folder's lock.
"""

from __future__ import annotations

import argparse
import pickle
import sys
from pathlib import Path

from ringlmp.lammps_runtime import mpi_finalize
from ringlmp.run_folder import RunFolderError
from ringlmp.simulation import Simulation, SimulationError


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m ringlmp.mpi_worker")
    parser.add_argument("run_dir")
    parser.add_argument("plan", help="pickled ringlmp.plan.RunPlan written by the parent")
    parser.add_argument("step", type=int, help="advance to this LAMMPS step")
    parser.add_argument("--quiet", action="store_true")
    args = parser.parse_args(argv)
    plan = pickle.loads(Path(args.plan).read_bytes())
    simulation = Simulation(out_dir=args.run_dir, progress=not args.quiet, plan=plan)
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
