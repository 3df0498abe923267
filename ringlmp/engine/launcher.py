"""The command that starts the MPI ranks of a multi-rank run (run.launcher), and how many of them share this node.

"mpiexec" is the mpich wheel's launcher: it forks every rank on this machine. "srun" is Slurm's: it starts the ranks
on the nodes of the job it runs in, wired up by PMI-2, which the wheel's MPI speaks (srun's default on many
clusters, `--mpi=none`, would start independent single-rank jobs). Anything else is a site's launcher command, run
as written with `-n RANKS` appended; it must start one MPI job through a PMI the wheel's mpich understands (MPICH,
Intel MPI and Cray MPICH launchers do; the workers refuse a world of the wrong size).
"""

from __future__ import annotations

import math
import os
import shutil

SRUN = ("srun", "--mpi=pmi2", "--kill-on-bad-exit=1")  # a rank that fails ends the others, as hydra does


class LauncherNotFound(RuntimeError):
    """run.launcher names a program that is not on this machine."""


def launch_words(launcher: str, ranks: int) -> list[str]:
    """The words that start `ranks` ranks of one MPI job with run.launcher `launcher` (the worker command follows),
    as a job script shows them: a site's program is not looked up (its module may be loaded only in the job)."""
    if launcher == "mpiexec":
        from ringlmp.engine.runtime import mpiexec
        return [str(mpiexec()), "-n", str(ranks)]
    return (list(SRUN) if launcher == "srun" else launcher.split()) + ["-n", str(ranks)]


def launch_command(launcher: str, ranks: int) -> list[str]:
    """launch_words, with its program found on this machine's PATH (else LauncherNotFound)."""
    words = launch_words(launcher, ranks)
    if shutil.which(words[0]) is None:
        raise LauncherNotFound(f"run.launcher = {launcher!r}: {words[0]} not found on this machine (PATH="
                               f"{os.environ.get('PATH', '')}); load the site's MPI module or name the launcher by "
                               "its path")
    return words


def ranks_on_this_node(launcher: str, ranks: int) -> int:
    """Ranks of a run that share this machine's memory: all of them under the wheel's mpiexec, else their share of
    the Slurm job's nodes (SLURM_JOB_NUM_NODES; all of them outside a job)."""
    if launcher == "mpiexec":
        return ranks
    nodes = os.environ.get("SLURM_JOB_NUM_NODES", "1")
    return math.ceil(ranks / int(nodes)) if nodes.isdigit() and int(nodes) > 0 else ranks
