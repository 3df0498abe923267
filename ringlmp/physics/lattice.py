"""Shear-periodic lattice of the Hill-frame patch (see docs/h5md_layout.md).

The patch tiles the plane with lattice vectors ``e_radial = (L_x, -s)`` and ``e_azimuthal = (0, L_y)``: the
radial image of a point ``(x, y)`` sits at ``(x + L_x, y - s)``. The fundamental domain used throughout is the
rectangle ``[-L_x/2, L_x/2) x [-L_y/2, L_y/2)``.
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True)
class ShearLattice:
    """Lattice of one frame.

    Parameters
    ----------
    length_radial : L_x [m]
    length_azimuthal : L_y [m]
    shear_offset : s [m], azimuthal offset of the radial image (image of (x, y) at (x + L_x, y - s))
    length_vertical : L_z [m] (nominal; the ring is not periodic in z)
    """

    length_radial: float
    length_azimuthal: float
    shear_offset: float
    length_vertical: float = np.inf

    @classmethod
    def from_edges(cls, box_edges_hill: np.ndarray) -> "ShearLattice":
        """Build from the (3, 3) H5MD edge matrix (rows e_radial, e_azimuthal, e_vertical) [m]."""
        edges = np.asarray(box_edges_hill, dtype=float)
        if edges.shape != (3, 3):
            raise ValueError(f"box_edges_hill must have shape (3, 3), got {edges.shape}")
        off_lattice = [edges[0, 2], edges[1, 0], edges[1, 2], edges[2, 0], edges[2, 1]]
        if np.any(np.abs(off_lattice) > 1e-9 * np.abs(edges).max()):
            raise ValueError(f"box_edges_hill is not a shear-periodic Hill lattice: {edges.tolist()}")
        if edges[0, 0] <= 0 or edges[1, 1] <= 0:
            raise ValueError(f"box lengths must be positive, got L_x={edges[0, 0]}, L_y={edges[1, 1]}")
        return cls(float(edges[0, 0]), float(edges[1, 1]), float(-edges[0, 1]), float(edges[2, 2]))

    @property
    def area(self) -> float:
        """Patch area L_x L_y [m^2]."""
        return self.length_radial * self.length_azimuthal

    def edges(self) -> np.ndarray:
        """The (3, 3) H5MD edge matrix [m]."""
        return np.array([[self.length_radial, -self.shear_offset, 0.0],
                         [0.0, self.length_azimuthal, 0.0],
                         [0.0, 0.0, self.length_vertical]])

    def wrap(self, x_hill: np.ndarray, y_hill: np.ndarray):
        """Map points into the fundamental rectangle.

        Returns ``(x, y, n_radial)`` where ``n_radial`` is the number of radial lattice vectors subtracted; a
        velocity carried along must gain ``+SHEAR_RATE Omega L_x n_radial`` (hill.image_velocity_shift) in y (the image moves with the shear).
        """
        n_radial = np.floor((np.asarray(x_hill) + 0.5 * self.length_radial) / self.length_radial)
        x = x_hill - n_radial * self.length_radial
        y = self.wrap_azimuthal(y_hill + n_radial * self.shear_offset)
        return x, y, n_radial.astype(np.int64)

    def wrap_azimuthal(self, y_hill: np.ndarray) -> np.ndarray:
        """Wrap azimuthal coordinates into [-L_y/2, L_y/2) [m]."""
        half = 0.5 * self.length_azimuthal
        return np.mod(np.asarray(y_hill) + half, self.length_azimuthal) - half

    def minimum_image(self, dx_hill: np.ndarray, dy_hill: np.ndarray):
        """The shortest lattice-equivalent in-plane displacement ``(dx, dy)`` [m] of displacements ``(dx, dy)`` [m].

        For a sheared frame MDAnalysis's PBC tools cannot do this (they lay the first box vector along +x).
        """
        dx_hill, dy_hill = np.asarray(dx_hill, dtype=float), np.asarray(dy_hill, dtype=float)
        nearest_row = np.round(dx_hill / self.length_radial)
        # that radial row and its two neighbours (the shear can make a neighbouring row closer)
        n_radial = np.stack([nearest_row - 1.0, nearest_row, nearest_row + 1.0])
        dx = dx_hill - n_radial * self.length_radial
        dy = self.wrap_azimuthal(dy_hill + n_radial * self.shear_offset)
        nearest = np.argmin(dx * dx + dy * dy, axis=0)[np.newaxis]
        return np.take_along_axis(dx, nearest, axis=0)[0], np.take_along_axis(dy, nearest, axis=0)[0]

    def images(self, x_hill: np.ndarray, y_hill: np.ndarray, margin_radial: float, margin_azimuthal: float):
        """All periodic images (including the originals) of in-domain points within a margin of the rectangle.

        Returns ``(x, y, source)`` with ``source`` the index of the original point of each image.
        """
        half_x, half_y = 0.5 * self.length_radial, 0.5 * self.length_azimuthal
        n_i = int(np.ceil(margin_radial / self.length_radial))
        n_j = int(np.ceil(margin_azimuthal / self.length_azimuthal)) + 1
        xs, ys, sources = [], [], []
        index = np.arange(len(x_hill))
        for i in range(-n_i, n_i + 1):
            x_i = x_hill + i * self.length_radial
            keep_i = np.abs(x_i) <= half_x + margin_radial
            if not keep_i.any():
                continue
            y_i = self.wrap_azimuthal(y_hill[keep_i] - i * self.shear_offset)
            for j in range(-n_j, n_j + 1):
                y_ij = y_i + j * self.length_azimuthal
                keep = np.abs(y_ij) <= half_y + margin_azimuthal
                xs.append(x_i[keep_i][keep])
                ys.append(y_ij[keep])
                sources.append(index[keep_i][keep])
        return np.concatenate(xs), np.concatenate(ys), np.concatenate(sources)

    def reciprocal_wavevector(self, mode_radial, mode_azimuthal):
        """Wavevector (k_x, k_y) [rad m^-1] of lattice Fourier mode (m, n): k.e_radial = 2 pi m, k.e_azimuthal = 2 pi n."""
        m = np.asarray(mode_radial, dtype=float)
        n = np.asarray(mode_azimuthal, dtype=float)
        k_x = 2 * np.pi * (m / self.length_radial + n * self.shear_offset / self.area)
        k_y = 2 * np.pi * n / self.length_azimuthal
        return k_x, k_y
