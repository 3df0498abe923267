"""Rolling and twisting resistance: a pressed, counter-spinning pair loses its relative spin at the limiting rate."""

import numpy as np
import pytest

import two_body_reference as reference
from lammps_two_body import Body, run_bodies
from granular_law import granular_config
from ringlmp.model.contacts.granular import granular_commands as contact_commands

PRESS = 10.0  # N, external force pressing the pair together


@pytest.mark.parametrize("mode", ["rolling", "twisting"])
def test_relative_spin_decays_at_the_limiting_torque(mode):
    config = granular_config({"gravity": {"enabled": False}})
    c = config.physics.contact
    mass = config.physics.particle_mass
    inertia = 0.4 * mass * config.physics.particles.radius**2
    beta_r = c.beta * 2 * 0.5  # contact disc radius beta * (common radius 2 R_eff), m
    if mode == "rolling":
        limit = 0.25 * c.mu_r * beta_r * PRESS  # Zhang et al. (2017) M_R,max, N m
        axis = np.array([0.0, 0.0, 1.0])  # perpendicular to the line of centres: rolling without slip
        spin = 0.04
    else:
        limit = 0.65 * c.mu_t * beta_r * PRESS  # M_T,max
        axis = np.array([1.0, 0.0, 0.0])  # along the line of centres: twisting
        spin = 0.1
    expected_rate = 2.0 * limit / inertia  # d(relative spin)/dt while sliding, rad s^-2
    overlap = PRESS / config.physics.k_n
    half = 1.0 - overlap / 2
    bodies = [Body((-half, 0, 0), omega=tuple(spin / 2 * axis), force=(PRESS, 0, 0)),
              Body((half, 0, 0), omega=tuple(-spin / 2 * axis), force=(-PRESS, 0, 0))]
    dt = config.contact_timestep
    stop_steps = int(spin / expected_rate / dt)
    trajectory = run_bodies(contact_commands(config), bodies, dt, int(0.8 * stop_steps))
    relative = (trajectory.omega[:, 0] - trajectory.omega[:, 1]) @ axis
    window = slice(int(0.2 * stop_steps), int(0.7 * stop_steps))
    rate = -np.polyfit(trajectory.t[window], relative[window], 1)[0]
    assert rate == pytest.approx(expected_rate, rel=0.02)

    pair = reference.Pair.paper(mass, 1.0, config.physics.k_n, c.restitution_n, c.restitution_t, c.mu_s, c.mu_r, c.mu_t,
                                c.beta)
    start = reference.State(np.array([b.x for b in bodies], float), np.zeros((2, 3)),
                            np.array([b.omega for b in bodies], float))
    external = np.array([[PRESS, 0, 0], [-PRESS, 0, 0]])
    t_check = 0.5 * stop_steps * dt
    state, _ = reference.integrate(pair, start, t_check, dt / 10, external=external)
    lammps_at_check = relative[int(round(t_check / dt))]
    assert lammps_at_check == pytest.approx((state.w[0] - state.w[1]) @ axis, rel=0.02)
