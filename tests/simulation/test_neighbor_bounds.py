"""The neighbor lists have room for a particle inside a densely packed clump (the c = 0.32 Pa science run overflowed
LAMMPS's default of 2000 neighbours at 3.5 orbits): counted on an fcc packing of touching spheres, the densest."""

from __future__ import annotations

import itertools

import numpy as np

from ringlmp import load
from ringlmp.engine import deck
from ringlmp.config import DEFAULT_CONFIG_PATH, from_dict
from ringlmp.model.plan import make_plan


def fcc_neighbours(radius: float, reach: float) -> int:
    """Sites of an fcc packing of touching spheres of `radius` within `reach` of a site (the site excluded)."""
    a = 2.0 * np.sqrt(2.0) * radius  # cubic cell of an fcc lattice with nearest-neighbour distance 2 R
    n = int(np.ceil(reach / a)) + 1
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    cells = np.array(list(itertools.product(range(-n, n + 1), repeat=3)), dtype=float)
    sites = (cells[:, None, :] + basis[None, :, :]).reshape(-1, 3) * a
    distance = np.linalg.norm(sites, axis=1)
    return int(np.count_nonzero((distance > 0) & (distance <= reach)))


def test_a_particle_in_an_fcc_clump_fits_in_its_neighbor_list():
    plan = make_plan(load(DEFAULT_CONFIG_PATH).replace(contact={"softening": 1.0}))
    one, page = deck.neighbor_list_bounds(plan)
    reach = plan.gravity.cutoff + deck.skin_range(plan)[1]
    packed = fcc_neighbours(plan.config.physics.reference_radius, reach)
    assert packed > deck.LAMMPS_NEIGH_ONE  # LAMMPS's default would overflow in such a clump ...
    assert packed <= one and page >= 10 * one  # ... ours does not
    text = deck.render_deck(plan, standalone=True)
    assert f"neigh_modify    once yes one {one} page {page}" in text


def test_without_gravity_the_default_bound_is_kept():
    plan = make_plan(from_dict({"patch": {"size_m": [30.0, 30.0]}, "gravity": {"enabled": False}}))
    assert deck.neighbor_list_bounds(plan) == (deck.LAMMPS_NEIGH_ONE, 10 * deck.LAMMPS_NEIGH_ONE)
