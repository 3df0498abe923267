"""The memory a run needs, estimated before any LAMMPS process starts, and the refusal of one that cannot fit.

Measured (1 rank, a uniform layer with gravity, the kernel's peak RSS of the process, VmHWM): 185 MB at 286
particles, 199 MB at 7.2k, 255 MB at 28.6k on a development install — a Python process with LAMMPS loaded plus
2.45 kB per particle — and 232 MB at 7.2k in the fresh virtual environment that .ci/run installs (its libraries
load 24 MB more); LAMMPS's own log reports 47 MB per rank for the clumped 30k state on 2 ranks. The process figure
is the fresh environment's with a 12 % margin; the per-particle figure is doubled for the neighbour lists and
contact histories of clumped layers.
"""
from __future__ import annotations

from pathlib import Path

PROCESS_BYTES = 240e6  # one Python process with LAMMPS loaded (the driver, and each MPI worker)
PARTICLE_BYTES = 5e3  # per particle, over all ranks: 2.45 kB measured in a uniform layer, doubled for clumps
MEMINFO = Path("/proc/meminfo")


def run_memory_bytes(n_particles: int, ranks: int) -> float:
    """Bytes a run of `n_particles` on `ranks` MPI ranks needs: its processes (the driver, plus the workers when
    ranks > 1) and its particles."""
    processes = 1 if ranks == 1 else ranks + 1
    return processes * PROCESS_BYTES + n_particles * PARTICLE_BYTES


def available_memory_bytes() -> int | None:
    """MemAvailable of /proc/meminfo in bytes (None where the machine has no /proc/meminfo)."""
    try:
        for line in MEMINFO.read_text().splitlines():
            if line.startswith("MemAvailable:"):
                return int(line.split()[1]) * 1024
    except (OSError, ValueError, IndexError):
        return None
    return None


def memory_problem(n_particles: int, ranks: int, available: int | None = None) -> str | None:
    """Why a run of `n_particles` on `ranks` ranks does not fit in this machine's available memory (None if it
    fits, or if the machine does not say what it has)."""
    available = available_memory_bytes() if available is None else available
    needed = run_memory_bytes(n_particles, ranks)
    if available is None or needed <= available:
        return None
    return (f"{n_particles} particles on {ranks} rank(s) need ~{needed / 2**30:.3g} GiB, this machine has "
            f"{available / 2**30:.3g} GiB available (estimate: {PROCESS_BYTES / 1e6:.0f} MB per process + "
            f"{PARTICLE_BYTES / 1e3:.0f} kB per particle)")
