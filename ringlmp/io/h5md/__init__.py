"""ringlmp's H5MD 1.1 trajectory in the Hill frame, SI units (docs/h5md_layout.md), one concern per module:

- layout: the file's names (groups, time series, observables, units, HDF5 file format), how it is opened, and the
  datasets a frame's rows occupy; its docstring gives the layout's reasons;
- access: reading a file a run may be writing or a crash may have cut or left open (the retried read, the
  salvaging view) and the frames a reader may use (published, stored wholly before a cut);
- writer: the one writer: `create`, `append_frame` (a run's frames) and `H5MDWriter` over them (a converter's);
- repair: a crashed run's file: frames dropped past a step, recorded as recomputed, copied into a rebuilt file,
  and found damaged;
- reader: `Trajectory` and its `Frame`, and the small reads a resume makes.

The names below are the package's public ones (``from ringlmp.io import h5md; h5md.Trajectory(path)``).
"""
from ringlmp.io.h5md.access import LIVE_WINDOW, intact_frames, published_frames
from ringlmp.io.h5md.layout import (INTERVAL_OBSERVABLES, OBSERVABLES, PARTICLE_GROUP, PUBLISHED_FRAMES, RECOMPUTED,
                                    TIME_SERIES)
from ringlmp.io.h5md.reader import (Frame, Trajectory, TrajectoryError, energy_history, frame_steps,
                                    recorded_config_toml, recorded_images, recorded_velocities)
from ringlmp.io.h5md.repair import (RebuildReport, damaged_frames, last_frame, mark_recomputed, rebuild,
                                    truncate_after)
from ringlmp.io.h5md.writer import H5MDWriter, append_frame, create
from ringlmp.io.salvage import needs_salvage

__all__ = ["INTERVAL_OBSERVABLES", "LIVE_WINDOW", "OBSERVABLES", "PARTICLE_GROUP", "PUBLISHED_FRAMES", "RECOMPUTED",
           "TIME_SERIES", "Frame", "H5MDWriter", "RebuildReport", "Trajectory", "TrajectoryError", "append_frame",
           "create", "damaged_frames", "energy_history", "frame_steps", "intact_frames", "last_frame", "mark_recomputed",
           "needs_salvage", "published_frames", "rebuild", "recorded_config_toml", "recorded_images",
           "recorded_velocities", "truncate_after"]
