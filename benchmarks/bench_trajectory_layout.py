"""Cost of the crash-proof trajectory layout (benchmarks/RESULTS.md, "Trajectory checksums and one chunk per
frame"): writing and reading frames with the Fletcher32 checksums and one chunk per frame (ringlmp's layout) against
the same layout without checksums and against the layout without either ("before": HDF5's earliest format, 64-frame
chunks of step, time and scalar observables, no checksums). Interleaved rounds, best of each; CPU seconds (one
process). Prints ms per frame and the file sizes.

    python benchmarks/bench_trajectory_layout.py [--particles N] [--frames F] [--rounds R]
"""

from __future__ import annotations

import argparse
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path

import h5py
import numpy as np

from ringlmp.io.h5md import writer as h5md


def _series_without_checksums(group, shape, dtype, unit):
    group.create_dataset("step", shape=(0,), maxshape=(None,), dtype="i8", chunks=(1,))
    group.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(1,))
    group.create_dataset("value", shape=(0, *shape), maxshape=(None, *shape), dtype=dtype, chunks=(1, *shape))


def _series_before(group, shape, dtype, unit):
    group.create_dataset("step", shape=(0,), maxshape=(None,), dtype="i8", chunks=(64,))
    group.create_dataset("time", shape=(0,), maxshape=(None,), dtype="f8", chunks=(64,))
    group.create_dataset("value", shape=(0, *shape), maxshape=(None, *shape), dtype=dtype,
                         chunks=(1, *shape) if shape else (64,))


@contextmanager
def layout(name: str):
    """h5md's writer with the series and file format of layout `name` ("ringlmp", "no checksums", "before")."""
    saved = h5md._time_series, h5md.LIBVER
    if name == "no checksums":
        h5md._time_series = _series_without_checksums
    elif name == "before":
        h5md._time_series, h5md.LIBVER = _series_before, "earliest"
    try:
        yield
    finally:
        h5md._time_series, h5md.LIBVER = saved


def one_round(name: str, directory: Path, n: int, frames: int) -> tuple[float, float, int]:
    """CPU seconds per frame written and per frame read (positions, velocities, spins), and the file's bytes."""
    rng = np.random.default_rng(1)
    path = directory / f"{name.replace(' ', '_')}.h5"
    path.unlink(missing_ok=True)
    fields = {"position": rng.random((n, 3)), "velocity": rng.random((n, 3)), "angular_velocity": rng.random((n, 3)),
              "id": np.arange(n), "box/edges": np.eye(3)}
    observables = {key: np.ones(shape) for key, (shape, _unit) in h5md.OBSERVABLES.items()}
    with layout(name):
        h5md.create(path, np.ones(n), np.ones(n), {"omega_orbit": 1e-4}, "")
        start = time.process_time()
        for index in range(frames):
            h5md.append_frame(path, index, float(index), fields, observables)
        write = (time.process_time() - start) / frames
    start = time.process_time()
    with h5py.File(path, "r") as h5file:
        for index in range(frames):
            for key in ("position", "velocity", "angular_velocity"):
                h5file[f"particles/ring/{key}/value"][index]
    read = (time.process_time() - start) / frames
    return write, read, path.stat().st_size


def main() -> None:
    parser = argparse.ArgumentParser()
    parser.add_argument("--particles", type=int, default=30_000)
    parser.add_argument("--frames", type=int, default=40)
    parser.add_argument("--rounds", type=int, default=3)
    args = parser.parse_args()
    names = ("ringlmp", "no checksums", "before")
    best = {name: [np.inf, np.inf, 0] for name in names}
    with tempfile.TemporaryDirectory() as tmp:
        for _ in range(args.rounds):
            for name in names:
                write, read, size = one_round(name, Path(tmp), args.particles, args.frames)
                best[name] = [min(best[name][0], write), min(best[name][1], read), size]
    base = best["before"]
    print(f"{args.particles} particles, {args.frames} frames, best of {args.rounds} interleaved rounds (CPU s)")
    print("| layout | write ms/frame | read ms/frame | MB | write / before | read / before | size / before |")
    print("|---|---|---|---|---|---|---|")
    for name in names:
        write, read, size = best[name]
        print(f"| {name} | {1e3 * write:.1f} | {1e3 * read:.1f} | {size / 1e6:.1f} | {write / base[0]:.2f} | "
              f"{read / base[1]:.2f} | {size / base[2]:.3f} |")


if __name__ == "__main__":
    main()
