"""rRESPA with M inner steps reproduces Verlet contact trajectories once the history springs are divided by M."""

import numpy as np
import pytest

from lammps_two_body import Body, run_bodies
from granular_law import granular_config
from ringlmp.model.contacts.granular import granular_commands as contact_commands

INNER = 4


def oblique_bodies():
    angle = np.radians(40.0)
    normal = np.array([np.cos(angle), np.sin(angle), 0.0])
    speed = 0.004
    return [Body(tuple(-(1.0005) * normal), (speed / 2, 0, 0), (0.0, 0.0005, 0.002)),
            Body(tuple(1.0005 * normal), (-speed / 2, 0, 0), (0.001, 0.0, 0.0))]


def relative_difference(a, b):
    return np.max(np.abs(a - b)) / np.max(np.abs(b))


@pytest.mark.parametrize("model", ["none", "bridge"])
def test_respa_matches_verlet(model):
    cohesion = {"model": model, "strength": 0.5 if model == "bridge" else 0.0}
    config = granular_config({"contact": {"restitution_n": 0.55, "restitution_t": 0.55}, "cohesion": cohesion,
                        "gravity": {"enabled": False}})
    dt = config.contact_timestep / INNER  # the inner step of the respa run equals the Verlet step
    steps = 4 * 40 * INNER  # several contact times (the pair stays in contact, rolling and sliding)
    verlet = run_bodies(contact_commands(config, 1), oblique_bodies(), dt, steps, record=False)
    respa = run_bodies(contact_commands(config, INNER), oblique_bodies(), dt * INNER, steps // INNER, record=False,
                       respa_inner=INNER)
    for name in ("x", "v", "omega"):
        moved = getattr(verlet, name)[-1] - getattr(verlet, name)[0]
        assert relative_difference(getattr(respa, name)[-1] - getattr(respa, name)[0], moved) < 1e-8, name


def test_uncompensated_respa_differs():
    """Without dividing by M the tangential and rotational springs are M times too stiff: visibly different."""
    config = granular_config({"contact": {"restitution_n": 0.55, "restitution_t": 0.55}, "gravity": {"enabled": False}})
    dt = config.contact_timestep / INNER
    steps = 40 * INNER
    verlet = run_bodies(contact_commands(config, 1), oblique_bodies(), dt, steps, record=False)
    wrong = run_bodies(contact_commands(config, 1), oblique_bodies(), dt * INNER, steps // INNER, record=False,
                       respa_inner=INNER)
    assert relative_difference(wrong.omega[-1] - wrong.omega[0], verlet.omega[-1] - verlet.omega[0]) > 1e-3
