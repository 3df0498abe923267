"""Config validation: derived quantities against hand formulas; bad values rejected with their field named."""

from __future__ import annotations

import math
import tomllib

import pytest

from ringlmp.config import ConfigError, from_dict, load
from ringlmp.model.plan import schedule

G = 6.67430e-11


def test_derived_quantities_follow_the_paper():
    config = from_dict({})
    omega = math.sqrt(3.793e16 / 1.0e8**3)
    assert config.physics.omega_orbit == pytest.approx(omega, rel=1e-15)
    mass = 4.0 / 3.0 * math.pi * 1000.0
    sigma = 1.4 * 4.0 / 3.0 * 1000.0
    assert config.physics.surface_density == pytest.approx(sigma)
    assert config.physics.toomre_wavelength == pytest.approx(4 * math.pi**2 * G * sigma / omega**2)
    assert config.physics.k_n == pytest.approx(4.2e3, rel=0.01)  # paper Sect. 2.3
    assert config.contact_timestep == pytest.approx(0.074, rel=0.002)
    assert config.contact_timestep == pytest.approx(math.pi * math.sqrt(0.5 * mass / config.physics.k_n) / 30.0)
    lx, ly = config.physics.patch_size
    assert lx == pytest.approx(4 * config.physics.toomre_wavelength)
    assert config.physics.n_particles == round(1.4 * lx * ly / math.pi)


def test_toml_round_trip_is_exact(tmp_path):
    config = from_dict({"patch": {"size_m": [60.0, 80.0], "tau_dyn": 0.8}, "cohesion": {"model": "bridge",
                        "strength": 2.5}, "run": {"output_interval": 500, "checkpoint_interval": "0.5 orbits"}})
    path = tmp_path / "c.toml"
    path.write_text(config.to_toml())
    assert load(path) == config
    plan = schedule(config, respa_inner=1)
    assert plan.output_every == 500
    assert plan.checkpoint_every % plan.output_every == 0
    assert abs(plan.checkpoint_every - 0.5 * config.contact_steps_per_orbit) <= plan.output_every / 2


def test_respa_schedule_counts_outer_steps():
    config = from_dict({"run": {"orbits": 2.0, "output_interval": "0.1 orbits"}})
    plan = schedule(config, respa_inner=8)
    assert plan.lammps_dt == pytest.approx(8 * config.contact_timestep)
    assert plan.output_every == round(0.1 * config.physics.orbital_period / plan.lammps_dt)
    # 2 orbits are 20 output intervals: the run ends on the 20th, within 10 steps of 2 orbits' nearest step
    assert plan.n_lammps_steps == 20 * plan.output_every
    assert abs(plan.n_lammps_steps - 2.0 * config.physics.orbital_period / plan.lammps_dt) <= 10


BAD_CONFIGS = [
    ({"planet": {"gm": -1.0}}, "planet.gm"),
    ({"planet": {"orbit_radius": "far"}}, "planet.orbit_radius"),
    ({"particles": {"radius": 0.0}}, "particles.radius"),
    ({"particles": {"density": float("nan")}}, "particles.density"),
    ({"patch": {"tau_dyn": -0.5}}, "patch.tau_dyn"),
    ({"patch": {"tau_dyn": 50.0}}, "patch.tau_dyn"),
    ({"patch": {"tau_dyn": 5.0, "size_m": [50, 50]}}, "patch.initial_thickness"),
    ({"patch": {"size_lambda": [4.0]}}, "patch.size_lambda"),
    ({"patch": {"size_m": [3.0, 50.0]}}, "patch size"),
    ({"patch": {"seed": 1.5}}, "patch.seed"),
    ({"contact": {"restitution_n": 1.2}}, "contact.restitution_n"),
    ({"contact": {"restitution_t": 0.0}}, "contact.restitution_t"),
    ({"contact": {"mu_s": -0.1}}, "contact.mu_s"),
    ({"contact": {"mu_r": -1.0}}, "contact.mu_r"),
    ({"contact": {"mu_t": -1.0}}, "contact.mu_t"),
    ({"contact": {"beta": 1.5}}, "contact.beta"),
    ({"contact": {"beta": 0.0}}, "contact.beta"),
    ({"contact": {"k_n": "stiff"}}, "contact.k_n"),
    ({"cohesion": {"model": "glue"}}, "cohesion.model"),
    ({"cohesion": {"model": "bridge", "strength": -1.0}}, "cohesion.strength"),
    ({"cohesion": {"model": "none", "strength": 2.0}}, "cohesion.strength"),
    ({"gravity": {"enabled": "yes"}}, "gravity.enabled"),
    ({"gravity": {"accuracy": 0.5}}, "gravity.accuracy"),
    ({"run": {"orbits": 0}}, "run.orbits"),
    ({"run": {"timestep": -0.1}}, "run.timestep"),
    ({"run": {"output_interval": 0.05}}, "run.output_interval"),
    ({"run": {"output_interval": "often"}}, "run.output_interval"),
    ({"run": {"ranks": 0}}, "run.ranks"),
    ({"run": {"neighbor_skin": 0.0}}, "run.neighbor_skin = 0: allowed range"),
    ({"run": {"neighbor_skin": "wide"}}, "run.neighbor_skin"),
    ({"run": {"speed": 3}}, "run.speed"),
    ({"wakes": {}}, "wakes"),
]


@pytest.mark.parametrize("data, field", BAD_CONFIGS, ids=[field for _, field in BAD_CONFIGS])
def test_bad_values_are_rejected_naming_the_field(data, field):
    with pytest.raises(ConfigError, match=field.replace(".", r"\.").replace("[", r"\[")):
        from_dict(data)


INJECTIONS = ["start.h5\nshell rm -rf /", "$(rm -rf ~).h5", "a.h5 & shell touch pwned", "x.h5; shell ls",
              "${HOME}/x.h5", "'quoted'.h5", 'x.h5" shell', "x.h5\rshell ls"]


@pytest.mark.parametrize("path", INJECTIONS)
def test_strings_that_could_inject_lammps_commands_are_rejected(path):
    with pytest.raises(ConfigError, match="patch.initial_state"):
        from_dict({"patch": {"initial_state": path}})


def test_only_numbers_and_checked_names_reach_the_deck(tmp_path):
    # every string field of a config is a choice from a table, "auto", an interval or a checked path
    text = '[cohesion]\nmodel = "bridge\\nshell touch pwned"\nstrength = 1.0\n'
    path = tmp_path / "bad.toml"
    path.write_text(text)
    assert tomllib.loads(text)["cohesion"]["model"].count("\n") == 1
    with pytest.raises(ConfigError, match="cohesion.model"):
        load(path)


def test_unreadable_and_invalid_toml_are_reported(tmp_path):
    with pytest.raises(ConfigError, match="cannot read"):
        load(tmp_path / "missing.toml")
    broken = tmp_path / "broken.toml"
    broken.write_text("[patch\ntau_dyn = 1")
    with pytest.raises(ConfigError, match="not valid TOML"):
        load(broken)


def test_config_is_frozen():
    config = from_dict({})
    with pytest.raises(AttributeError):
        config.physics.patch.tau_dyn = 2.0  # type: ignore[misc]


def test_softening_keeps_the_cohesive_escape_speed_and_scales_the_timestep():
    from ringlmp.model.contacts import contact_parameters
    stiff = from_dict({"cohesion": {"model": "bridge", "strength": 2.0}})
    soft = stiff.replace(contact={"softening": 4.0})
    m_eff = 0.5 * stiff.physics.particle_mass
    p_stiff, p_soft = contact_parameters(stiff), contact_parameters(soft)
    assert soft.physics.k_n == pytest.approx(stiff.physics.k_n / 16.0)
    assert soft.contact_timestep == pytest.approx(4.0 * stiff.contact_timestep)
    # binding energy F_C^2 / (2 k_n) per reduced mass -> escape speed F_C / sqrt(k_n m_eff)
    v_esc = [p.cohesion_force / math.sqrt(p.k_n * m_eff) for p in (p_stiff, p_soft)]
    assert v_esc[1] == pytest.approx(v_esc[0], rel=1e-12)
    assert p_stiff.cohesion_force == pytest.approx(2.0 * 4.0 * (0.5 * 0.5) ** 2)


def test_size_m_given_over_a_list_size_lambda_still_builds_a_plan():
    """replace(patch={"size_m": ...}) on a config with size_lambda (a list after to_dict) hashed a list before."""
    from ringlmp.model.plan import make_plan
    config = from_dict({"patch": {"size_lambda": [1.5, 1.5]}}).replace(patch={"size_m": [30.0, 30.0]})
    assert config.physics.patch_size == (30.0, 30.0) and make_plan(config) is not None


def test_a_spring_too_soft_for_shear_driven_impacts_is_refused_even_in_a_cold_layer():
    # neighbours in the Keplerian shear meet at ~1.5 Omega 2R = 0.6 mm/s: k_n = 1e-3 would let them overlap by
    # ~0.8 m, however small v_max and the initial dispersion are set
    cold = {"patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.5, "velocity_dispersion": 0.0},
            "gravity": {"enabled": False}, "contact": {"k_n": 1e-3, "v_max": 1e-7}}
    with pytest.raises(ConfigError, match="contact.k_n"):
        from_dict(cold)
    stiff_enough = {**cold, "contact": {"k_n": 1e3, "v_max": 1e-7}}  # overlap 0.6 mm/s * sqrt(2094 kg / 1e3) = 0.9 mm
    assert from_dict(stiff_enough).physics.k_n == 1e3
