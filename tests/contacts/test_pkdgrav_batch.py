"""pair ring/contact's pkdgrav law in a crowd: the kernel gathers the contacts of its neighbour list into batches
(plugins/pkdgrav_batch.h), computes them without branches and scatters the forces back. Two bodies never fill a
batch; this cluster does: 144 spheres of two sizes and two types with different coefficients (so batches end where
the pair's coefficients change), pressed into one another, spinning fast enough that some springs turn by more than
the series' angle, with cohesion on some type pairs; against the N-body numpy transcription of DoDEM
(pkdgrav_reference.integrate_many), which shares no code with the plugin.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

import pkdgrav_reference as reference
from lammps_two_body import _num, new_lammps

DENSITY = 1000.0  # kg m^-3
DT = 0.0740480489693061  # s, the paper's contact step (k_n = 4189 N/m, m = 4189 kg)
K_N = 4188.790204786391  # N/m
STEPS = 300

# type pair -> the law: cohesion 7 Pa between type 1 particles, 3 Pa across, none between type 2 particles;
# friction coefficients differ so a wrong pair's numbers would show
LAWS = {(1, 1): reference.DoDEMLaw(K_N, 2 / 7 * K_N, 0.8, 0.8, 1.0, 1.05, 1.3, 0.5, 7.0),
        (1, 2): reference.DoDEMLaw(K_N, 2 / 7 * K_N, 0.7, 0.75, 0.8, 0.9, 1.1, 0.6, 3.0),
        (2, 2): reference.DoDEMLaw(0.5 * K_N, 1 / 7 * K_N, 0.5, 0.6, 0.6, 0.5, 0.9, 0.4, 0.0)}


def cluster(seed: int = 3):
    """(types, radii m, x m, v m/s, w rad/s) of 144 spheres of radii 1.0 and 1.1 m on a jittered cubic lattice of
    spacing 2.08 m, falling together (a converging flow of 30 mm/s per m from the centre, plus ~5 mm/s at random)
    and spinning at ~0.1 rad/s."""
    rng = np.random.default_rng(seed)
    grid = np.array([(i, j, k) for i in range(6) for j in range(6) for k in range(4)], dtype=float)
    x = 2.08 * grid + rng.uniform(-0.05, 0.05, grid.shape)
    types = rng.integers(1, 3, len(x))
    radii = np.where(types == 1, 1.0, 1.1)
    v = -0.03 * (x - x.mean(axis=0)) + rng.normal(0.0, 0.005, x.shape)
    w = rng.normal(0.0, 0.1, x.shape)
    return types, radii, x, v, w


def lammps_cluster(types, radii, x, v, w, steps=STEPS, inner=1, after=()):
    """(x, v, omega) by atom id after `steps` contact steps; under rRESPA with `inner` contact steps per LAMMPS
    step if inner > 1. after(lmp) is called before the instance closes."""
    lmp = new_lammps()
    lmp.commands_string("""
units si
atom_style sphere
atom_modify map array sort 0 0.0
boundary p p p
newton on
comm_modify vel yes
region box block -20 30 -20 30 -20 30
create_box 2 box
""")
    for k in range(len(x)):
        lmp.command(f"create_atoms {types[k]} single {_num(x[k, 0])} {_num(x[k, 1])} {_num(x[k, 2])}")
        lmp.command(f"set atom {k + 1} diameter {_num(2 * radii[k])} density {DENSITY}")
        lmp.command(f"set atom {k + 1} vx {_num(v[k, 0])} vy {_num(v[k, 1])} vz {_num(v[k, 2])}")
        lmp.command(f"set atom {k + 1} omega {_num(w[k, 0])} {_num(w[k, 1])} {_num(w[k, 2])}")
    lmp.command("pair_style ring/contact pkdgrav" + (f" inner {inner}" if inner > 1 else ""))
    for (a, b), law in LAWS.items():
        numbers = (law.k_n, law.k_t, law.eps_n, law.eps_t, law.mu_s, law.mu_r, law.mu_t, law.beta, law.cohesion)
        lmp.command(f"pair_coeff {a} {b} " + " ".join(_num(value) for value in numbers))
    lmp.commands_string(f"""
neighbor 0.5 bin
neigh_modify delay 0 every 1 check yes
fix integrate all nve/sphere
timestep {_num(DT * inner)}
""")
    if inner > 1:
        lmp.command(f"run_style respa 2 {inner} pair 1")
    lmp.command("compute limits all pair ring/contact")
    lmp.command("thermo_style custom step pe c_limits[1]")
    lmp.command(f"run {steps // inner}")
    order = np.argsort(lmp.numpy.extract_atom("id")[:len(x)])
    result = [np.array(lmp.numpy.extract_atom(name)[:len(x)][order]) for name in ("x", "v", "omega")]
    for call in after:
        call(lmp)
    lmp.close()
    return result


def test_a_crowd_of_contacts_follows_the_transcription():
    """After 300 steps with ~90 contacts at a time (several batches per step, batches cut where the type pair
    changes), positions, velocities and spins equal the N-body transcription to round-off; every limit is hit."""
    types, radii, x, v, w = cluster()
    masses = 4.0 / 3.0 * math.pi * radii**3 * DENSITY
    x_run, v_run, w_run = lammps_cluster(types, radii, x, v, w)
    x_ref, v_ref, w_ref, counts = reference.integrate_many(LAWS, types, masses, radii, x, v, w, DT, STEPS)
    print(f"contact evaluations at each limit over {STEPS} steps: {counts}")
    assert counts["contacts"] / STEPS > 64  # more than two batches a step
    assert min(counts["sliding"], counts["rolling"], counts["twisting"]) > 100, counts
    errors = {"x": np.max(np.abs(x_run - x_ref)) / np.max(np.abs(x_ref)),
              "v": np.max(np.abs(v_run - v_ref)) / np.max(np.abs(v_ref)),
              "omega": np.max(np.abs(w_run - w_ref)) / np.max(np.abs(w_ref))}
    print(f"max relative difference to the transcription: {errors}")
    assert max(errors.values()) < 1e-9, errors


def cohesion_energy_and_contacts(types, radii, x):
    """The law's potential energy (J), -sum of F_C (R_i + R_j - r) over touching pairs with F_C = 4 c (beta R)^2,
    R = R_i R_j / (R_i + R_j), and the number of touching pairs, from positions x (m)."""
    energy, contacts = 0.0, 0
    for a in range(len(x)):
        for b in range(a + 1, len(x)):
            overlap = radii[a] + radii[b] - float(np.linalg.norm(x[a] - x[b]))
            if overlap > 0.0:
                law = LAWS[tuple(sorted((int(types[a]), int(types[b]))))]
                lever = law.beta * radii[a] * radii[b] / (radii[a] + radii[b])
                energy -= 4.0 * law.cohesion * lever**2 * overlap
                contacts += 1
    return energy, contacts


def test_energy_and_contacts_under_respa_are_those_of_the_last_contact_step():
    """Under rRESPA (4 contact steps per LAMMPS step) the kernel tallies energy, virial and the contact counts on a
    step's last contact step only (each call's ev_init zeroes the call before it): the reported cohesion energy and
    number of contacts equal those of the final positions, computed here from them."""
    types, radii, x, v, w = cluster()
    seen = {}

    def read(lmp):
        seen["pe"] = lmp.get_thermo("pe")
        seen["contacts"] = lmp.numpy.extract_compute("limits", 0, 1)[0]  # global vector

    x_run, _, _ = lammps_cluster(types, radii, x, v, w, steps=80, inner=4, after=(read,))
    energy, contacts = cohesion_energy_and_contacts(types, radii, x_run)
    print(f"LAMMPS pe {seen['pe']:.12g} J, {seen['contacts']} contacts; from the positions {energy:.12g} J, "
          f"{contacts} contacts")
    assert contacts > 64
    assert seen["contacts"] == contacts
    assert seen["pe"] == pytest.approx(energy, rel=1e-9)


def test_inner_steps_need_respa():
    """``inner M`` under Verlet would take a contact step of dt / M: refused at init with the reason."""
    with pytest.raises(Exception, match="inner 4 needs run_style respa"):
        lmp = new_lammps()
        try:
            lmp.commands_string("""
units si
atom_style sphere
region box block -5 5 -5 5 -5 5
create_box 1 box
create_atoms 1 single 0 0 0
comm_modify vel yes
pair_style ring/contact pkdgrav inner 4
pair_coeff * * 4188.79 1196.8 0.8 0.8 1 1.05 1.3 0.5 7
run 0
""")
        finally:
            lmp.close()
