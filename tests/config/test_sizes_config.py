"""[particles] size distribution: validation naming the field, derived moments and numbers against numerical
integrals, and identical-particle statepoints unchanged (ids, TOML, decks' pair_coeff)."""

from __future__ import annotations

import math

import pytest
from scipy.integrate import quad

from ringlmp import from_dict
from ringlmp.campaign.spec import statepoint_id
from ringlmp.config import Config, ConfigError
from ringlmp.physics.constants import G

SIZES = {"radius_min": 0.5, "radius_max": 2.0}


@pytest.mark.parametrize("particles, field", [
    ({"radius": 1.0, **SIZES}, "particles.radius"),
    ({"radius_min": 2.0, "radius_max": 1.0}, "particles.radius_min"),
    ({"radius_min": 1.0, "radius_max": 1.0}, "particles.radius_min"),
    ({**SIZES, "size_index": 7.0}, "particles.size_index"),
    ({**SIZES, "size_index": -1.0}, "particles.size_index"),
    ({"radius_min": 0.5}, "particles.radius_min"),
    ({"size_index": 3.0}, "particles.size_index"),
    ({"radius_min": 0.01, "radius_max": 2.0}, "particles.radius_max"),
])
def test_bad_size_fields_are_refused_naming_the_field(particles, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.")):
        from_dict({"particles": particles, "gravity": {"enabled": False}, "patch": {"size_m": [40.0, 40.0]}})


def test_a_distribution_refuses_the_granular_kernel_and_jkr():
    with pytest.raises(ConfigError, match="contact_kernel"):
        from_dict({"particles": SIZES, "gravity": {"enabled": False}, "patch": {"size_m": [40.0, 40.0]},
                   "run": {"contact_kernel": "granular"}})
    with pytest.raises(ConfigError, match="jkr"):
        from_dict({"particles": SIZES, "gravity": {"enabled": False}, "patch": {"size_m": [40.0, 40.0]},
                   "cohesion": {"model": "jkr", "strength": 1.0}})


def test_identical_particle_statepoints_are_unchanged():
    """Identical-particle statepoints keep the ids pinned at commit 33ff522, whose records have no size field in
    their TOML. Those records' contact law is the granular one (a record without contact.law reads as 'granular':
    config.RECORD_DEFAULTS; the pkdgrav law is other physics, with other ids)."""
    granular = {"contact": {"law": "granular"}}
    assert statepoint_id(from_dict(granular)) == "857f4dec75e2"
    assert statepoint_id(Config()) != "857f4dec75e2"
    # the built-in default patch at 33ff522 (50 m x 50 m, rho 1000), not today's default
    default_at_33ff522 = from_dict({**granular,
                             "patch": {"tau_dyn": 1.4, "size_m": [50.0, 50.0], "velocity_dispersion": 2.0, "seed": 1},
                             "gravity": {"enabled": True, "accuracy": 1e-3},
                             "run": {"orbits": 0.5, "output_interval": "0.01 orbits",
                                     "checkpoint_interval": "0.1 orbits"}})
    assert statepoint_id(default_at_33ff522) == "ace4a8d629ed"
    bridge = from_dict({**granular, "particles": {"radius": 2.5}, "gravity": {"enabled": False},
                        "patch": {"size_m": [60.0, 60.0]}, "cohesion": {"model": "bridge", "strength": 0.5}})
    assert statepoint_id(bridge) == "c2ce00f5b09b"
    assert Config().to_dict()["particles"] == {"radius": 1.0, "density": 1000.0}
    for name in ("radius_min", "radius_max", "size_index"):
        assert name not in Config().to_toml()


@pytest.mark.parametrize("q", [3.0, 1.0, 2.5, 0.0])
def test_moments_and_derived_numbers_match_numerical_integrals(q):
    config = from_dict({"particles": {**SIZES, "size_index": q}, "gravity": {"enabled": False},
                        "patch": {"size_m": [80.0, 80.0], "tau_dyn": 1.2}})
    norm = quad(lambda r: r**-q, 0.5, 2.0)[0]
    moment = {k: quad(lambda r: r ** (k - q), 0.5, 2.0)[0] / norm for k in (2, 3)}
    assert config.physics.particles.radius_moment(2) == pytest.approx(moment[2], rel=1e-10)
    assert config.physics.particles.radius_moment(3) == pytest.approx(moment[3], rel=1e-10)
    assert config.physics.n_particles == round(1.2 * 80.0**2 / (math.pi * moment[2]))
    sigma = 1.2 * 4.0 / 3.0 * 1000.0 * moment[3] / moment[2]  # N <m> / A with N = tau A / (pi <R^2>)
    assert config.physics.surface_density == pytest.approx(sigma, rel=1e-12)
    assert config.physics.toomre_wavelength == pytest.approx(4 * math.pi**2 * G * sigma / config.physics.omega_orbit**2, rel=1e-12)
    # k_n: Eq. 7 with the largest mass and x_max in R_max; the heaviest pair overlaps x_max R_max / sqrt(2) at v_max
    m_max = 4 / 3 * math.pi * 2.0**3 * 1000.0
    assert config.physics.k_n == pytest.approx(m_max * (0.01 / (0.01 * 2.0)) ** 2, rel=1e-12)
    m_min = 4 / 3 * math.pi * 0.5**3 * 1000.0
    assert config.physics.contact_duration == pytest.approx(math.pi * math.sqrt(m_min / 2 / config.physics.k_n), rel=1e-12)
    assert config.contact_timestep == pytest.approx(config.physics.contact_duration / 30, rel=1e-12)


def test_hill_radius_ratios():
    config = from_dict({"particles": SIZES, "gravity": {"enabled": False}, "patch": {"size_m": [80.0, 80.0]}})
    planet_mass = config.physics.planet.gm / G
    mass = lambda r: 4 / 3 * math.pi * r**3 * 1000.0  # noqa: E731
    hill = lambda ri, rj: ((mass(ri) + mass(rj)) / (3 * planet_mass)) ** (1 / 3) * 1e8 / (ri + rj)  # noqa: E731
    assert config.physics.hill_radius_ratios == pytest.approx((hill(0.5, 0.5), hill(2.0, 2.0)), rel=1e-12)
    assert config.physics.mixed_hill_radius_ratio == pytest.approx(hill(0.5, 2.0), rel=1e-12)


def test_a_distribution_round_trips_and_can_be_swept():
    config = from_dict({"particles": SIZES, "gravity": {"enabled": False}, "patch": {"size_m": [80.0, 80.0]}})
    assert config.to_dict()["particles"] == {"density": 1000.0, **SIZES, "size_index": 3.0}
    assert from_dict(config.to_dict()) == config
    from ringlmp.campaign.spec import from_mapping
    campaign = from_mapping({"base": {"particles": {"radius": 1.0}, "gravity": {"enabled": False},
                                      "patch": {"size_m": [80.0, 80.0]}},
                             "sweep": {"particles.radius_min": [0.5, 1.0], "particles.radius_max": [2.0]}})
    assert [sp.config.physics.particles.radius_min for sp in campaign.statepoints] == [0.5, 1.0]
    assert len({sp.id for sp in campaign.statepoints}) == 2
