"""contact.law and contact.pkdgrav_parts: the config's rules, the numbers each part changes, and the granular law
taking pkdgrav's parts against the pkdgrav law itself."""

from __future__ import annotations

import math

import numpy as np
import pytest

from lammps_two_body import Body, run_bodies
from ringlmp import from_dict
from ringlmp.model import contacts
from ringlmp.config import CONTACT_LAWS, PKDGRAV_PARTS, ConfigError
from ringlmp.model.contacts import granular
from ringlmp.model.statepoint import statepoint_id

BASE = {"gravity": {"enabled": False}, "cohesion": {"model": "bridge", "strength": 7.0}}


def config_with(law: str, parts=(), **run):
    return from_dict({**BASE, "contact": {"law": law, "pkdgrav_parts": list(parts)}, "run": run})


# ---------------------------------------------------------------- the config

def test_every_law_of_the_config_has_its_module():
    assert set(contacts.LAWS) == set(CONTACT_LAWS)
    for name, module in contacts.LAWS.items():
        commands = module.contact_commands(config_with(name))
        assert commands.styles and commands.pair_coeffs and commands.parameters.k_n > 0

@pytest.mark.parametrize("contact, run, words", [
    ({"law": "dodem"}, {}, ["contact.law", "'pkdgrav'", "'granular'"]),
    ({"law": "granular", "pkdgrav_parts": ["slidng"]}, {}, ["contact.pkdgrav_parts", "'sliding'"]),
    ({"law": "granular", "pkdgrav_parts": "sliding"}, {}, ["contact.pkdgrav_parts", "list"]),
    ({"law": "pkdgrav", "pkdgrav_parts": ["sliding"]}, {}, ["contact.pkdgrav_parts", "law 'granular' only"]),
    ({"law": "pkdgrav"}, {"contact_kernel": "granular"}, ["run.contact_kernel", "contact.law = 'pkdgrav'"]),
    ({"law": "granular", "pkdgrav_parts": ["limit_springs"]}, {"contact_kernel": "granular"},
     ["contact.pkdgrav_parts", "'limit_springs'"]),
])
def test_bad_laws_and_parts_name_the_field_and_the_allowed_values(contact, run, words):
    with pytest.raises(ConfigError) as error:
        from_dict({**BASE, "contact": contact, "run": run})
    message = str(error.value)
    assert "\n" not in message and all(word in message for word in words), message


def test_jkr_needs_the_granular_law():
    with pytest.raises(ConfigError, match="contact.law = 'pkdgrav'"):
        from_dict({"gravity": {"enabled": False}, "cohesion": {"model": "jkr", "strength": 1.0}})
    assert contacts.contact_commands(from_dict({"gravity": {"enabled": False}, "contact": {"law": "granular"},
                                                "cohesion": {"model": "jkr", "strength": 1.0}})).styles == ("granular",)


def test_parts_are_canonical_and_hash_only_when_given():
    """Parts in any order and repeated are the same physics; the granular law without parts keeps the id it had
    before the fields existed (RECORD_DEFAULTS), the pkdgrav law and each part give new ones."""
    assert config_with("granular", ["sliding", "rolling_limit", "sliding"]).physics.contact.pkdgrav_parts == \
        ("sliding", "rolling_limit")
    ids = {statepoint_id(config_with("granular", [part])) for part in PKDGRAV_PARTS}
    ids |= {statepoint_id(config_with("granular")), statepoint_id(config_with("pkdgrav"))}
    assert len(ids) == len(PKDGRAV_PARTS) + 2
    assert statepoint_id(config_with("granular", ["twisting_limit", "sliding"])) == \
        statepoint_id(config_with("granular", ["sliding", "twisting_limit"]))


def test_the_numbers_each_part_changes():
    """tangential_damping: the dashpot from the reduced mass, sqrt(7/2) x; rolling_limit: mu_R beta R_eff, 2 x;
    twisting_limit: mu_T beta R_eff mu_s, 1/1.3 x at mu_s = 1. Nothing else moves."""
    plain = granular.contact_parameters(config_with("granular"))
    ratios = {"tangential_damping": ("eta_t", math.sqrt(3.5)), "rolling_limit": ("mu_roll", 2.0),
              "twisting_limit": ("mu_twist", 1.0 / 1.3)}
    for part, (name, ratio) in ratios.items():
        changed = granular.contact_parameters(config_with("granular", [part]))
        assert getattr(changed, name) == pytest.approx(ratio * getattr(plain, name), rel=1e-12), part
        moved = {key for key, value in vars(changed).items() if value != vars(plain)[key]}
        expected = {name, "tangential_damping_ratio", "gamma_twist"} if part == "tangential_damping" else {name}
        assert moved == expected, (part, moved)


def test_rule_parts_are_kernel_keywords():
    style = contacts.contact_commands(config_with("granular", ["history_transfer", "sliding", "limit_springs"]))
    assert style.pair_style == "ring/contact sliding reset limits hold transfer symmetric"
    assert contacts.contact_commands(config_with("pkdgrav")).pair_style == "ring/contact pkdgrav"
    assert contacts.contact_commands(config_with("pkdgrav"), 4).pair_style == "ring/contact pkdgrav inner 4"


# ---------------------------------------------------------------- the granular law with pkdgrav's parts

def planar_pair_run(config, steps=1200):
    """A pressed pair sliding, sticking and rolling, everything in the xy plane (spins about z)."""
    bodies = [Body((-0.999, 0.0, 0.0), (0.0, 0.004, 0.0), (0.0, 0.0, 0.006), force=(20.0, 0.0, 0.0)),
              Body((0.999, 0.05, 0.0), (0.0, -0.004, 0.0), (0.0, 0.0, -0.006), force=(-20.0, 0.0, 0.0))]
    return run_bodies(contacts.contact_commands(config), bodies, config.contact_timestep, steps)


def relative(a, b) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


def test_the_granular_law_with_every_part_comes_close_to_pkdgravs():
    """A pressed pair of equal spheres moving in a plane and spinning about its normal (so no spin about the line
    of centres, where the two laws carry their springs differently): with all parts the granular law follows
    pkdgrav's within 0.5 % in the spins over 1200 steps, against 12 % without parts; dropping any one part this pair
    exercises moves it at least 5x further away (history_transfer too: the pair turns as it rolls, and LAMMPS hands
    it from one atom to the other). What is left is pair granular's contact-point velocity, which takes the radius
    R where pkdgrav takes the lever R - delta/2 (measured: 0.19 %)."""
    pkdgrav_run = planar_pair_run(config_with("pkdgrav"))
    closest = relative(planar_pair_run(config_with("granular", PKDGRAV_PARTS)).omega, pkdgrav_run.omega)
    plain = relative(planar_pair_run(config_with("granular")).omega, pkdgrav_run.omega)
    without = {part: relative(planar_pair_run(config_with("granular", [p for p in PKDGRAV_PARTS if p != part])).omega,
                              pkdgrav_run.omega)
               for part in PKDGRAV_PARTS if part != "twisting_limit"}  # no twist in the plane
    print(f"against the pkdgrav law: all parts {closest:.2e}, none {plain:.2e}, all but one {without}")
    assert closest < 5e-3 and plain > 10 * closest
    assert all(difference > 5 * closest for difference in without.values()), without
