"""Reading a trajectory that a run may be writing or a crash may have cut short or left open: the retried read,
the salvaging view, and the frames a reader may use (published, and stored wholly before a cut)."""
from __future__ import annotations

import time
from pathlib import Path

import h5py

from ringlmp.io.h5md.layout import PARTICLE_GROUP, PUBLISHED_FRAMES, open_file, series_datasets
from ringlmp.io.salvage import SalvagedFile, needs_salvage

LIVE_READ_ATTEMPTS = 7  # a reader retries an HDF5 read that fails on a file being written ...
LIVE_READ_WAIT = 0.1  # ... after this many seconds, doubling (~6 s in all, longer than any frame write)
LIVE_WINDOW = 60.0  # s: a file modified this recently counts as being written


def open_salvaged(path) -> h5py.File:
    """An HDF5 file HDF5 refuses after a crash (cut short, or left marked open by a killed writer), opened read-only
    through ringlmp.io.salvage.SalvagedFile; its `intact_bytes` attribute bounds the frames `published_frames`
    counts (those stored wholly before the cut)."""
    view = SalvagedFile(Path(path))
    h5file = h5py.File(view, "r")
    h5file.intact_bytes = view.intact_bytes
    return h5file


def read_retrying(path, read):
    """read(handle) on the file opened for reading; a file HDF5 refuses for a crash's reasons (cut short, or marked
    open by a writer, killed or still writing) is read through the salvaging view (open_salvaged), and a failed
    read of a live file is retried: without SWMR a reader that meets a frame being written can see metadata in flux
    ("addr overflow"); the frame write ends within a second, so a retry sees a consistent file. A file not modified
    within LIVE_WINDOW, or still unreadable after LIVE_READ_ATTEMPTS, raises the error at once (a damaged file of a
    finished run is not waited on)."""
    wait = LIVE_READ_WAIT
    for attempt in range(LIVE_READ_ATTEMPTS):
        try:
            with open_file(path) as handle:
                return read(handle)
        except FileNotFoundError:
            raise
        except OSError as err:
            failure = err
        if needs_salvage(Path(path)):
            try:
                with open_salvaged(path) as handle:
                    return read(handle)
            except (OSError, KeyError) as err:
                failure = err
        if attempt == LIVE_READ_ATTEMPTS - 1 or time.time() - Path(path).stat().st_mtime >= LIVE_WINDOW:
            raise failure
        time.sleep(wait)
        wait *= 2


def published_frames(h5file: h5py.File) -> int:
    """Frames completely written: the publish attribute where present, never more than every series holds, and in
    a salvaged file (open_salvaged) only those stored wholly before the cut."""
    complete = min(dataset.shape[0] for dataset in series_datasets(h5file))
    published = h5file[PARTICLE_GROUP].attrs.get(PUBLISHED_FRAMES)
    count = complete if published is None else min(int(published), complete)
    intact_bytes = getattr(h5file, "intact_bytes", None)
    return count if intact_bytes is None else intact_frames(h5file, intact_bytes, count)


def intact_frames(h5file: h5py.File, intact_bytes: int, count: int) -> int:
    """Of the first `count` frames of a file whose bytes from `intact_bytes` on were lost (read as zeros), those
    that lie wholly in the intact part: the longest run of frames from the first whose every chunk (of every time
    series' value, step and time) ends before `intact_bytes`. A chunk whose index was lost ends the run."""
    try:
        for dataset in series_datasets(h5file):
            count = min(count, _intact_rows(dataset, count, intact_bytes))
    except KeyError:  # h5py's error for an object whose metadata lay past the cut
        return 0
    return count


def _intact_rows(dataset: h5py.Dataset, rows: int, intact_bytes: int) -> int:
    """How many leading rows (at most `rows`) of `dataset` are stored wholly before byte `intact_bytes`."""
    if dataset.chunks is None:
        offset = dataset.id.get_offset()
        whole = offset is not None and offset + dataset.id.get_storage_size() <= intact_bytes
        return rows if whole else 0
    step = dataset.chunks[0]
    for start in range(0, rows, step):
        try:
            info = dataset.id.get_chunk_info_by_coord((start,) + (0,) * (dataset.ndim - 1))
        except (OSError, KeyError, ValueError, RuntimeError):
            return start
        if info.byte_offset is None or info.byte_offset + info.size > intact_bytes:
            return start
    return rows
