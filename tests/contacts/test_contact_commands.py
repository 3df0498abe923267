"""ringlmp.model.contacts: parameters and LAMMPS command strings derived from a Config, and input validation."""

import math

import pytest

from granular_law import granular_config
from ringlmp.config import ConfigError
from ringlmp.model.contacts.granular import contact_parameters, jkr_parameters
from ringlmp.model.contacts.granular import granular_commands as contact_commands


def test_defaults_reproduce_papers_spring_and_timestep():
    config = granular_config({})
    assert config.physics.k_n == pytest.approx(4.2e3, rel=0.01)  # paper Sect. 2.3: 4.2e3 kg s^-2
    assert config.contact_timestep == pytest.approx(0.074, rel=0.01)  # 0.074 s, 30 steps per contact


def test_granular_line_for_defaults():
    commands = contact_commands(granular_config({}))
    assert commands.pair_style == "granular"
    (line,) = commands.pair_coeffs
    words = line.split()
    assert words[:4] == ["*", "*", "granular", "hooke"]
    assert float(words[4]) == pytest.approx(granular_config({}).physics.k_n)
    assert float(words[5]) == 0.8 and words[6:8] == ["damping", "coeff_restitution"]
    tangential = words[words.index("tangential") + 1:]
    assert tangential[0] == "linear_history"
    assert float(tangential[1]) == pytest.approx(2.0 / 7.0 * granular_config({}).physics.k_n)
    assert float(tangential[2]) == pytest.approx(2.0 / 7.0)  # eta_t / eta_n for e_t = e_n
    assert float(tangential[3]) == 1.0
    assert "rolling sds" in line and "twisting sds" in line
    assert commands.requirements == ("comm_modify vel yes",)


def test_rotational_resistance_follows_zhang_2017():
    config = granular_config({})
    p = contact_parameters(config)
    b = 0.5 * 2 * 0.5  # contact disc radius beta * (common radius 2 R_eff), m
    # torque laws: K_R = k_n (beta r)^2 / 4 on the relative rotation; LAMMPS's spring acts on R_eff * rotation
    assert p.k_roll * 0.5**2 == pytest.approx(0.25 * config.physics.k_n * b**2)
    assert p.mu_roll * 0.5 == pytest.approx(0.25 * 1.05 * b)
    assert p.k_twist == pytest.approx(0.5 * p.k_t * b**2)
    assert p.mu_twist == pytest.approx(0.65 * 1.3 * b)


def test_respa_divides_history_springs_only():
    config = granular_config({})
    verlet, respa = contact_parameters(config, 1), contact_parameters(config, 4)
    assert respa.k_t == pytest.approx(verlet.k_t / 4)
    assert respa.k_roll == pytest.approx(verlet.k_roll / 4)
    assert respa.k_twist == pytest.approx(verlet.k_twist / 4)
    assert (respa.k_n, respa.eta_n, respa.gamma_roll, respa.gamma_twist, respa.tangential_damping_ratio) == (
        verlet.k_n, verlet.eta_n, verlet.gamma_roll, verlet.gamma_twist, verlet.tangential_damping_ratio)
    with pytest.raises(ConfigError, match="respa_inner"):
        contact_parameters(config, 0)


def test_bridge_adds_plugin_substyle():
    config = granular_config({"cohesion": {"model": "bridge", "strength": 2.0}})
    commands = contact_commands(config)
    assert commands.pair_style == "granular cohesion/bridge"
    assert commands.pair_coeffs[1].split() == ["*", "*", "cohesion/bridge", "2", "0.5"]
    assert commands.respa_levels == (1, 1)
    assert commands.parameters.cohesion_force == pytest.approx(2.0 * 4 * 0.25**2)


def test_jkr_pulloff_matches_bridge_force():
    config = granular_config({"cohesion": {"model": "jkr", "strength": 2.0}})
    youngs, poisson, gamma, damp = jkr_parameters(config)
    f_c = 2.0 * 4 * 0.25**2
    assert 3 * math.pi * gamma * 0.5 == pytest.approx(f_c)  # LAMMPS JKR pull-off 3 pi gamma R_eff
    commands = contact_commands(config)
    assert commands.pair_style == "granular"
    assert "jkr" in commands.pair_coeffs[0] and "damping viscoelastic" in commands.pair_coeffs[0]


@pytest.mark.parametrize("section, field, value", [
    ("contact", "mu_s", -0.1), ("contact", "mu_r", -1.0), ("contact", "mu_t", -0.01),
    ("contact", "restitution_n", 0.0), ("contact", "restitution_n", 1.2),
    ("contact", "restitution_t", -0.5), ("contact", "restitution_t", 1.01),
    ("contact", "beta", 0.0), ("contact", "beta", 1.5),
    ("cohesion", "strength", -1.0),
])
def test_bad_contact_values_name_their_field(section, field, value):
    data = {section: {field: value}}
    if section == "cohesion":
        data["cohesion"]["model"] = "bridge"
    with pytest.raises(ConfigError, match=f"{section}.{field}"):
        granular_config(data)


def test_unknown_cohesion_model_is_rejected():
    with pytest.raises(ConfigError, match="cohesion.model"):
        granular_config({"cohesion": {"model": "glue", "strength": 1.0}})
