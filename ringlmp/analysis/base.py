"""MDAnalysis-style analysis skeleton and the registry of the diagnostics `ringlmp analyze` runs.

``__init__`` stores inputs, ``run()`` walks frames (recording their times in ``results.time``) and returns ``self``.
A diagnostic the pipeline and the sweep report pick up is a subclass with a ``key``: it says which frames it wants
(``frames_used``), how it appears in analysis.json (``summary()``, quantities with units), which of those become
summary.csv columns (``columns``) and which figures it draws (``figures()``). Defining the class registers it.
"""
from __future__ import annotations

from abc import ABC

import numpy as np
from MDAnalysis.analysis.results import Results

from ringlmp.io.h5md import Frame, Trajectory

FRAME_SETS = ("all", "equilibrated", "sampled")
REGISTRY: dict[str, type["AnalysisBase"]] = {}


def quantity(values, unit, **extra):
    """Mean and standard deviation over frames (ddof=1; None for one frame) of per-frame values, JSON-ready."""
    values = np.asarray(values, dtype=float)
    error = values.std(axis=0, ddof=1).tolist() if len(values) > 1 else None
    return {"value": values.mean(axis=0).tolist(), "error": error, "unit": unit, **extra}


class AnalysisBase(ABC):
    """Walks the selected frames of a :class:`Trajectory` through ``_prepare`` -> ``_single_frame`` -> ``_conclude``.

    trajectory: the trajectory to analyse; frames: optional further selection (indices into ``trajectory``'s
    selection, or a slice).

    Registered diagnostics set: ``key`` (analysis.json key), ``frames_used`` (one of FRAME_SETS), ``columns``
    (summary.csv column name -> (key path inside the summary..., "value" or "error"[, vector index])), ``version``
    (raised whenever what ``summary()`` holds changes, so that reports re-analyse runs analysed before), and
    override ``summary()`` / ``figures()``; ``options(n_rays=..., seed=...)`` maps pipeline options to arguments.
    """

    key: str | None = None
    frames_used: str = "sampled"
    columns: dict[str, tuple] = {}
    order: int = 100  # position in analysis.json
    version: int = 1  # of the summary's content; analysis.json records it per key

    def __init_subclass__(cls, **kwargs):
        super().__init_subclass__(**kwargs)
        if cls.key is not None:
            if cls.frames_used not in FRAME_SETS:
                raise TypeError(f"{cls.__name__}.frames_used = {cls.frames_used!r}: one of {FRAME_SETS}")
            REGISTRY[cls.key] = cls

    def __init__(self, trajectory: Trajectory, frames=None):
        self.trajectory = trajectory if frames is None else trajectory.select(frames)
        self.results = Results()

    @classmethod
    def options(cls, **pipeline_options) -> dict:
        """Constructor keywords from the pipeline's options (n_rays, seed); none by default."""
        return {}

    def run(self):
        """Analyse every selected frame; record their times (s) in ``results.time``; return ``self``."""
        self._prepare()
        times = []
        for frame in self.trajectory:
            times.append(frame.time)
            self._single_frame(frame)
        self._conclude()
        self.results.time = np.array(times)
        return self

    def _prepare(self):
        pass

    def _single_frame(self, frame: Frame):
        """Analyse one frame: each analysis defines it, unless it overrides run() (e.g. one that reads only the
        trajectory's observables and needs no particle data)."""
        raise TypeError(f"{type(self).__name__} defines neither _single_frame nor run()")

    def _conclude(self):
        pass

    def summary(self) -> dict:
        """This diagnostic's analysis.json entry (quantities with value, error, unit)."""
        return {}

    def figures(self, out_dir) -> dict[str, str]:
        """Draw this diagnostic's figures into out_dir; {figure name: file name}."""
        return {}


def column_value(summary: dict, path: tuple):
    """The value a `columns` entry names in a diagnostic's summary (None where missing)."""
    *keys, field = path if not isinstance(path[-1], int) else path[:-1]
    index = path[-1] if isinstance(path[-1], int) else None
    node = summary
    for key in keys:
        node = node.get(key, {}) if isinstance(node, dict) else {}
    value = node.get(field) if isinstance(node, dict) else None
    if index is not None and isinstance(value, list):
        value = value[index]
    return value
