"""Repairs, inspections and copies of a trajectory's frames: drop the frames past a step, record frames recomputed,
rebuild a fresh file from the intact frames of one a crash damaged, find the frames whose chunks fail to read, and
copy the last frame alone into a fresh file (what a done run's parked record keeps of its trajectory)."""
from __future__ import annotations

import os
from dataclasses import dataclass
from pathlib import Path

import h5py
import numpy as np

from ringlmp.io.h5md.access import open_salvaged, published_frames, read_retrying
from ringlmp.io.h5md.layout import (LINKED_TO_POSITION, OBSERVABLES, PARTICLE_GROUP, PUBLISHED_FRAMES, RECOMPUTED,
                                    open_file, series_datasets, series_groups)
from ringlmp.io.h5md.writer import _append, _rows, create
from ringlmp.io.salvage import needs_salvage


def truncate_after(path: Path, step: int) -> int:
    """Drop every frame (and any partly written one) with step > `step`; return the number of frames kept."""
    with open_file(path, "a") as h5file:
        count = published_frames(h5file)
        steps = h5file[f"{PARTICLE_GROUP}/position/step"][:count]
        keep = int(np.searchsorted(steps, step, side="right"))
        for dataset in series_datasets(h5file):
            dataset.resize(keep, axis=0)
        h5file[PARTICLE_GROUP].attrs[PUBLISHED_FRAMES] = keep
        h5file.flush()
    return keep


def mark_recomputed(path: Path, first_step: int, last_step: int, checkpoint_step: int) -> None:
    """Record that the frames with first_step <= step <= last_step were lost (a cut file, a damaged frame) and are
    recomputed from the checkpoint at `checkpoint_step`: in a chaotic cohesive layer they agree with the lost ones
    only statistically (round-off grows), which a reader can see in /particles/ring attrs "recomputed"."""
    with open_file(path, "a") as h5file:
        ring = h5file[PARTICLE_GROUP]
        rows = np.asarray(ring.attrs.get(RECOMPUTED, np.empty((0, 3), np.int64)), dtype=np.int64).reshape(-1, 3)
        ring.attrs[RECOMPUTED] = np.vstack([rows, [[first_step, last_step, checkpoint_step]]])
        ring.attrs[f"{RECOMPUTED}_note"] = ("rows (first step, last step, checkpoint step): frames lost and "
                                            "recomputed from that checkpoint; equal to the lost ones only to "
                                            "round-off growth (statistically, in a chaotic layer)")
        h5file.flush()


@dataclass(frozen=True)
class RebuildReport:
    """What `rebuild` did: the damaged file's new name, the number of frames copied into the new one, and the
    first frame that could not be read (None if the copy stopped at the cut or at `step`)."""

    damaged: Path
    frames: int
    unreadable: str | None = None


def rebuild(path: Path, step: int, radii: np.ndarray, masses: np.ndarray, parameters: dict, config_toml: str,
            creator_version: str = "") -> RebuildReport:
    """Replace a damaged trajectory by a fresh one holding its intact frames with step <= `step`, copied as stored
    (every time series and observable, and the recomputed record), up to the first frame that fails to read.

    The damaged file is kept aside as <name>.damaged-<n>.h5 (if it exists); radii (m) and masses (kg) are the run's
    (from its checkpoint), used whatever the damaged file holds."""
    path = Path(path)
    n = 0
    while path.with_name(f"{path.stem}.damaged-{n}{path.suffix}").exists():
        n += 1
    damaged = path.with_name(f"{path.stem}.damaged-{n}{path.suffix}")
    if path.exists():
        os.replace(path, damaged)
    try:
        old = open_salvaged(damaged) if needs_salvage(damaged) else open_file(damaged)
    except (OSError, ValueError):
        create(path, radii, masses, parameters, config_toml, creator_version, images=True)
        return RebuildReport(damaged=damaged, frames=0)
    with old:
        images = all(f"{PARTICLE_GROUP}/{name}" in old for name in LINKED_TO_POSITION)  # the old file's layout
        create(path, radii, masses, parameters, config_toml, creator_version, images=images)
        with open_file(path, "a") as new:
            copied, unreadable = _copy_frames(old, new, step)
    return RebuildReport(damaged=damaged, frames=copied, unreadable=unreadable)


def last_frame(path: Path, target: Path) -> int:
    """Write `target` (which must not exist), a trajectory of `path`'s last published frame alone: every series and
    observable as stored, the radii, masses, parameters and config, the recomputed record; return its step.
    OSError or KeyError if `path` has no readable last frame."""
    with open_file(path) as old:
        count = published_frames(old)
        if count == 0:
            raise KeyError(f"{path} has no frame")
        ring = old[PARTICLE_GROUP]
        step = int(ring["position/step"][count - 1])
        parameters = {key: value for key, value in old["parameters"].attrs.items()
                      if key not in ("config_toml", "units")}
        images = all(f"{PARTICLE_GROUP}/{name}" in old for name in LINKED_TO_POSITION)
        create(target, ring["radius"][:], ring["mass"][:], parameters, str(old["parameters"].attrs["config_toml"]),
               str(old["h5md/creator"].attrs.get("version", "")), images=images)
        try:
            with open_file(target, "a") as new:
                copied, unreadable = _copy_frames(old, new, step, first=count - 1)
            if copied != 1:
                raise OSError(f"{path}: its last frame does not read ({unreadable})")
        except BaseException:
            Path(target).unlink(missing_ok=True)  # no half-written copy is left
            raise
        return step


def _copy_frames(old: h5py.File, new: h5py.File, step: int, first: int = 0) -> tuple[int, str | None]:
    """Copy the intact frames of `old` from index `first` with step <= `step` into the fresh `new`, as stored,
    and its recomputed record; returns (frames copied, the first frame that failed to read or None)."""
    names = [group.name for group in series_groups(old)]
    copied, unreadable = 0, None
    try:
        count = published_frames(old)
        steps = np.asarray(old[f"{PARTICLE_GROUP}/position/step"][:count])
    except (OSError, KeyError, ValueError):
        count, steps = 0, np.empty(0, np.int64)
    for index in range(first, count):
        if steps[index] > step:
            break
        try:
            stored = {name: [np.asarray(old[f"{name}/{key}"][index]) for key in ("step", "time", "value")]
                      for name in names}
        except (OSError, KeyError, ValueError) as err:
            unreadable = f"frame {index} (step {int(steps[index])}): {str(err).splitlines()[0]}"
            break
        rows = {}
        for name, (row_step, row_time, value) in stored.items():
            rows.update(_rows(new[name], row_step, row_time, value))
        row_step, row_time, _value = stored[f"/{PARTICLE_GROUP}/position"]
        for name, (shape, _unit) in OBSERVABLES.items():
            if f"observables/{name}" not in old:  # a file of an older ringlmp: NaN rows keep one per frame
                rows.update(_rows(new[f"observables/{name}"], row_step, row_time, np.full(shape, np.nan)))
        _append(rows, index - first)
        new.flush()
        new[PARTICLE_GROUP].attrs[PUBLISHED_FRAMES] = copied = index - first + 1
    if RECOMPUTED in old[PARTICLE_GROUP].attrs:
        new[PARTICLE_GROUP].attrs[RECOMPUTED] = old[PARTICLE_GROUP].attrs[RECOMPUTED]
        new[PARTICLE_GROUP].attrs[f"{RECOMPUTED}_note"] = old[PARTICLE_GROUP].attrs[f"{RECOMPUTED}_note"]
    new.flush()
    return copied, unreadable


def _row_fails(dataset: h5py.Dataset, index: int) -> bool:
    """True if row `index` of `dataset` cannot be read (its Fletcher32 checksum fails, its chunk was lost)."""
    try:
        dataset[index]
    except OSError:
        return True
    return False


def damaged_dataset(path, group_name: str, names, file_index: int) -> str:
    """The first of `names` (series under `group_name`) whose row `file_index` fails to read (its checksum, a chunk
    past a cut), as '/group/name/value'; the group if each reads alone (the failure was the file's)."""
    def first_failing(handle):
        for name in names:
            if f"{group_name}/{name}/value" not in handle or _row_fails(handle[f"{group_name}/{name}/value"],
                                                                         file_index):
                return f"'/{group_name}/{name}/value'"
        return f"'/{group_name}'"

    try:
        return read_retrying(path, first_failing)
    except (OSError, KeyError):
        return f"'/{group_name}'"


def readable_rows(dataset: h5py.Dataset, count: int, fill) -> np.ndarray:
    """The first `count` rows of a 1-D dataset, row by row if a whole read fails, `fill` where a row cannot be read."""
    try:
        return np.asarray(dataset[:count])
    except OSError:
        rows = []
        for index in range(count):
            try:
                rows.append(dataset[index])
            except OSError:
                rows.append(fill)
        return np.asarray(rows)


def damaged_frames(path) -> dict[int, str]:
    """Every stored frame of a ringlmp trajectory that fails to read (a Fletcher32 checksum, a chunk lost): file
    frame index -> "frame <index> (step <step>): /<dataset>" (the first damaged dataset); {} for an intact file or
    a foreign one. Reads every chunk once."""
    def check(h5file):
        if PARTICLE_GROUP not in h5file:
            return {}
        count = published_frames(h5file)
        steps = readable_rows(h5file[f"{PARTICLE_GROUP}/position/step"], count, fill=-1)
        found = {}
        for dataset in series_datasets(h5file):
            for index in range(min(count, dataset.shape[0])):
                if _row_fails(dataset, index):
                    found.setdefault(index, f"frame {index} (step {int(steps[index])}): {dataset.name}")
        return dict(sorted(found.items()))

    return read_retrying(path, check)
