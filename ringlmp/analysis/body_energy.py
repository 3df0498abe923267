"""Kinetic energy of a frame split by bodies: their translation, their rotation, the motion inside them.

All velocities are peculiar, w = v - u(x) with u = (0, -1.5 Omega x, 0) the Keplerian shear; w is the same at every
periodic image of a particle, so a body across the sheared boundary needs only its positions made contiguous
(aggregates.contiguous_positions). For a body b of mass M_b, centre X_b and centre-of-mass velocity V_b, d_i =
x_i - X_b and h_i = v_i - V_b (Hill frame):

* translation: 1/2 M_b |V_b - u(X_b)|^2 = 1/2 M_b |<w>_b|^2 (u is linear, so u(X_b) is the mass mean of u(x_i));
* rotation: the body's bulk motion, the mass-weighted least-squares fit of h_i by omega x d_i + beta s(d_i), a
  rigid rotation at omega [rad s-1] plus the share beta of the Keplerian shear across the body, s(d) = (0, -1.5
  Omega d_x, 0); its energy relative to the local shear, sum 1/2 m |omega x d + (beta - 1) s(d)|^2. A rigid body
  has beta = 0 and holds here all its energy relative to the shear, 1/2 sum m |omega x d - s(d)|^2 (non-rotating,
  it still resists the shear across it); a loose body flowing with the shear has beta = 1, omega = 0 and none;
* internal: the rest, sum 1/2 m |h - omega x d - beta s(d)|^2, the particles' motion that no rotation or shear of
  their body explains.

The fitted fields form a linear space holding s, so the fit is an orthogonal projection of the peculiar motion
about the centre and the three parts add up to the total translational kinetic energy relative to the local
shear, sum 1/2 m |w|^2, to round-off. A body of one particle has only translation. For a body of few particles
the fit holds most of their relative motion (a touching pair's spin about its centre, and its approach speed when
its axis is oblique in x and y). The particles' own spin, 1/2 (2/5 m R^2) |omega_i|^2, is reported apart
(``spin``), as KineticEnergy's rotational part, not in the body's rotation. All parts per unit mass of the frame
(J kg-1): the four add up to KineticEnergy's total.
"""
from __future__ import annotations

import numpy as np

from ringlmp.physics.constants import SHEAR_RATE
from ringlmp.physics.hill import peculiar_velocities
from ringlmp.physics.overlaps import contact_pairs
from ringlmp.physics.ring import kinetic_energy_per_mass

from .aggregates import contiguous_positions, labels_of_bonds, link_gap
from .base import AnalysisBase

FIT_RCOND = 1e-10  # singular values of a body's fit below this share of its largest are dropped (collinear bodies)


def _body_sums(labels, weights, n_bodies):
    """Per body, the sum over its particles of ``weights`` (N, ...) -> (n_bodies, ...)."""
    flat = weights.reshape(len(labels), -1)
    sums = np.stack([np.bincount(labels, flat[:, k], minlength=n_bodies) for k in range(flat.shape[1])], axis=1)
    return sums.reshape((n_bodies,) + weights.shape[1:])


def _fit_fields(d):
    """(N, 3, 4) velocity fields of the fit at offsets d (N, 3) m: columns e_k x d (per rad s-1) and the Keplerian
    shear across the body per Omega, (0, -1.5 d_x, 0) (m)."""
    fields = np.zeros(d.shape + (4,))
    for k in range(3):
        fields[:, :, k] = np.cross(np.eye(3)[k], d)
    fields[:, 1, 3] = -SHEAR_RATE * d[:, 0]
    return fields


def kinetic_energy_split(positions_contiguous, v_peculiar, mass, labels, omega_orbit: float) -> dict:
    """Translational kinetic energy relative to the local shear, split into ``translation``, ``rotation`` and
    ``internal`` of the bodies (see the module notes), each summed over bodies [J] (divide by the mass for J kg-1).

    positions_contiguous (N, 3) m: each body whole (aggregates.contiguous_positions); v_peculiar (N, 3) m s-1,
    v - u(x) at the stored positions; mass (N,) kg; labels (N,) body of each particle (0 .. B-1); omega_orbit s-1.
    Also ``body_spin`` (B, 3) rad s-1 and ``body_shear_share`` (B,) beta, the fitted rotation and share of the
    Keplerian shear of each body (the minimum-norm fit where its fields are not independent; 0 for one particle)."""
    mass = np.asarray(mass, dtype=float)
    n_bodies = int(labels.max()) + 1
    body_mass = np.bincount(labels, mass, minlength=n_bodies)
    centre = _body_sums(labels, mass[:, None] * positions_contiguous, n_bodies) / body_mass[:, None]
    mean_peculiar = _body_sums(labels, mass[:, None] * v_peculiar, n_bodies) / body_mass[:, None]
    d = positions_contiguous - centre[labels]
    shear_across = np.zeros_like(d)
    shear_across[:, 1] = -SHEAR_RATE * omega_orbit * d[:, 0]
    relative_hill = v_peculiar - mean_peculiar[labels] + shear_across  # v_i - V_b
    fields = _fit_fields(d)
    weighted = mass[:, None, None] * fields
    gram = _body_sums(labels, np.einsum("nik,nil->nkl", weighted, fields), n_bodies)
    projection = _body_sums(labels, np.einsum("nik,ni->nk", weighted, relative_hill), n_bodies)
    coefficients = np.einsum("bkl,bl->bk", np.linalg.pinv(gram, rcond=FIT_RCOND, hermitian=True), projection)
    peculiar_coefficients = coefficients - np.array([0.0, 0.0, 0.0, omega_orbit])  # the fit less the local shear
    fitted = np.einsum("nik,nk->ni", fields, coefficients[labels])
    return {"translation": 0.5 * float(np.sum(body_mass * np.sum(mean_peculiar**2, axis=1))),
            "rotation": 0.5 * float(np.einsum("bk,bkl,bl->", peculiar_coefficients, gram, peculiar_coefficients)),
            "internal": 0.5 * float(np.sum(mass * np.sum((relative_hill - fitted) ** 2, axis=1))),
            "body_spin": coefficients[:, :3], "body_shear_share": coefficients[:, 3] / omega_orbit}


class BodyEnergy(AnalysisBase):
    """Kinetic energy per unit mass of each frame split by bodies (module notes): the bodies' ``translation``,
    ``rotation`` and the ``internal`` motion of their particles, relative to the local Keplerian shear, and the
    particles' own ``spin`` [J kg-1]; the four add up to KineticEnergy's total.

    definition: what bonds a body, one of aggregates.BODY_DEFINITIONS (default "touching": overlapping pairs).

    Results, each (F,): ``time`` [s], ``translation``, ``rotation``, ``internal``, ``spin`` [J kg-1].
    """

    PARTS = ("translation", "rotation", "internal", "spin")

    def __init__(self, trajectory, frames=None, definition: str = "touching"):
        super().__init__(trajectory, frames)
        self.gap = link_gap(definition)
        self.definition = definition

    def _prepare(self):
        self._rows = []

    def _single_frame(self, frame):
        traj = self.trajectory
        omega, mass, lattice = traj.omega_orbit, traj.mass, frame.lattice
        bonds, _ = contact_pairs(frame.positions_hill, traj.radius, lattice, gap=self.gap)
        labels = labels_of_bonds(bonds, len(mass))
        split = kinetic_energy_split(contiguous_positions(frame.positions_hill, bonds, labels, lattice),
                                     peculiar_velocities(frame.positions_hill, frame.velocities_hill, omega),
                                     mass, labels, omega)
        _, spin = kinetic_energy_per_mass(frame.positions_hill, frame.velocities_hill, frame.angular_velocities_hill,
                                          mass, traj.radius, omega)
        total_mass = float(np.sum(mass))
        self._rows.append((split["translation"] / total_mass, split["rotation"] / total_mass,
                           split["internal"] / total_mass, spin))

    def _conclude(self):
        columns = np.array(self._rows, dtype=float).reshape(-1, len(self.PARTS)).T
        for name, column in zip(self.PARTS, columns):
            self.results[name] = column
