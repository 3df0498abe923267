"""A trajectory cut anywhere keeps every frame stored before the cut, bit for bit, readable through ringlmp's
reader and plain h5py (on the salvaging view); damage inside the file is detected and named."""

from __future__ import annotations

import os
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from ringlmp.io import h5md
from ringlmp.io.salvage import SalvagedFile, lookup3, needs_salvage, read_superblock

from ring_synthetic import box_edges

N_FRAMES, N_PARTICLES = 40, 2000
CUTS = (0.1, 1 / 3, 0.5, 2 / 3, 0.9)


@pytest.fixture
def long_file(write_trajectory):
    rng = np.random.default_rng(7)
    positions = (rng.random((N_FRAMES, N_PARTICLES, 3)) - 0.5) * [100.0, 80.0, 10.0]
    return write_trajectory(positions, 1.0, box_edges(100.0, 80.0, 0.0), spins=rng.normal(size=positions.shape),
                            images=rng.integers(-3, 4, size=positions.shape))


def settled(path):
    """Date `path` back past the reader's live window: a crash's file, not one being written (a reader waits for
    those)."""
    then = time.time() - 2 * h5md.LIVE_WINDOW
    os.utime(path, (then, then))


def frames_stored_before(path, cut: int) -> int:
    """From the whole file's own chunk table (an independent count): the leading frames whose every chunk of every
    dataset ends at or before byte `cut`."""
    ends = np.zeros(N_FRAMES)
    with h5py.File(path, "r") as h5file:
        def visit(_name, node):
            if isinstance(node, h5py.Dataset) and node.chunks is not None and node.shape and \
                    node.shape[0] == N_FRAMES:
                for index in range(N_FRAMES):
                    info = node.id.get_chunk_info_by_coord((index,) + (0,) * (node.ndim - 1))
                    ends[index] = max(ends[index], info.byte_offset + info.size)
        h5file.visititems(visit)
    return int(np.argmax(ends > cut)) if np.any(ends > cut) else N_FRAMES


@pytest.mark.parametrize("fraction", CUTS)
def test_a_cut_keeps_every_frame_stored_before_it(long_file, tmp_path, fraction):
    data = long_file.read_bytes()
    cut = tmp_path / "cut.h5"
    cut.write_bytes(data[: int(len(data) * fraction)])
    settled(cut)
    expected = frames_stored_before(long_file, int(len(data) * fraction))
    assert expected >= int(N_FRAMES * fraction) - 2  # the layout puts frames in order: little is lost at a cut
    with pytest.raises(OSError):
        h5py.File(cut, "r")  # HDF5 alone refuses a cut file
    assert needs_salvage(cut)
    with h5py.File(SalvagedFile(cut), "r") as salvaged, h5py.File(long_file, "r") as whole:
        assert h5md.intact_frames(salvaged, len(cut.read_bytes()), h5md.published_frames(whole)) == expected
        for name in ("position", "velocity", "angular_velocity", "image"):
            np.testing.assert_array_equal(salvaged[f"particles/ring/{name}/value"][:expected],
                                          whole[f"particles/ring/{name}/value"][:expected])
    trajectory = h5md.Trajectory(cut)  # ringlmp's reader falls back to the salvaging view by itself
    assert trajectory.n_frames == expected
    np.testing.assert_array_equal(trajectory[expected - 1].positions_hill,
                                  h5md.Trajectory(long_file)[expected - 1].positions_hill)


def test_lookup3_gives_jenkins_published_values():
    """Bob Jenkins' lookup3.c driver5 test values."""
    assert lookup3(b"") == 0xDEADBEEF
    assert lookup3(b"Four score and seven years ago") == 0x17770551
    assert lookup3(b"Four score and seven years ago", 1) == 0xCD628161


def test_the_superblock_checksum_is_hdf5s_own(long_file):
    block = read_superblock(long_file)
    assert block.version == 3  # libver "latest": the append-only chunk indexes
    stored = int.from_bytes(block.head[block.length - 4:block.length], "little")
    assert lookup3(block.head[:block.length - 4]) == stored


def test_a_file_left_open_by_a_killed_writer_is_read_through_the_view(long_file):
    killed = subprocess.run([sys.executable, "-c", f"""
import os, h5py
handle = h5py.File({str(long_file)!r}, "a", locking=False)
handle["particles/ring"].attrs["note"] = 1
handle.flush()
os._exit(9)  # killed mid-write: the file stays marked open for writing"""])
    assert killed.returncode == 9
    with pytest.raises(OSError, match="already open for write"):
        h5py.File(long_file, "r")
    settled(long_file)
    assert h5md.Trajectory(long_file).n_frames == N_FRAMES


def test_a_damaged_chunk_is_named_and_never_used(long_file):
    with h5py.File(long_file, "r") as h5file:
        info = h5file["particles/ring/velocity/value"].id.get_chunk_info_by_coord((17, 0, 0))
    data = bytearray(long_file.read_bytes())
    data[info.byte_offset + 64: info.byte_offset + 512] = bytes(448)  # zeros in the middle of frame 17's velocities
    long_file.write_bytes(bytes(data))
    settled(long_file)
    assert h5md.damaged_frames(long_file) == {17: "frame 17 (step 170): /particles/ring/velocity/value"}
    trajectory = h5md.Trajectory(long_file)
    with pytest.raises(h5md.TrajectoryError, match=r"frame 17 \(step 170\).*'/particles/ring/velocity/value'"):
        trajectory[17]
    assert trajectory[18].step == 180  # the frames around it are intact


def test_every_dataset_a_run_writes_carries_a_checksum(long_file):
    with h5py.File(long_file, "r") as h5file:
        unchecked = []
        h5file.visititems(lambda name, node: unchecked.append(name)
                          if isinstance(node, h5py.Dataset) and not node.fletcher32 else None)
    assert unchecked == []
