"""Cost of the run folder's safety work on the driver's path: the disk-space and orphan checks run before every
output chunk, the fsync + rename once per checkpoint (benchmarks/RESULTS.md, "Run-folder safety work on the driver's
path"). Prints microseconds per call and their share of a chunk of the given wall time (default: 110 s, a
0.05-orbit chunk of the 30k-particle 7 Pa run on 2 ranks).

    python benchmarks/bench_folder_checks.py [--chunk-seconds S] [--checkpoint-mb MB]
"""

from __future__ import annotations

import argparse
import os
import tempfile
import time
from pathlib import Path

from ringlmp.lifecycle.run_folder import RunFolder


def per_call(function, repeats: int) -> float:
    """Mean wall seconds of one call."""
    start = time.perf_counter()
    for _ in range(repeats):
        function()
    return (time.perf_counter() - start) / repeats


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--chunk-seconds", type=float, default=110.0)
    parser.add_argument("--checkpoint-mb", type=float, default=5.0, help="restart file size (30k particles: ~5 MB)")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as directory:
        folder = Path(directory)
        disk = per_call(lambda: RunFolder(folder).disk_space_problem(30_000 * 80 + 4096, int(args.checkpoint_mb * 2**20)),
                        20_000)
        orphan = per_call(lambda: os.kill(os.getpid(), 0), 20_000)
        data = os.urandom(int(args.checkpoint_mb * 2**20))

        def keep_checkpoint():
            partial, final = folder / "checkpoint.1.restart.partial", folder / "checkpoint.1.restart"
            partial.write_bytes(data)  # LAMMPS's write, outside the measured share below
            start = time.perf_counter()
            with open(partial, "rb") as handle:
                os.fsync(handle.fileno())
            os.replace(partial, final)
            return time.perf_counter() - start
        keep = sum(keep_checkpoint() for _ in range(10)) / 10
    chunk = args.chunk_seconds
    print(f"disk-space check: {disk * 1e6:.1f} us per chunk ({disk / chunk:.1e} of a {chunk:g} s chunk)")
    print(f"orphan check: {orphan * 1e6:.2f} us per chunk ({orphan / chunk:.1e})")
    print(f"fsync + rename of a {args.checkpoint_mb:g} MB checkpoint: {keep * 1e3:.1f} ms per checkpoint "
          f"({keep / chunk:.1e} of a chunk)")


if __name__ == "__main__":
    main()
