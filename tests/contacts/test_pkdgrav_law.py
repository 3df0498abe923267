"""pair ring/contact's pkdgrav law (plugins/pkdgrav_batch.h) against the independent numpy transcription of
pkdgrav's DoDEM (pkdgrav_reference.py), two bodies over >= 1000 steps with phases of sticking, sliding, rolling at
its limit and twisting at its limit; with and without cohesion, equal and unequal radii, Verlet and rRESPA
(test_pkdgrav_batch.py: a crowd). pkdgrav statements each scenario exercises (smoothfcn.c, DoDEM):

* sticking / sliding: ``pe->vShear[i] += ut[i]*dDelta``, ``Ft[i] = kt*pe->vShear[i] + Ct*ut[i]``, ``if (F2 < T)``
  then ``vectorZero(pe->vShear); vectorScale(t,min(F,Ct*Ut),Ft)``;
* rolling at its limit: ``MrCrit = mu_r * beta_s * dReducedRadius * N``, ``vRft[i] = MrCrit * vtemp1[i];
  pe->vRoll[i] -= vRelRol[i] * dDelta``;
* twisting at its limit: ``MtCrit = mu_t * beta_s * dReducedRadius * mu_s * N``, ``pe->dTwist -= dRelTwi * dDelta``;
* the springs carried: ``vectorRotate(pe->vShear,vDum2,0.5*dDelta*vectorDot(vDum,vDum2))`` and
  ``vectorRotate2(pe->vShear,vDum,a,vectorDot(n,pe->vnOld))``;
* cohesion after the caps: ``dtemp_cohe = cohe_coeff * 4.0 * beta_s * beta_s * dReducedRadius * dReducedRadius``.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import pkdgrav_reference as reference
from lammps_two_body import Body, run_bodies
from ringlmp import Simulation, from_dict
from ringlmp.model.contacts import pkdgrav

DENSITY = 1000.0  # kg m^-3, the paper's particles of the tests (m = 4189 kg for R = 1 m)
STRENGTH = 7.0  # Pa, the paper's highest cohesion


def law_config(strength: float = 0.0, restitution: float = 0.8):
    cohesion = {"model": "bridge", "strength": strength} if strength else {"model": "none"}
    return from_dict({"contact": {"restitution_n": restitution, "restitution_t": restitution},
                      "cohesion": cohesion, "gravity": {"enabled": False}})


def reference_law(config) -> reference.DoDEMLaw:
    """pkdgrav's parameters of `config`, from the paper's inputs (k_t = 2/7 k_n), not from ringlmp's numbers."""
    contact = config.physics.contact
    return reference.DoDEMLaw(k_n=config.physics.k_n, k_t=2.0 / 7.0 * config.physics.k_n, eps_n=contact.restitution_n,
                              eps_t=contact.restitution_t, mu_s=contact.mu_s, mu_r=contact.mu_r, mu_t=contact.mu_t,
                              beta=contact.beta, cohesion=config.physics.cohesion_strength)


def mass(radius: float) -> float:
    return 4.0 / 3.0 * math.pi * radius**3 * DENSITY


# a pressed pair with a tangential slip and spins about the normal (x) and about z: it slides, sticks, rolls and
# twists at the limits in turn
PRESS = 20.0  # N, along the line of centres
START = {"x": [[-0.999, 0.0, 0.0], [0.999, 0.05, 0.0]], "v": [[0.0, 0.004, 0.001], [0.0, -0.004, 0.0]],
         "w": [[0.03, 0.0, 0.006], [0.0, 0.004, -0.008]]}


def scenario(radii=(1.0, 1.0)):
    """(x0, v0, w0, external force) of the pressed pair for radii (m)."""
    x0 = np.array(START["x"])
    x0[0, 0], x0[1, 0] = -(radii[0] - 0.001), radii[1] - 0.001
    force = np.array([[PRESS, 0.0, 0.0], [-PRESS, 0.0, 0.0]])
    return x0, np.array(START["v"]), np.array(START["w"]), force


def lammps_run(config, radii, steps, inner=1):
    x0, v0, w0, force = scenario(radii)
    bodies = [Body(tuple(x0[k]), tuple(v0[k]), tuple(w0[k]), radii[k], DENSITY, force=tuple(force[k]))
              for k in range(2)]
    commands = pkdgrav.contact_commands(config, inner)
    # the pressing forces on the contacts' (inner) level, so rRESPA integrates what Verlet does at the inner step
    inner_level = ("fix_modify push1 respa 1", "fix_modify push2 respa 1") if inner > 1 else ()
    return run_bodies(commands, bodies, config.contact_timestep * inner, steps // inner, respa_inner=inner,
                      record=inner == 1, extra=inner_level)


def reference_run(config, radii, steps, velocities="half_step"):
    x0, v0, w0, force = scenario(radii)
    return reference.integrate(reference_law(config), [mass(r) for r in radii], list(radii), x0, v0, w0,
                               config.contact_timestep, steps, external_force=force, velocities=velocities)


def relative(a, b) -> float:
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


STEPS = 1200


@pytest.mark.parametrize("strength", [0.0, STRENGTH])
@pytest.mark.parametrize("radii", [(1.0, 1.0), (1.0, 1.5)])
def test_trajectory_equals_the_dodem_transcription(strength, radii):
    """Positions, velocities and spins over 1200 steps agree with the transcription to round-off (measured
    ~4e-15 relative), through every phase of the law."""
    config = law_config(strength)
    expected = reference_run(config, radii, STEPS)
    in_contact = expected.overlap > 0
    phases = {"sticking": int(np.sum(in_contact & ~expected.sliding)), "sliding": int(np.sum(expected.sliding)),
              "rolling": int(np.sum(expected.rolling_at_limit)), "twisting": int(np.sum(expected.twisting_at_limit))}
    print(f"steps in each phase (radii {radii}, c = {strength} Pa): {phases}")
    assert np.sum(in_contact) >= 600 and min(phases.values()) >= 10, phases
    run = lammps_run(config, radii, STEPS)
    errors = {name: relative(getattr(run, name), getattr(expected, ref))
              for name, ref in (("x", "x"), ("v", "v"), ("omega", "w"))}
    print(f"max relative difference to the transcription: {errors}")
    assert max(errors.values()) < 1e-12, errors


def test_respa_inner_steps_equal_the_transcription():
    """rRESPA, 4 contact steps per LAMMPS step (``inner 4``): the same trajectory as the transcription at the contact
    step (the kernel advances its springs by update->dt / 4)."""
    config = law_config(STRENGTH)
    expected = reference_run(config, (1.0, 1.0), STEPS)
    run = lammps_run(config, (1.0, 1.0), STEPS, inner=4)
    errors = {name: relative(getattr(run, name)[-1], getattr(expected, ref)[-1])
              for name, ref in (("x", "x"), ("v", "v"), ("omega", "w"))}
    print(f"rRESPA M = 4 against the transcription after {STEPS} contact steps: {errors}")
    assert max(errors.values()) < 1e-10, errors


def test_the_law_sees_half_step_velocities_not_pkdgravs_predicted_ones():
    """LAMMPS hands a pair style the half-kicked velocities v(t + dt/2); pkdgrav's integrator feeds DoDEM
    predicted ones, v(t + dt/2) + dt/2 a(t). The kernel follows the first to round-off; the second differs by far
    more (measured on this pair: the spins after 1200 steps differ by 95 % of their largest value: the stick-slip
    history departs)."""
    config = law_config(STRENGTH)
    run = lammps_run(config, (1.0, 1.0), STEPS)
    half = reference_run(config, (1.0, 1.0), STEPS)
    predicted = reference_run(config, (1.0, 1.0), STEPS, velocities="predicted")
    assert relative(run.omega, half.w) < 1e-12
    difference = relative(predicted.w, half.w)
    print(f"predicted against half-step velocities, spins after {STEPS} steps: {difference:.2e} relative")
    assert difference > 1e-6


def test_head_on_restitution_follows_eps_n():
    """A head-on collision restitutes eps_n (pkdgrav's C_n = 2 |ln e| sqrt(k_n m / (pi^2 + ln^2 e))), as the
    transcription does step for step."""
    for restitution in (0.8, 0.55):
        config = law_config(restitution=restitution)
        dt = config.contact_timestep
        law = reference_law(config)
        expected = reference.head_on_restitution(law, mass(1.0), 1.0, 0.003, dt)
        assert expected == pytest.approx(restitution, rel=0.01)
        gap = 0.25 * 0.003 * dt
        bodies = [Body((-(1.0 + 0.5 * gap), 0.0, 0.0), (0.0015, 0.0, 0.0)),
                  Body((1.0 + 0.5 * gap, 0.0, 0.0), (-0.0015, 0.0, 0.0))]
        run = run_bodies(pkdgrav.contact_commands(config), bodies, dt, 60)
        apart = np.nonzero(run.overlap() <= 0.0)[0]
        k = apart[apart > 5][0]
        measured = (run.v[k, 1, 0] - run.v[k, 0, 0]) / 0.003
        assert measured == pytest.approx(expected, rel=1e-10)


# ---------------------------------------------------------------- ring-patch runs: the history follows the pair

def ring_config(law: str, parts=(), gravity: bool = False):
    """A small hot patch without cohesion, 1000 contact steps (with gravity: rRESPA M = 4, 250 gravity steps)."""
    sections = {"planet": {"orbit_radius": 1.0e7}, "contact": {"law": law, "pkdgrav_parts": list(parts)},
                "patch": {"size_m": [40.0, 40.0], "tau_dyn": 1.2, "seed": 5, "initial_thickness": 5.5,
                          "velocity_dispersion": 20.0},
                "gravity": {"enabled": gravity, "respa_inner": 4 if gravity else "auto"}}
    probe = from_dict(sections)
    return from_dict(dict(sections, run={"orbits": 1000 * probe.contact_timestep / probe.physics.orbital_period,
                                         "output_interval": 200, "checkpoint_interval": 100000}))


def patch_run(tmp_path, config, name: str, ranks: int = 1, sort_every: int = 100):
    """The frames of the run's standalone deck (LAMMPS sorts the atoms every `sort_every` steps; 0: never)."""
    from test_fused_contact import run_lmp

    directory = tmp_path / name
    deck = Simulation(config, directory, progress=False).render().read_text()
    sorting = "atom_modify     map array sort 100 0.0"
    assert sorting in deck
    return run_lmp(directory, deck.replace(sorting, f"atom_modify     map array sort {sort_every} 0.0"), ranks)


def final_difference(a, b) -> float:
    """max relative difference of the positions and spins of two runs' last frames."""
    columns = (("x", "y", "z"), ("omegax", "omegay", "omegaz"))
    return max(relative(np.column_stack([a[-1][c] for c in names]), np.column_stack([b[-1][c] for c in names]))
               for names in columns)


@pytest.mark.parametrize("law, parts, keeps", [("pkdgrav", (), True), ("granular", (), False),
                                                ("granular", ("history_transfer",), True)],
                         ids=["pkdgrav", "granular", "granular+history_transfer"])
def test_sorting_the_atoms_does_not_change_the_trajectory(tmp_path, law, parts, keeps):
    """Sorting the atoms (every 100 steps) hands contacts to the other atom of their pair. The pkdgrav law's
    history follows (tangential spring, normal and rolling angle negated, twist kept): the trajectory is that of a
    run that never sorts, to round-off. Pair granular's transfer negates the rolling and twisting springs too,
    which flips their torques: the granular law's trajectory departs (measured: 25 % in the spins within 200
    steps), unless it takes pkdgrav's transfer (contact.pkdgrav_parts = ["history_transfer"])."""
    config = ring_config(law, parts)
    sorted_run = patch_run(tmp_path, config, "sorted")
    unsorted_run = patch_run(tmp_path, config, "unsorted", sort_every=0)
    difference = final_difference(sorted_run, unsorted_run)
    print(f"{law} {list(parts)}: sorted against unsorted after 1000 steps: {difference:.2e}")
    assert (difference < 1e-9) == keeps, difference


@pytest.mark.mpi
@pytest.mark.parametrize("gravity", [False, True], ids=["verlet", "gravity-respa"])
def test_two_ranks_follow_one(tmp_path, gravity):
    """The pkdgrav law on 2 MPI ranks (newton off: pairs across the cut are computed on both sides, each with its
    own history; contacts move between ranks with their atoms) follows the 1-rank run to round-off."""
    config = ring_config("pkdgrav", gravity=gravity)
    one, two = patch_run(tmp_path, config, "one"), patch_run(tmp_path, config, "two", ranks=2)
    difference = final_difference(one, two)
    print(f"1 against 2 ranks after 1000 contact steps ({'gravity, rRESPA' if gravity else 'Verlet'}): "
          f"{difference:.2e}")
    assert difference < 1e-8, difference


def test_newton_on_follows_newton_off(tmp_path):
    """newton on (each pair once, the ghosts' forces, torques and history partners summed back) and off give the
    same forces and torques at setup and after 100 steps of a sheared, sliding packing (12 contacts each)."""
    from test_fused_contact import packing_lammps, per_atom, write_packing

    config = law_config()
    n = write_packing(tmp_path / "packing.data", cells=3)
    result = {}
    for newton in ("on", "off"):
        for steps in (0, 100):
            lmp = packing_lammps(pkdgrav.contact_commands(config), f"read_data {tmp_path / 'packing.data'}",
                                 config.contact_timestep, newton=newton)
            lmp.command(f"run {steps}")
            result[newton, steps] = per_atom(lmp, n)
            lmp.close()
    for steps in (0, 100):
        for quantity in ("f", "torque", "omega"):
            difference = relative(result["on", steps][quantity], result["off", steps][quantity])
            assert difference < 1e-10, (steps, quantity, difference)
