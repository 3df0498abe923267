"""Diagnostics of Hill-frame H5MD ring-patch trajectories (Lu, Ballouz & Richardson 2018 §2.4, §3, §4).

Imports only ringlmp.physics and ringlmp.io from ringlmp. Every analysis is one class: ``__init__`` stores the
inputs, ``run()`` returns ``self``, results are in ``.results``. See docs/analysis.md.
"""
from ringlmp.io.dump import convert_dump
from ringlmp.io.h5md import Frame, H5MDWriter, Trajectory, TrajectoryError
from ringlmp.physics.lattice import ShearLattice
from ringlmp.physics.ring import toomre_q, toomre_wavelength

from .aggregates import Aggregates
from .body_energy import BodyEnergy
from .body_mass import BodyMassFunction
from .clumps import ClumpFinder, find_clump
from .contrast import SurfaceDensityContrast
from .dispersion import VelocityDispersion
from .energy import KineticEnergy
from .equilibrium import EquilibriumDetector
from .final_orbit import final_orbit_frames, final_orbit_quantity, final_orbit_selection
from .figures import plot_snapshot
from .optical_depth import OpticalDepth, RayTracer
from .overlaps import OverlapStatistics
from .pipeline import analyze
from .sizes import SizeResolved
from .stability import ToomreQ
from .tremaine import TremaineLimit, max_structure_size
from .universe import universe, write_trajectory
from .vertical import VerticalStructure
from .wakes import WakeSpectrum

__all__ = ["Aggregates", "BodyEnergy", "BodyMassFunction", "ClumpFinder", "EquilibriumDetector", "Frame",
           "H5MDWriter", "KineticEnergy", "OpticalDepth", "OverlapStatistics", "RayTracer", "ShearLattice",
           "SizeResolved", "SurfaceDensityContrast", "ToomreQ", "Trajectory", "TrajectoryError", "TremaineLimit", "VelocityDispersion",
           "VerticalStructure", "WakeSpectrum", "analyze", "convert_dump", "final_orbit_frames", "final_orbit_quantity",
           "final_orbit_selection", "find_clump", "max_structure_size", "plot_snapshot", "toomre_q",
           "toomre_wavelength", "universe", "write_trajectory"]
