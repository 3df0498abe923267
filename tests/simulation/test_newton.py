"""The decks run with `newton off` (no reverse communication of ghost forces on every contact step). LAMMPS's
newton-on path computes each pair once and sums the ghosts' forces back instead, so it is an independent answer for
the same physics."""

from __future__ import annotations

import re

import numpy as np
import pytest

from ringlmp import from_dict

from test_reneighbor import assert_same_trajectory, rendered, run_deck


def with_newton_on(deck_text: str) -> str:
    assert re.search(r"^newton\s+off$", deck_text, flags=re.M)
    return re.sub(r"^newton\s+off$", "newton on", deck_text, flags=re.M)


@pytest.mark.mpi
def test_newton_off_gives_the_newton_on_trajectory_on_one_and_two_ranks(tmp_path):
    """A hot, colliding, self-gravitating patch under rRESPA, 0.03 orbit: newton off on 1 and 2 ranks against
    newton on on 1 rank. Only the order of the force sums differs, so the trajectories agree to round-off amplified
    by the collisions (measured 3e-12 m on 1 rank; bound 1e-5 m); a pair counted twice or missed would be off by
    ~ v dt ~ 3e-4 m at once. Cohesion is left out: its constant force switches on at contact, so round-off alone
    (even a different atom sort order with newton on) moves a switch by a step and the runs part by ~1e-3 m;
    tests/contacts/test_bridge_parallel.py compares its forces under newton on and off instead."""
    config = from_dict({"patch": {"size_m": [40.0, 40.0], "tau_dyn": 0.9, "seed": 5, "initial_thickness": 6.0,
                                  "velocity_dispersion": 4.0},
                        "run": {"orbits": 0.03, "output_interval": "0.01 orbits",
                                "checkpoint_interval": "1.0 orbits"}})
    assert config.physics.gravity.enabled
    runs = {}
    for name, newton_on, ranks in (("on", True, 1), ("off", False, 1), ("off2", False, 2)):
        deck, timestep = rendered(config, tmp_path / name)
        assert "run_style       respa" in deck
        runs[name], _ = run_deck(tmp_path / name, with_newton_on(deck) if newton_on else deck, timestep,
                                 config.physics.omega_orbit, ranks=ranks)
    reference = runs["on"]
    assert np.abs(reference["velocity"][-1] - reference["velocity"][0]).max() > 1e-4    # collisions happened
    assert_same_trajectory(reference, runs["off"])
    assert_same_trajectory(reference, runs["off2"])
