"""``analyze``: every diagnostic over a run's trajectory, written to RUN_DIR/analysis.json plus PNG figures.

Every diagnostic registered in ringlmp.analysis.base.REGISTRY runs on the frames it asks for: all, the
equilibrated part (from the kinetic energy's MSER start) or up to ``n_sample_frames`` frames spread evenly over
it. Each reported quantity is ``{"value", "error", "unit"}`` with ``error`` the standard deviation over the frames
(the paper's convention), see docs/analysis.md.
"""
from __future__ import annotations

import importlib
import json
import pkgutil
import sys
from pathlib import Path

import numpy as np

from ringlmp.io.folder_layout import trajectory_in
from ringlmp.io.h5md.reader import Trajectory, TrajectoryError
from ringlmp.io.h5md.repair import damaged_frames

from .base import REGISTRY
from .equilibrium import DETECTOR_VERSION
from .figures import plot_trajectory_frame, plot_tremaine
from .tremaine import TremaineLimit, orbital_radius_from_omega

TREMAINE_BULK_DENSITY = 300.0  # kg m-3, the structure density used for the paper's Fig. 13
ENERGY_KEY = "kinetic_energy_per_mass"  # the diagnostic whose equilibrium start defines the equilibrated frames


def discover() -> dict:
    """Every registered diagnostic: importing each module of ringlmp.analysis registers the classes it defines."""
    package = Path(__file__).resolve().parent
    for info in pkgutil.iter_modules([str(package)]):
        importlib.import_module(f"{__package__}.{info.name}")
    return dict(sorted(REGISTRY.items(), key=lambda item: item[1].order))


def diagnostic_versions() -> dict:
    """{analysis.json key: version} of every registered diagnostic, and "equilibrium": the detector's, which picks
    every diagnostic's frames: an analysis.json recording other versions was made by other code and is stale."""
    return {"equilibrium": DETECTOR_VERSION, **{key: cls.version for key, cls in discover().items()}}


def resolve_trajectory_path(path_or_run_dir) -> Path:
    """RUN_DIR -> RUN_DIR/trajectory.h5; a file path is returned unchanged."""
    return trajectory_in(path_or_run_dir)


def _sample_indices(start, n_frames, n_sample):
    return np.unique(np.linspace(start, n_frames - 1, min(n_sample, n_frames - start)).round().astype(int))


def _without_damaged_frames(trajectory: Trajectory) -> tuple[Trajectory, list[str]]:
    """The selection less its frames that fail their checksums, each named on stderr, and their names;
    TrajectoryError if every selected frame is damaged."""
    damaged = damaged_frames(trajectory.path)
    hit = [index for index, file_index in enumerate(trajectory.frame_indices) if int(file_index) in damaged]
    if not hit:
        return trajectory, []
    names = [damaged[int(trajectory.frame_indices[index])] for index in hit]
    for name in names:
        print(f"ringlmp analyze: {trajectory.path}: {name} is damaged (fails its checksum): left out",
              file=sys.stderr)
    hit_set = set(hit)
    keep = [index for index in range(trajectory.n_frames) if index not in hit_set]
    if not keep:
        raise TrajectoryError(f"{trajectory.path}: every selected frame is damaged ({'; '.join(names)})")
    return trajectory.select(keep), names


def analyze(path_or_run_dir, frames=None, out_dir=None, omega_orbit=None, n_rays=1_000_000,
            oblique_rays=((30.0, 0.0),), n_sample_frames=5, seed=0) -> dict:
    """Run every registered diagnostic; write ``analysis.json`` and figures into ``out_dir`` (default: the run
    directory).

    path_or_run_dir: trajectory file, or a run directory holding ``trajectory.h5``; frames: selection (None, slice
    or index list) applied before everything else; omega_orbit: Omega [s-1] for files without /parameters
    omega_orbit; n_rays: Monte-Carlo rays per frame and direction; oblique_rays: (elevation B, azimuth phi) pairs
    [deg] for oblique optical depths; n_sample_frames: frames of the equilibrated part given to the "sampled"
    diagnostics. Returns the analysis dictionary (as written to JSON). The input is read before out_dir is made.
    """
    path = resolve_trajectory_path(path_or_run_dir)
    trajectory = Trajectory(path, frames=frames, omega_orbit=omega_orbit)
    trajectory, left_out = _without_damaged_frames(trajectory)
    omega = trajectory.omega_orbit
    out_dir = Path(out_dir) if out_dir is not None else path.parent
    out_dir.mkdir(parents=True, exist_ok=True)
    diagnostics = discover()
    options = {"n_rays": n_rays, "seed": seed, "oblique_rays": oblique_rays}

    energy = diagnostics[ENERGY_KEY](trajectory).run()
    start = energy.results.equilibrium_index
    frame_sets = {"all": trajectory, "equilibrated": trajectory.select(slice(start, None)),
                  "sampled": trajectory.select(_sample_indices(start, trajectory.n_frames, n_sample_frames))}
    sampled = frame_sets["sampled"]
    analysis = {
        "source": str(path),
        "frames": {"n_selected": trajectory.n_frames, "file_indices_sampled": sampled.frame_indices.tolist(),
                   "damaged_left_out": left_out,
                   "n_equilibrated": frame_sets["equilibrated"].n_frames},
        "omega_orbit": {"value": omega, "error": None, "unit": "s-1"},
        "equilibrium": {"time": {"value": energy.results.equilibrium_time, "error": None, "unit": "s"},
                        "equilibrated": energy.results.equilibrated, "method": "MSER on total kinetic energy"},
        "diagnostic_versions": diagnostic_versions(),
    }
    last = sampled[sampled.n_frames - 1]
    plot_trajectory_frame(trajectory, last, out_dir / "snapshot.png")
    figures = {"snapshot": "snapshot.png"}
    for key, cls in diagnostics.items():
        if getattr(cls, "needs_mass", False) and not trajectory.has_mass:
            continue
        diagnostic = energy if key == ENERGY_KEY else cls(frame_sets[cls.frames_used], **cls.options(**options)).run()
        analysis[key] = diagnostic.summary()
        figures.update(diagnostic.figures(out_dir))
    radius = orbital_radius_from_omega(omega)
    tremaine = TremaineLimit(bulk_density=TREMAINE_BULK_DENSITY, orbital_radius=radius).run().results
    analysis["tremaine"] = {"bulk_density": {"value": TREMAINE_BULK_DENSITY, "unit": "kg m-3"},
                            "orbital_radius": {"value": radius, "unit": "m"},
                            "cohesion": {"value": tremaine.cohesion.tolist(), "unit": "Pa"},
                            "max_structure_size": {"value": tremaine.max_size.tolist(), "unit": "m"}}
    plot_tremaine(out_dir / "tremaine.png", orbital_radius=radius)
    figures["tremaine"] = "tremaine.png"
    analysis["figures"] = figures
    (out_dir / "analysis.json").write_text(json.dumps(analysis, indent=2, allow_nan=True))
    return analysis
