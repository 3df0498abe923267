"""Cohesion: capture speed, binding energy and static pull-off, LAMMPS against the reference and against F_C.

The normal law and the bridge cohesion are the same in both contact laws, so these run for both (JKR: granular only).
"""

import math

import numpy as np
import pytest

import two_body_reference as reference
from lammps_two_body import Body, run_bodies
from granular_law import law_commands, law_config
from ringlmp.config import CONTACT_LAWS

STRENGTH = 2.0  # Pa: near the paper's transition, v_esc ~ Omega R


def make_config(restitution, model="bridge", strength=STRENGTH, law="granular"):
    return law_config({"contact": {"restitution_n": restitution, "restitution_t": restitution},
                       "cohesion": {"model": model, "strength": strength}, "gravity": {"enabled": False}}, law)


def reference_pair(config):
    c = config.physics.contact
    return reference.Pair.paper(config.physics.particle_mass, config.physics.particles.radius, config.physics.k_n, c.restitution_n,
                                c.restitution_t, c.mu_s, c.mu_r, c.mu_t, c.beta, strength=config.physics.cohesion.strength)


def stays_bound(commands, bodies, timestep, steps, reach=0.0, **kwargs):
    """True if the two unit spheres end closer than 2 + reach (JKR contacts hold beyond touching), m."""
    trajectory = run_bodies(commands, bodies, timestep, steps, record=False, **kwargs)
    return np.linalg.norm(trajectory.x[-1, 1] - trajectory.x[-1, 0]) < 2.0 + reach


def bisect(predicate, low, high, rel_tol=2e-3):
    """Largest value with predicate true, given predicate(low) and not predicate(high)."""
    assert predicate(low) and not predicate(high)
    while high - low > rel_tol * high:
        mid = 0.5 * (low + high)
        low, high = (mid, high) if predicate(mid) else (low, mid)
    return 0.5 * (low + high)


@pytest.mark.parametrize("law", CONTACT_LAWS)
@pytest.mark.parametrize("restitution, step_fraction", [(0.8, 1.0), (0.55, 0.5)])
def test_capture_speed_matches_reference(restitution, step_fraction, law):
    """Head-on impacts: the speed below which the pair stays bound, averaged over impact phase, within 2%.

    (e = 0.55 at the auto step is +1.9%, first order in the step; checked here at half the step.)
    """
    config = make_config(restitution, law=law)
    commands = law_commands(config)
    dt = config.contact_timestep * step_fraction
    v_reference = reference.capture_speed(reference_pair(config), 1e-6, 1e-2)

    def bound(speed, phase):
        gap = (2.0 + phase) * speed * dt
        bodies = [Body((-1 - gap / 2, 0, 0), (speed / 2, 0, 0)), Body((1 + gap / 2, 0, 0), (-speed / 2, 0, 0))]
        return stays_bound(commands, bodies, dt, int(200 / step_fraction))

    speeds = [bisect(lambda s: bound(s, phase), 0.85 * v_reference, 1.15 * v_reference) for phase in (0.1, 0.5, 0.9)]
    assert np.mean(speeds) == pytest.approx(v_reference, rel=0.02)


@pytest.mark.parametrize("law", CONTACT_LAWS)
def test_undamped_escape_speed_is_binding_energy(law):
    """Without damping a pair resting at the bottom of the well escapes iff m_eff u^2 / 2 > F_C^2 / (2 k_n)."""
    config = make_config(1.0, law=law)
    commands = law_commands(config)
    f_c = commands.parameters.cohesion_force
    m_eff = 0.5 * config.physics.particle_mass
    v_escape = f_c / math.sqrt(config.physics.k_n * m_eff)
    overlap_eq = f_c / config.physics.k_n
    dt = config.contact_timestep

    def bound(speed):
        half = 1.0 - overlap_eq / 2
        bodies = [Body((-half, 0, 0), (-speed / 2, 0, 0)), Body((half, 0, 0), (speed / 2, 0, 0))]
        return stays_bound(commands, bodies, dt, 300)

    assert bisect(bound, 0.9 * v_escape, 1.1 * v_escape) == pytest.approx(v_escape, rel=0.01)
    assert commands.parameters.binding_energy == pytest.approx(0.5 * m_eff * v_escape**2)
    # and the reference integrator agrees
    pair = reference_pair(config)
    assert reference.head_on(pair, -0.99 * v_escape, overlap0=overlap_eq).bound
    assert not reference.head_on(pair, -1.01 * v_escape, overlap0=overlap_eq).bound


def pull_apart(config, force):
    """Settle a touching pair, ramp an equal and opposite separating force to `force`, hold; True if still bound."""
    commands = law_commands(config)
    f_c = commands.parameters.cohesion_force
    half = 1.0 - 0.5 * f_c / config.physics.k_n
    ramp = 1500
    bodies = [Body((-half, 0, 0), force=(-force, 0.0, 0.0)), Body((half, 0, 0), force=(force, 0.0, 0.0))]
    settle = 800  # the JKR pair first falls into its own equilibrium overlap
    return stays_bound(commands, bodies, config.contact_timestep, settle + 2 * ramp, reach=1e-3, ramp_steps=ramp,
                       ramp_start=settle)


@pytest.mark.parametrize("law, model", [("granular", "bridge"), ("granular", "jkr"), ("pkdgrav", "bridge")])
def test_static_pull_off(law, model):
    """A separating force 2% below F_C keeps the pair together, 2% above it separates them (JKR: 3 pi gamma R_eff)."""
    margin = 0.02
    config = make_config(0.55, model=model, law=law)
    f_c = law_commands(make_config(0.55, law=law)).parameters.cohesion_force
    assert pull_apart(config, (1 - margin) * f_c)
    assert not pull_apart(config, (1 + margin) * f_c)


@pytest.mark.parametrize("law", CONTACT_LAWS)
def test_bridge_force_and_energy_for_unequal_radii(law):
    """F_C = c 4 (beta R_eff)^2 for any radii, attractive; pair energy -F_C x."""
    config = make_config(0.8, law=law)
    commands = law_commands(config)
    r_i, r_j, overlap = 1.0, 0.4, 0.003
    bodies = [Body((0.0, 0.0, 0.0), radius=r_i), Body((r_i + r_j - overlap, 0.0, 0.0), radius=r_j)]
    trajectory = run_bodies(commands, bodies, config.contact_timestep, 0, record=False)
    r_eff = r_i * r_j / (r_i + r_j)
    f_c = STRENGTH * 4 * (0.5 * r_eff) ** 2
    f_spring = config.physics.k_n * overlap  # repulsive Hookean part
    assert trajectory.energy[0] == pytest.approx(-f_c * overlap, rel=1e-9)
    assert trajectory.force[0, 0, 0] == pytest.approx(-(f_spring - f_c), rel=1e-9)
    assert trajectory.force[0, 1, 0] == pytest.approx(f_spring - f_c, rel=1e-9)
