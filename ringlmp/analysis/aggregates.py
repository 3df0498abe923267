"""Aggregates: bodies of touching particles, per frame, and the shear across the largest.

The paper's clump finder (clumps.py) measures the densest projected clump from its cell and stops at a branch
limit; it cannot say how much of the ring one body holds, nor whether that body shears. Here an aggregate is a set
of particles connected through bonds on the shear-periodic lattice, by one of BODY_DEFINITIONS: "linked" (the
records' definition), neighbours closer than (1 + LINK_GAP)(R_i + R_j), the small gap keeping a contact that is
open for a moment in its body; "touching", overlapping neighbours only (|x_i - x_j| < R_i + R_j), the pairs the
bridge cohesion holds.

Per frame, of the largest aggregate: its share of the particles, its radial width and azimuthal length (the extent
of the radial and azimuthal bins of LINK_BIN_RADII radii it occupies, so a body that wraps the periodic boundary is
measured whole, its azimuthal bins counted at its radial image nearest its centre; a body as wide or long as the
patch percolates it), and the shear across it, the slope of v_y
against x over its particles in units of Omega: -1.5 is the Keplerian shear of free particles, 0 the rigid annulus
of Tremaine (2003), a rigid clump spinning at omega_z gives omega_z / Omega. Also the aggregates of at least
MIN_MEMBERS particles and the share of the particles they hold.
"""
from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import breadth_first_order, connected_components

from ringlmp.physics.hill import SHEAR_RATE, image_velocity_shift
from ringlmp.physics.lattice import ShearLattice
from ringlmp.physics.overlaps import contact_pairs

from .base import AnalysisBase, quantity

LINK_GAP = 0.02  # "linked": neighbours closer than (1 + LINK_GAP)(R_i + R_j) belong to one aggregate
BODY_DEFINITIONS = {"linked": LINK_GAP, "touching": 0.0}  # name -> bond gap, relative to R_i + R_j
MIN_MEMBERS = 50  # an aggregate counted in `count` holds at least this many particles
LINK_BIN_RADII = 2.0  # bin width (reference radii) of the occupied extent
PERCOLATING_SHARE = 0.95  # an aggregate whose extent covers this share of a period percolates that direction


def link_gap(definition: str) -> float:
    """The bond gap (relative to R_i + R_j) of a body definition, one of BODY_DEFINITIONS."""
    if definition not in BODY_DEFINITIONS:
        raise ValueError(f"definition must be one of {tuple(BODY_DEFINITIONS)}, got {definition!r}")
    return BODY_DEFINITIONS[definition]


def labels_of_bonds(pairs, n_particles: int) -> np.ndarray:
    """Body label of each particle (0 .. n-1, largest body first) from bonded pairs (M, 2)."""
    graph = coo_matrix((np.ones(len(pairs)), (pairs[:, 0], pairs[:, 1])), shape=(n_particles, n_particles))
    _, labels = connected_components(graph, directed=False)
    sizes = np.bincount(labels)
    rank = np.empty_like(sizes)
    rank[np.argsort(-sizes, kind="stable")] = np.arange(len(sizes))
    return rank[labels]


def aggregate_labels(positions_hill, radii, lattice: ShearLattice, gap: float = LINK_GAP) -> np.ndarray:
    """Aggregate label of each particle (0 .. n-1, largest aggregate first) for bonds closer than
    (1 + gap)(R_i + R_j); positions (N, 3) m, radii (N,) m."""
    pairs, _ = contact_pairs(positions_hill, radii, lattice, gap=gap)
    return labels_of_bonds(pairs, len(radii))


def contiguous_positions(positions_hill, pairs, labels, lattice: ShearLattice) -> np.ndarray:
    """Positions (N, 3) m with each body's particles at the images joined to its first particle through its bonds.

    Each bond (pairs (M, 2), shorter than L/2) is taken at its minimum image; a spanning tree of each body (breadth
    first from its lowest-index particle) carries the offsets, so a body of any extent short of a full period is
    whole. A body that wraps a full period is cut where its tree closes the period. positions_hill (N, 3) m, inside
    the fundamental rectangle; labels (N,) from labels_of_bonds."""
    n = len(labels)
    roots = np.full(labels.max() + 1, n)
    np.minimum.at(roots, labels, np.arange(n))
    # one search from a virtual node n joined to every body's root visits every body
    rows = np.concatenate([pairs[:, 0], np.full(len(roots), n)])
    cols = np.concatenate([pairs[:, 1], roots])
    graph = coo_matrix((np.ones(len(rows)), (rows, cols)), shape=(n + 1, n + 1)).tocsr()
    _, predecessors = breadth_first_order(graph, n, directed=False, return_predecessors=True)
    parent = predecessors[:n].copy()
    parent[roots] = roots
    offset = np.zeros((n, 3))
    dx, dy = lattice.minimum_image(positions_hill[:, 0] - positions_hill[parent, 0],
                                   positions_hill[:, 1] - positions_hill[parent, 1])
    offset[:, 0], offset[:, 1] = dx, dy
    offset[:, 2] = positions_hill[:, 2] - positions_hill[parent, 2]
    offset[roots] = 0.0
    while np.any(parent != parent[parent]):  # pointer doubling: offsets to the root in log2(depth) passes
        offset += offset[parent]
        parent = parent[parent]
    return positions_hill[parent] + offset


def occupied_extent(coordinate, period: float, bin_width: float) -> float:
    """Total length (m) of the bins of about `bin_width` on a circle of length `period` that hold a coordinate."""
    n_bins = max(1, int(round(period / bin_width)))
    bins = np.floor(np.mod(coordinate, period) / period * n_bins).astype(np.int64)
    return len(np.unique(bins)) * period / n_bins


def nearest_images(positions_hill, velocities_hill, lattice: ShearLattice, omega_orbit: float):
    """One body's particles moved to the radial image nearest the body's circular-mean x: (x, y, v_y) [m, m, m/s],
    y on the azimuthal circle and v_y with the image's shear velocity (image of (x, y) at (x + L_x, y - s))."""
    x, y, vy = positions_hill[:, 0], positions_hill[:, 1], velocities_hill[:, 1]
    length = lattice.length_radial
    phase = 2.0 * np.pi * x / length
    centre = length / (2.0 * np.pi) * np.arctan2(np.sin(phase).mean(), np.cos(phase).mean())
    shift = np.round((x - centre) / length)  # radial lattice vectors subtracted
    return (x - shift * length, lattice.wrap_azimuthal(y + shift * lattice.shear_offset),
            vy + shift * image_velocity_shift(omega_orbit, length))


def shear_of(x, vy, omega_orbit: float) -> float:
    """Least-squares slope d v_y / d x over one body's particles at their nearest images (x [m], v_y [m/s] from
    nearest_images), in units of Omega (Keplerian -1.5); nan for a body without radial extent."""
    return float(np.polyfit(x, vy, 1)[0]) / omega_orbit if np.ptp(x) > 0.0 else float("nan")


class Aggregates(AnalysisBase):
    """Per frame: the largest aggregate's share of the particles, radial width [m], azimuthal length [m], the
    shear across it [Omega; Keplerian -1.5, rigid 0], whether it percolates the patch, and the count and particle
    share of the aggregates of >= MIN_MEMBERS particles.

    definition: what bonds a body, one of BODY_DEFINITIONS; the pipeline's (and every record's) is "linked".

    Results, each (F,): ``time`` [s], ``largest_share``, ``largest_width`` [m], ``largest_length`` [m],
    ``largest_shear`` [Omega], ``percolates`` (bool), ``count``, ``share_in_aggregates``.
    """

    key = "aggregates"
    frames_used = "sampled"
    order = 55
    columns = {"largest_aggregate_share": ("largest_share", "value"),
               "largest_aggregate_share_err": ("largest_share", "error"),
               "largest_aggregate_width_m": ("largest_width", "value"),
               "largest_aggregate_length_m": ("largest_length", "value"),
               "largest_aggregate_shear_omega": ("largest_shear", "value"),
               "aggregates_percolating_frames": ("percolates", "value")}

    def __init__(self, trajectory, frames=None, definition: str = "linked"):
        super().__init__(trajectory, frames)
        self.gap = link_gap(definition)
        self.definition = definition

    def _prepare(self):
        self._rows = []

    def _single_frame(self, frame):
        radii = self.trajectory.radius
        lattice = frame.lattice
        labels = aggregate_labels(frame.positions_hill, radii, lattice, self.gap)
        sizes = np.bincount(labels)
        members = labels == 0
        bin_width = LINK_BIN_RADII * float(np.mean(radii))
        omega = self.trajectory.omega_orbit
        x_near, y_near, vy_near = nearest_images(frame.positions_hill[members], frame.velocities_hill[members],
                                                 lattice, omega)
        width = occupied_extent(x_near, lattice.length_radial, bin_width)
        length = occupied_extent(y_near, lattice.length_azimuthal, bin_width)
        percolates = (width >= PERCOLATING_SHARE * lattice.length_radial
                      or length >= PERCOLATING_SHARE * lattice.length_azimuthal)
        shear = shear_of(x_near, vy_near, omega) if sizes[0] >= MIN_MEMBERS else float("nan")
        large = sizes >= MIN_MEMBERS
        self._rows.append((sizes[0] / len(radii), width, length, shear, percolates, int(large.sum()),
                           sizes[large].sum() / len(radii)))

    def _conclude(self):
        names = ("largest_share", "largest_width", "largest_length", "largest_shear", "percolates", "count",
                 "share_in_aggregates")
        columns = list(zip(*self._rows)) if self._rows else [[] for _ in names]
        for name, column in zip(names, columns):
            self.results[name] = np.asarray(column, dtype=bool if name == "percolates" else float)

    def summary(self) -> dict:
        r = self.results
        entry = {name: quantity(r[name], unit) for name, unit in
                 (("largest_share", ""), ("largest_width", "m"), ("largest_length", "m"), ("count", ""),
                  ("share_in_aggregates", ""))}
        shear = np.asarray(r.largest_shear, dtype=float)
        entry["largest_shear"] = (quantity(shear[np.isfinite(shear)], "Omega") if np.isfinite(shear).any()
                                  else {"value": None, "error": None, "unit": "Omega"})
        entry["largest_shear"]["keplerian"] = -SHEAR_RATE
        entry["percolates"] = {"value": float(np.mean(r.percolates)) if len(r.percolates) else None, "error": None,
                               "unit": "share of frames"}
        entry["link_gap"] = self.gap
        entry["min_members"] = MIN_MEMBERS
        return entry
