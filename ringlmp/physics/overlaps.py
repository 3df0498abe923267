"""Overlaps of touching spheres in the sheared periodic patch: per-particle largest overlap and summary statistics."""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from ringlmp.physics.lattice import ShearLattice

MAX_OVERLAP_DIAMETERS = 0.25  # a pair pushed a quarter diameter into each other is no longer a contact


def contact_pairs(positions_hill: np.ndarray, radii: np.ndarray, lattice: ShearLattice, gap: float = 0.0):
    """Pairs (i, j) of spheres closer than (1 + gap)(R_i + R_j), across the periodic images, and R_i + R_j - d_ij
    (m: their overlap, negative for a pair apart by less than the gap).

    positions_hill (N, 3) in m, inside the lattice's fundamental rectangle; radii (N,) in m; gap >= 0, relative to
    R_i + R_j (0: overlapping pairs only). Each pair once."""
    radii = np.asarray(radii, dtype=float)
    reach = 2.0 * (1.0 + gap) * float(radii.max())
    x_img, y_img, source = lattice.images(positions_hill[:, 0], positions_hill[:, 1], reach, reach)
    points = np.column_stack([x_img, y_img, positions_hill[source, 2]])
    tree = cKDTree(points)
    pairs = tree.query_pairs(reach, output_type="ndarray")
    if len(pairs) == 0:
        return np.zeros((0, 2), dtype=np.int64), np.zeros(0)
    i, j = source[pairs[:, 0]], source[pairs[:, 1]]
    distance = np.linalg.norm(points[pairs[:, 0]] - points[pairs[:, 1]], axis=1)
    overlap = radii[i] + radii[j] - distance
    keep = (distance < (1.0 + gap) * (radii[i] + radii[j])) & (i != j)
    i, j, overlap = i[keep], j[keep], overlap[keep]
    # an original-image pair appears once per image it has inside the margin: keep one entry per (i, j)
    key = np.minimum(i, j) * len(radii) + np.maximum(i, j)
    _, first = np.unique(key, return_index=True)
    return np.column_stack([np.minimum(i, j), np.maximum(i, j)])[first], overlap[first]


def overlap_statistics(positions_hill, radii, lattice: ShearLattice, thresholds=(0.01, 0.05)) -> dict:
    """Fractions of particles overlapping a neighbour by more than each threshold (in diameters 2 R_i of the
    particle), and the largest overlap in m and in diameters of the smaller sphere of its pair."""
    radii = np.asarray(radii, dtype=float)
    pairs, overlap = contact_pairs(positions_hill, radii, lattice)
    relative = np.zeros(len(radii))
    if len(overlap):
        np.maximum.at(relative, pairs[:, 0], overlap / (2.0 * radii[pairs[:, 0]]))
        np.maximum.at(relative, pairs[:, 1], overlap / (2.0 * radii[pairs[:, 1]]))
    smaller = np.minimum(radii[pairs[:, 0]], radii[pairs[:, 1]]) if len(overlap) else np.ones(0)
    return {"fraction_above": {float(t): float(np.mean(relative > t)) for t in thresholds},
            "max_overlap": float(overlap.max()) if len(overlap) else 0.0,
            "max_overlap_diameters": float((overlap / (2.0 * smaller)).max()) if len(overlap) else 0.0,
            "contacts_per_particle": 2.0 * len(overlap) / len(radii)}
