"""`[contact] softening` s: k_n / s^2, dt x s, cohesion c / s, so the cohesive escape speed F_C / sqrt(k_n m_eff) is kept.

Fast (no LAMMPS). docs/performance.md states the validated range of s; the stiffness study behind it is
docs/records/2026-12-14_stiffness_study.md.
"""

import math

import pytest

from ringlmp.model import contacts
from ringlmp.config import from_dict
from ringlmp.physics.cohesion import bridge_force

SOFTENINGS = (1.0, 2.0, 4.0, 8.0)


def _config(softening: float, strength: float = 1.0, law: str = "pkdgrav"):
    return from_dict({"patch": {"tau_dyn": 1.4, "size_m": [40.0, 40.0]},
                      "contact": {"softening": softening, "law": law},
                      "cohesion": {"model": "bridge", "strength": strength}})


def _deck_strength(config) -> float:
    """The cohesive strength c in the deck's pair_coeff line, Pa."""
    words = contacts.contact_commands(config).pair_coeffs[0].split()
    if config.physics.contact.law == "granular":
        return float(words[-2])  # "* * ring/contact kn e kt xt mu kr gr mur ktw gtw mutw c beta"
    return float(words[-1])  # "* * ring/contact kn kt en et mu_s mu_r mu_t beta c"


def _escape_speed(config) -> float:
    """v_esc = F_C / sqrt(k_n m_eff) of two equal particles, from the numbers the deck gets, m s^-1."""
    parameters = contacts.contact_parameters(config)
    m_eff = 0.5 * config.physics.particle_mass  # kg
    return parameters.cohesion_force / math.sqrt(parameters.k_n * m_eff)


@pytest.mark.parametrize("law", ["pkdgrav", "granular"])
@pytest.mark.parametrize("softening", SOFTENINGS)
def test_softening_scales_spring_timestep_and_cohesion(softening, law):
    stiff, soft = _config(1.0, law=law), _config(softening, law=law)
    assert soft.physics.k_n == pytest.approx(stiff.physics.k_n / softening**2, rel=1e-12)
    assert soft.contact_timestep == pytest.approx(stiff.contact_timestep * softening, rel=1e-12)
    assert soft.physics.contact_duration == pytest.approx(stiff.physics.contact_duration * softening, rel=1e-12)
    assert soft.physics.cohesion_strength == pytest.approx(1.0 / softening, rel=1e-12)
    # the contact model (and so the deck) sees the rescaled cohesion force
    assert contacts.contact_parameters(soft).cohesion_force == pytest.approx(
        bridge_force(1.0 / softening, soft.physics.contact.beta, 1.0, 1.0), rel=1e-12)
    assert _deck_strength(soft) == pytest.approx(1.0 / softening, rel=1e-12)


@pytest.mark.parametrize("law", ["pkdgrav", "granular"])
@pytest.mark.parametrize("softening", SOFTENINGS)
def test_softening_keeps_escape_speed_and_scales_overlap(softening, law):
    stiff, soft = _config(1.0, strength=2.0, law=law), _config(softening, strength=2.0, law=law)
    assert _escape_speed(soft) == pytest.approx(_escape_speed(stiff), rel=1e-12)
    # binding energy F_C^2 / (2 k_n) is kept; the peak overlap at a given impact speed grows by s
    assert contacts.contact_parameters(soft).binding_energy == pytest.approx(
        contacts.contact_parameters(stiff).binding_energy, rel=1e-12)
    m_eff = 0.5 * stiff.physics.particle_mass
    overlap = [stiff.physics.contact.v_max * math.sqrt(m_eff / c.physics.k_n) for c in (stiff, soft)]
    assert overlap[1] == pytest.approx(softening * overlap[0], rel=1e-12)
