"""Head-on and oblique two-body collisions in LAMMPS against the independent reference integrator.

Head-on collisions feel the normal law only, the same in both contact laws, so they run for both; oblique ones run
for the granular law, whose tangential, rolling and twisting laws the reference has (test_pkdgrav_law.py checks the
pkdgrav law's against its own transcription of pkdgrav).
"""

import numpy as np
import pytest

import two_body_reference as reference
from lammps_two_body import Body, oblique_start, run_bodies
from granular_law import law_commands, law_config
from ringlmp.config import CONTACT_LAWS

SPEEDS = (0.001, 0.003, 0.01)  # relative impact speeds, m/s (v_max = 0.01 for k_n = "auto")
PHASES = np.linspace(0.02, 0.98, 9)  # where in a timestep contact begins


def make_config(restitution, law="granular"):
    return law_config({"contact": {"restitution_n": restitution, "restitution_t": restitution},
                       "gravity": {"enabled": False}}, law)


def reference_pair(config):
    c = config.physics.contact
    return reference.Pair.paper(config.physics.particle_mass, config.physics.particles.radius, config.physics.k_n, c.restitution_n,
                                c.restitution_t, c.mu_s, c.mu_r, c.mu_t, c.beta)


def head_on_lammps(config, speed, phase, timestep):
    gap = (2.0 + phase) * speed * timestep  # contact begins `phase` of a step after step 2
    bodies = [Body((-1.0 - gap / 2, 0.0, 0.0), (speed / 2, 0.0, 0.0)),
              Body((1.0 + gap / 2, 0.0, 0.0), (-speed / 2, 0.0, 0.0))]
    steps = int(round(45 * config.physics.contact_duration / 30 / timestep))
    trajectory = run_bodies(law_commands(config), bodies, timestep, steps)
    overlap = trajectory.overlap()
    restitution = (trajectory.v[-1, 1, 0] - trajectory.v[-1, 0, 0]) / speed
    return restitution, int((overlap > 0).sum()), overlap.max()


@pytest.mark.parametrize("law", CONTACT_LAWS)
@pytest.mark.parametrize("restitution", [0.8, 0.55])
@pytest.mark.parametrize("speed", SPEEDS)
def test_head_on_restitution_duration_and_overlap(restitution, speed, law):
    config = make_config(restitution, law)
    exact = reference.head_on(reference_pair(config), speed)
    assert exact.restitution == pytest.approx(restitution, rel=1e-6)
    results = np.array([head_on_lammps(config, speed, phase, config.contact_timestep) for phase in PHASES])
    # averaged over where contact starts within a step (what a ring's energy balance sees), e is within 1%
    mean_e = results[:, 0].mean()
    assert mean_e == pytest.approx(restitution, rel=0.01)
    assert mean_e == pytest.approx(exact.restitution, rel=0.01)
    # a single collision at 30 steps per contact scatters by a few per cent (first order in the step)
    assert np.all(np.abs(results[:, 0] / restitution - 1) < 0.045)
    # contact lasts about 30 steps
    assert np.all(np.abs(results[:, 1] - exact.duration / config.contact_timestep) <= 1.5)
    assert 29 <= exact.duration / config.contact_timestep <= 31
    # peak overlap: phase-averaged within 1.5% of the reference; single collisions within 3.5% (the damping force
    # switches on mid-step, an error first order in the step that grows with the damping)
    assert results[:, 2].mean() == pytest.approx(exact.peak_overlap, rel=0.015)
    assert np.all(np.abs(results[:, 2] / exact.peak_overlap - 1) < 0.035)


@pytest.mark.parametrize("law", CONTACT_LAWS)
@pytest.mark.parametrize("restitution", [0.8, 0.55])
def test_single_collisions_converge_with_the_step(restitution, law):
    """At a quarter of the auto step every single collision's restitution is within 1%."""
    config = make_config(restitution, law)
    results = [head_on_lammps(config, 0.003, phase, config.contact_timestep / 4)[0] for phase in PHASES[::2]]
    assert np.all(np.abs(np.array(results) / restitution - 1) < 0.01)


@pytest.mark.parametrize("restitution, angle_deg", [(0.8, 25.0), (0.8, 70.0), (0.55, 45.0)])
def test_oblique_frictional_collision(restitution, angle_deg):
    """Post-collision tangential velocity and spins within 2% of the reference (sticking and sliding cases)."""
    config = make_config(restitution)
    dt = config.contact_timestep
    angle = np.radians(angle_deg)
    x0, v0, w0 = oblique_start(angle_deg, dt)
    steps = 50
    trajectory = run_bodies(law_commands(config), [Body(tuple(x0[0]), tuple(v0[0]), tuple(w0[0])),
                                                   Body(tuple(x0[1]), tuple(v0[1]), tuple(w0[1]))],
                            dt, steps, record=False)
    state, _ = reference.integrate(reference_pair(config), reference.State(x0, v0, w0), steps * dt, dt / 100)
    tangent = np.array([-np.sin(angle), np.cos(angle), 0.0])
    for body in (0, 1):
        v_t_lammps = trajectory.v[-1, body] @ tangent
        v_t_reference = state.v[body] @ tangent
        assert v_t_lammps == pytest.approx(v_t_reference, rel=0.02)
        assert trajectory.omega[-1, body, 2] == pytest.approx(state.w[body, 2], rel=0.02)
    # and friction did act: the tangential velocity changed by more than the tolerance
    assert abs(state.v[0] @ tangent - v0[0] @ tangent) > 0.1 * abs(v0[0] @ tangent)
