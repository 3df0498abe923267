"""Unequal particles in pair ring/contact's per-pair ("reff") mode against the independent two-body reference:
restitution and contact time, oblique friction, rolling and twisting springs, dashpots and limits, and the
cohesive pull-off F_C = c 4 (beta R_eff)^2, each with the pair's own R_eff and m_eff."""

from __future__ import annotations

import math

import numpy as np
import pytest

import two_body_reference as reference
from lammps_two_body import Body, run_bodies
from granular_law import granular_config
from ringlmp.model.contacts.granular import fused_commands as fused_contact_commands

DENSITY = 1000.0


def sizes_config(model="none", strength=0.0, restitution=0.8):
    return granular_config({"particles": {"radius_min": 0.5, "radius_max": 2.0},
                      "contact": {"restitution_n": restitution, "restitution_t": restitution},
                      "cohesion": {"model": model, "strength": strength}, "gravity": {"enabled": False},
                      "patch": {"size_m": [40.0, 40.0]}})


def mass(radius):
    return 4.0 / 3.0 * math.pi * radius**3 * DENSITY


def pair_for(config, r_i, r_j):
    c = config.physics.contact
    strength = config.physics.cohesion.strength if config.physics.cohesion.model == "bridge" else 0.0
    return reference.paper_pair(mass(r_i), mass(r_j), r_i, r_j, config.physics.k_n, c.restitution_n, c.restitution_t,
                                c.mu_s, c.mu_r, c.mu_t, c.beta, strength)


def test_the_deck_line_is_per_pair_only_for_a_distribution():
    assert fused_contact_commands(sizes_config()).pair_coeffs[0].endswith(" reff")
    identical = granular_config({"gravity": {"enabled": False}})
    assert "reff" not in fused_contact_commands(identical).pair_coeffs[0]


@pytest.mark.parametrize("r_i, r_j", [(0.5, 2.0), (0.5, 0.5), (1.0, 2.0)])
def test_head_on_restitution_of_unequal_particles(r_i, r_j):
    """Head-on at 3 mm/s, 5 impact phases: restitution within 1 % and contact time within 3 % of the reference."""
    config = sizes_config(restitution=0.55)
    speed, dt = 0.003, config.contact_timestep
    exact = reference.head_on(pair_for(config, r_i, r_j), speed)
    steps = int(round(2.5 * exact.duration / dt))
    restitutions, durations = [], []
    for phase in np.linspace(0.02, 0.98, 5):
        gap = (2.0 + phase) * speed * dt
        bodies = [Body((-r_i - gap / 2, 0.0, 0.0), (speed / 2, 0.0, 0.0), radius=r_i),
                  Body((r_j + gap / 2, 0.0, 0.0), (-speed / 2, 0.0, 0.0), radius=r_j)]
        run = run_bodies(fused_contact_commands(config), bodies, dt, steps)
        v = run.v[-1]
        restitutions.append((v[1, 0] - v[0, 0]) / speed)
        durations.append(np.count_nonzero(run.overlap(0, 1, r_i + r_j) > 0) * dt)
    assert np.mean(restitutions) == pytest.approx(exact.restitution, rel=0.01)
    assert np.mean(durations) == pytest.approx(exact.duration, rel=0.03)


def test_oblique_frictional_collision_of_unequal_particles():
    """A spinning small particle hits a large one at 45 degrees: tangential velocities within 2 % of the impact
    speed (the small particle's is a residual after sticking, 1/10 of it, converging as dt^2) and spins within
    2 % of the reference."""
    config = sizes_config(restitution=0.8)
    r_i, r_j = 0.5, 2.0
    dt, speed, spin0 = config.contact_timestep, 0.005, 0.004
    normal = np.array([np.cos(np.radians(45.0)), np.sin(np.radians(45.0)), 0.0])
    gap = 1.4 * speed * normal[0] * dt
    x0 = np.array([-(r_i + gap / 2) * normal, (r_j + gap / 2) * normal])
    v0 = np.array([[speed / 2, 0, 0], [-speed / 2, 0, 0]])
    w0 = np.array([[0, 0, spin0], [0, 0, 0]])
    bodies = [Body(tuple(x0[0]), tuple(v0[0]), tuple(w0[0]), radius=r_i),
              Body(tuple(x0[1]), tuple(v0[1]), tuple(w0[1]), radius=r_j)]
    steps = 200
    run = run_bodies(fused_contact_commands(config), bodies, dt, steps, record=False)
    state, _ = reference.integrate(pair_for(config, r_i, r_j), reference.State(x0, v0, w0), steps * dt, dt / 50)
    tangent = np.array([-normal[1], normal[0], 0.0])
    for body in (0, 1):
        assert abs(run.v[-1, body] @ tangent - state.v[body] @ tangent) < 0.02 * speed
        assert abs(run.omega[-1, body, 2] - state.w[body, 2]) < 0.02 * abs(state.w[0, 2])
    assert abs(state.w[0, 2] - spin0) > 0.1 * spin0


@pytest.mark.parametrize("mode, spin", [("rolling", 2e-5), ("twisting", 2e-5), ("rolling", 0.04),
                                        ("twisting", 0.1)])
def test_relative_spin_of_a_pressed_unequal_pair(mode, spin):
    """A small and a large particle pressed together (10 N) and counter-spinning: the relative spin follows the
    reference within 2 % of its start, below the limit (the rolling or twisting spring-dashpot, k and eta scaled
    with R_eff^2 and m_eff, rings down) and above it (rolling of unequal spheres also slips at the contact, so
    friction joins in); twisting above the limit decays at the analytic M_max (1/I_i + 1/I_j), M_max from R_eff."""
    config = sizes_config()
    r_i, r_j = 0.5, 2.0
    press = 10.0
    axis = np.array([0.0, 0.0, 1.0]) if mode == "rolling" else np.array([1.0, 0.0, 0.0])
    overlap = press / config.physics.k_n
    x0 = np.array([[-r_i + overlap / 2, 0, 0], [r_j - overlap / 2, 0, 0]])
    w0 = np.array([spin / 2 * axis, -spin / 2 * axis])
    bodies = [Body(tuple(x0[0]), omega=tuple(w0[0]), radius=r_i, force=(press, 0, 0)),
              Body(tuple(x0[1]), omega=tuple(w0[1]), radius=r_j, force=(-press, 0, 0))]
    dt = config.contact_timestep
    b = config.physics.contact.beta * 2 * r_i * r_j / (r_i + r_j)
    limit = (0.25 * config.physics.contact.mu_r if mode == "rolling" else 0.65 * config.physics.contact.mu_t) * b * press
    rate = limit * (1 / (0.4 * mass(r_i) * r_i**2) + 1 / (0.4 * mass(r_j) * r_j**2))
    steps = 600 if spin < 1e-3 else int(0.8 * spin / rate / dt)
    run = run_bodies(fused_contact_commands(config), bodies, dt, steps)
    external = np.array([[press, 0, 0], [-press, 0, 0]])
    _, history = reference.integrate(pair_for(config, r_i, r_j), reference.State(x0, np.zeros((2, 3)), w0),
                                     steps * dt, dt, external=external, record_every=1)
    expected = np.array([(h[4][0] - h[4][1]) @ axis for h in history])
    relative_spin = (run.omega[:, 0] - run.omega[:, 1]) @ axis
    assert np.max(np.abs(relative_spin[1:] - expected)) < 0.02 * spin
    assert np.max(np.abs(expected - spin)) > 0.1 * spin  # the laws acted
    if mode == "twisting" and spin > 1e-3:
        window = slice(int(0.25 * steps), int(0.85 * steps))
        measured = -np.polyfit(run.t[window], relative_spin[window], 1)[0]
        assert measured == pytest.approx(rate, rel=0.02)


@pytest.mark.parametrize("r_i, r_j", [(0.5, 2.0), (2.0, 2.0)])
@pytest.mark.parametrize("margin, bound", [(-0.02, True), (0.02, False)])
def test_pull_off_of_unequal_particles(r_i, r_j, margin, bound):
    """A ramped separating force 2 % below the pair's F_C = c 4 (beta R_eff)^2 (the reference's cohesion) keeps
    the pair together, 2 % above it separates them."""
    config = sizes_config("bridge", 2.0, restitution=0.55)
    f_c = pair_for(config, r_i, r_j).cohesion
    force = (1 + margin) * f_c
    overlap = f_c / config.physics.k_n
    bodies = [Body((-r_i + overlap / 2, 0, 0), radius=r_i, force=(-force, 0.0, 0.0)),
              Body((r_j - overlap / 2, 0, 0), radius=r_j, force=(force, 0.0, 0.0))]
    pair = pair_for(config, r_i, r_j)
    period = int(math.pi * math.sqrt(pair.m_eff / config.physics.k_n) / config.contact_timestep)  # quasi-static: 50 contacts
    run = run_bodies(fused_contact_commands(config), bodies, config.contact_timestep, 80 * period, record=False,
                     ramp_steps=50 * period, ramp_start=20 * period)
    separation = np.linalg.norm(run.x[-1, 1] - run.x[-1, 0])
    assert (separation < r_i + r_j + 1e-3) == bound
