"""A ringlmp trajectory as an MDAnalysis Universe: radii and masses as topology attributes, the sheared box as its
dimensions, times in seconds, positions in the Hill frame in metres (no unit conversion)."""
from __future__ import annotations

from pathlib import Path

import MDAnalysis
from MDAnalysis.coordinates.H5MD import H5MDReader

from ringlmp.io.h5md import Trajectory

from .pipeline import resolve_trajectory_path


class HillH5MDReader(H5MDReader):
    """MDAnalysis's H5MD reader, also knowing the H5MD length unit "m" of ringlmp's positions and box (MDAnalysis's
    own table has Angstrom, nm, pm and fm only, and refuses a file in m). Read with convert_units=False: MDAnalysis
    cannot convert metres, so lengths stay in m and times in s. Pass it as ``format=HillH5MDReader``."""

    _unit_translation = {**H5MDReader._unit_translation,
                         "length": {**H5MDReader._unit_translation["length"], "m": "m"}}


def universe(path) -> MDAnalysis.Universe:
    """MDAnalysis Universe of a ringlmp trajectory file or run folder (read with HillH5MDReader)."""
    path = resolve_trajectory_path(path)
    trajectory = Trajectory(path)  # validates the file and reads radii and masses
    u = MDAnalysis.Universe.empty(trajectory.n_particles, trajectory=True)
    u.add_TopologyAttr("radii", trajectory.radius)
    u.add_TopologyAttr("masses", trajectory.mass)
    u.add_TopologyAttr("ids", range(1, trajectory.n_particles + 1))
    u.load_new(str(Path(path)), format=HillH5MDReader, convert_units=False)
    return u

# MDAnalysis writes no LAMMPS dump (it only reads them): the deck's own dump is one, for a standalone run
VIEWER_FORMATS = {".xyz": "XYZ (OVITO, VMD)", ".dcd": "DCD (VMD with the .pdb written beside it; OVITO)",
                  ".pdb": "multi-model PDB (VMD, OVITO)"}


def write_trajectory(path, out_path, frames=None) -> Path:
    """Write a ringlmp trajectory (file or run folder) for particle viewers through MDAnalysis; returns out_path.

    The format follows out_path's suffix (VIEWER_FORMATS): .xyz (OVITO and VMD), .dcd (VMD: load the .pdb written
    alongside as topology), .pdb (every frame a MODEL; 8.3f columns: |x| < 10 km). Lengths stay in metres, written
    as if they were Angstrom (viewers assume Angstrom; the numbers are m); every particle is named ``P``, and
    PDB's B-factor column (tempfactors) holds its radius in m. frames: None (all), slice or index list.
    """
    out_path = Path(out_path)
    suffix = out_path.suffix.lower()
    if suffix not in VIEWER_FORMATS:
        raise ValueError(f"{out_path}: unknown format {suffix!r}; use one of {', '.join(VIEWER_FORMATS)}")
    u = universe(path)
    out_path.parent.mkdir(parents=True, exist_ok=True)
    u.add_TopologyAttr("names", ["P"] * u.atoms.n_atoms)
    u.add_TopologyAttr("types", ["1"] * u.atoms.n_atoms)
    u.add_TopologyAttr("elements", ["P"] * u.atoms.n_atoms)
    u.add_TopologyAttr("tempfactors", u.atoms.radii)
    for name, value in (("record_types", "ATOM"), ("chainIDs", "A"), ("formalcharges", 0)):  # PDB's other columns
        u.add_TopologyAttr(name, [value] * u.atoms.n_atoms)
    selected = u.trajectory[frames] if frames is not None else u.trajectory
    with MDAnalysis.Writer(str(out_path), n_atoms=u.atoms.n_atoms, multiframe=True) as writer:
        for _ts in selected:
            writer.write(u.atoms)
    if suffix == ".dcd":  # DCD holds coordinates only: VMD needs a topology file beside it
        u.trajectory[0]
        u.atoms.write(str(out_path.with_suffix(".pdb")))
    return out_path
