"""pair ring/contact (plugins/pair_ring_contact.cpp) against `granular + cohesion/bridge` (run.contact_kernel
"granular") and the independent two-body reference integrator.

The fused style follows pair granular's arithmetic operation by operation, so without cohesion its forces are the
same to the last bit and trajectories agree to round-off; with cohesion only the order of the force sums differs
(the bridge force is added in the same loop instead of a second one).
"""

from __future__ import annotations

import math
import re
import subprocess
from pathlib import Path

import numpy as np
import pytest

import two_body_reference as reference
from lammps_two_body import Body, new_lammps, oblique_start, run_bodies
from granular_law import granular_config
from ringlmp import Simulation
from ringlmp.config import ConfigError
from ringlmp.model.contacts.granular import fused_commands as fused_contact_commands
from ringlmp.model.contacts.granular import granular_commands as contact_commands

IMPLEMENTATIONS = {"granular": contact_commands, "fused": fused_contact_commands}


def relative(a: np.ndarray, b: np.ndarray) -> float:
    """max |a - b| / max |b|."""
    return float(np.max(np.abs(a - b)) / np.max(np.abs(b)))


# ---------------------------------------------------------------- the commands

def test_fused_coefficients_are_the_granular_numbers():
    config = granular_config({"cohesion": {"model": "bridge", "strength": 2.0}, "gravity": {"enabled": False}})
    for m in (1, 4):
        granular, fused = contact_commands(config, m), fused_contact_commands(config, m)
        assert fused.pair_style == "ring/contact" and fused.respa_levels == (1,)
        assert fused.requirements == granular.requirements and fused.parameters == granular.parameters
        g = granular.pair_coeffs[0].split()
        numbers = fused.pair_coeffs[0].split()[3:]
        assert fused.pair_coeffs[0].startswith("* * ring/contact ")
        # kn e | kt xt mu | kr gr mur | ktw gtw mutw: the same text as in the granular line
        assert numbers[:11] == [g[k] for k in (4, 5, 10, 11, 12, 15, 16, 17, 20, 21, 22)]
        assert numbers[11:] == granular.pair_coeffs[1].split()[3:]    # c beta of cohesion/bridge
    no_cohesion = fused_contact_commands(granular_config({"gravity": {"enabled": False}}))
    assert float(no_cohesion.pair_coeffs[0].split()[-2]) == 0.0
    with pytest.raises(ConfigError, match="cohesion.model"):
        fused_contact_commands(granular_config({"cohesion": {"model": "jkr", "strength": 2.0},
                                          "gravity": {"enabled": False}}))


def test_bad_coefficients_are_named():
    lmp = new_lammps()
    lmp.commands_string("units si\natom_style sphere\nregion b block 0 10 0 10 0 10\ncreate_box 1 b\n"
                        "pair_style ring/contact\n")
    good = "1000 0.8 300 0.3 1 100 10 0.2 10 1 0.1 2 0.5".split()
    for index, value, name in ((1, "1.5", "restitution e"), (12, "0", "shape parameter beta"),
                               (2, "0", "tangential stiffness kt"), (11, "-1", "cohesive strength c")):
        args = list(good)
        args[index] = value
        with pytest.raises(Exception, match=name):
            lmp.command("pair_coeff * * " + " ".join(args))
    with pytest.raises(Exception, match="expected 'I J kn e kt"):
        lmp.command("pair_coeff * * 1000 0.8")
    lmp.close()


# ---------------------------------------------------------------- 1. a clumpy, sheared, cohesive state

STRENGTH = 7.0  # Pa: the paper's strongest cohesion


def write_packing(path: Path, cells: int = 4, spacing: float = 1.98, speed: float = 0.02, spin: float = 0.03,
                  seed: int = 1) -> int:
    """Unit spheres on a jittered fcc lattice with nearest neighbours `spacing` apart (1% overlap: 12 contacts
    each), random velocities and spins, in a triclinic periodic box (for fix deform). Returns the atom count."""
    rng = np.random.default_rng(seed)
    a = spacing * math.sqrt(2.0)
    basis = np.array([[0, 0, 0], [0.5, 0.5, 0], [0.5, 0, 0.5], [0, 0.5, 0.5]])
    cell = np.array([[i, j, k] for i in range(cells) for j in range(cells) for k in range(cells)], float)
    points = ((cell[:, None, :] + basis[None]) * a).reshape(-1, 3) + rng.uniform(-0.005, 0.005, (4 * len(cell), 3))
    n = len(points)
    motion = np.hstack([rng.normal(0, speed, (n, 3)), rng.normal(0, spin, (n, 3))])
    side = cells * a
    atoms = "\n".join(f"{k + 1} 1 2.0 1000 {x:.17g} {y:.17g} {z:.17g}" for k, (x, y, z) in enumerate(points))
    velocities = "\n".join(f"{k + 1} " + " ".join(f"{u:.17g}" for u in row) for k, row in enumerate(motion))
    path.write_text(f"fcc packing\n\n{n} atoms\n1 atom types\n\n0 {side!r} xlo xhi\n0 {side!r} ylo yhi\n"
                    f"0 {side!r} zlo zhi\n0 0 0 xy xz yz\n\nAtoms # sphere\n\n{atoms}\n\nVelocities\n\n{velocities}\n")
    return n


def packing_lammps(commands, source: str, timestep: float, newton: str = "off"):
    """A LAMMPS instance with the packing from `source` (read_data/read_restart), sheared (xz) by fix deform."""
    lmp = new_lammps()
    lmp.commands_string(f"""
units si
atom_style sphere
atom_modify map array sort 0 0.0
boundary p p p
newton {newton}
comm_modify vel yes
{source}
""")
    for line in commands.lines():
        lmp.command(line)
    lmp.commands_string(f"""
neighbor 0.3 bin
neigh_modify delay 0 every 1 check yes
fix integrate all nve/sphere
fix shear all deform 1 xz erate 0.01 remap v
timestep {timestep!r}
thermo_style custom step pe
""")
    return lmp


def per_atom(lmp, n: int, names=("x", "v", "omega", "f", "torque")) -> dict:
    ids = np.array(lmp.numpy.extract_atom("id")[:n])
    order = np.argsort(ids)
    return {name: np.array(lmp.numpy.extract_atom(name)[:n])[order] for name in names}


def contact_counts(lmp) -> np.ndarray:
    """compute pair ring/contact: contacts, and contacts at the tangential, rolling and twisting limits."""
    import lammps
    lmp.command("compute counts all pair ring/contact")
    lmp.command("thermo_style custom step pe c_counts[1] c_counts[2] c_counts[3] c_counts[4]")
    lmp.command("run 0 post no")
    return np.array(lmp.numpy.extract_compute("counts", lammps.LMP_STYLE_GLOBAL, lammps.LMP_TYPE_VECTOR))


def test_forces_and_torques_equal_granular_plus_bridge_on_a_clumpy_state(tmp_path):
    """Dense (12 contacts per particle), cohesive (c = 7 Pa), sheared: after 300 warm-up steps the springs are
    loaded and ~20% of the contacts slide at the Coulomb limit. From the same restart files (written along the
    warm-up, history included) both implementations give the same forces and torques after 0 to 3 steps."""
    config = granular_config({"cohesion": {"model": "bridge", "strength": STRENGTH}, "gravity": {"enabled": False}})
    n = write_packing(tmp_path / "packing.data")
    dt = config.contact_timestep
    warm = packing_lammps(contact_commands(config), f"read_data {tmp_path / 'packing.data'}", dt)
    warm.command("run 200")
    for k in range(3):
        warm.command("run 50 post no")
        warm.command(f"write_restart {tmp_path / f'clump{k}.restart'}")
    warm.close()

    worst = {"f": 0.0, "torque": 0.0}
    for k in range(3):
        frames = {}
        for name, make in IMPLEMENTATIONS.items():
            lmp = packing_lammps(make(config), f"read_restart {tmp_path / f'clump{k}.restart'}", dt)
            lmp.command("run 0 post no")
            frames[name] = [per_atom(lmp, n)]
            for _ in range(3):
                lmp.command("run 1 pre no post no")
                frames[name].append(per_atom(lmp, n))
            if name == "fused" and k == 0:
                counts = contact_counts(lmp)
            lmp.close()
        for granular, fused in zip(frames["granular"], frames["fused"]):
            for quantity in worst:
                worst[quantity] = max(worst[quantity], relative(fused[quantity], granular[quantity]))
    contacts, sliding, rolling, twisting = counts
    assert 2 * contacts / n > 6, counts    # many contacts per particle
    assert sliding > 0.05 * contacts and rolling > 0.02 * contacts and twisting > 0, counts
    print(f"max relative difference: force {worst['f']:.2e}, torque {worst['torque']:.2e}; contacts/particle "
          f"{2 * contacts / n:.1f}, at the limit: sliding {sliding:g}, rolling {rolling:g}, twisting {twisting:g}")
    assert worst["f"] < 1e-12 and worst["torque"] < 1e-12, worst


def test_newton_on(tmp_path):
    """newton on (each pair once, the ghosts' forces, torques and history partners summed back): the fused style
    follows granular + bridge over 20 steps, and at setup gives the newton-off forces. (Over the 20 steps newton on
    and off part for both styles alike, by 6e-3: the order of the sums differs and the cohesive step force makes
    round-off grow.)"""
    config = granular_config({"cohesion": {"model": "bridge", "strength": STRENGTH}, "gravity": {"enabled": False}})
    n = write_packing(tmp_path / "packing.data", cells=3)
    result = {}
    for name, make in IMPLEMENTATIONS.items():
        for newton, steps in (("on", 0), ("on", 20), ("off", 0)):
            lmp = packing_lammps(make(config), f"read_data {tmp_path / 'packing.data'}", config.contact_timestep,
                                 newton=newton)
            lmp.command(f"run {steps}")
            result[name, newton, steps] = per_atom(lmp, n)
            lmp.close()
    for quantity in ("f", "torque"):
        assert relative(result["fused", "on", 20][quantity], result["granular", "on", 20][quantity]) < 1e-12
        assert relative(result["fused", "on", 0][quantity], result["fused", "off", 0][quantity]) < 1e-12


# ---------------------------------------------------------------- 2. ring-patch trajectories (Hill, sheared box)

def ring_config(gravity: bool):
    """A small hot patch, no cohesion; 1000 contact steps (rRESPA: M = 4, 250 gravity steps). The orbit is close to
    the planet (Omega = 6e-3 s^-1) so that the sheared box flips (at t = 1 / (3 Omega)) within the run."""
    sections = {"planet": {"orbit_radius": 1.0e7},
                "patch": {"size_m": [40.0, 40.0], "tau_dyn": 1.2, "seed": 5, "initial_thickness": 5.5,
                          "velocity_dispersion": 20.0},
                "gravity": {"enabled": gravity, "respa_inner": 4 if gravity else "auto"}}
    probe = granular_config(sections)
    return granular_config(dict(sections, run={"orbits": 1000 * probe.contact_timestep / probe.physics.orbital_period,
                                         "output_interval": 200, "checkpoint_interval": 100000}))


def read_dump(path: Path) -> list[dict]:
    """Frames of a LAMMPS text dump (sorted by id): arrays by column name, and the step."""
    lines = path.read_text().splitlines()
    frames, k = [], 0
    while k < len(lines):
        step = int(lines[k + 1])
        count = int(lines[k + 3])
        columns = lines[k + 8].split()[2:]
        data = np.array([row.split() for row in lines[k + 9:k + 9 + count]], float)
        frame = {name: data[:, c] for c, name in enumerate(columns)}
        frame["step"] = step
        frame["xy"] = float(lines[k + 5].split()[2])    # tilt (ITEM: BOX BOUNDS xy xz yz ...)
        frames.append(frame)
        k += 9 + count
    return frames


def run_lmp(directory: Path, deck: str, ranks: int) -> list[dict]:
    from ringlmp.engine.runtime import lmp_executable, mpiexec, subprocess_environment

    (directory / "in.lmp").write_text(deck)
    command = [str(mpiexec()), "-n", str(ranks)] if ranks > 1 else []
    command += [str(lmp_executable()), "-in", "in.lmp", "-log", "log.lammps", "-screen", "none"]
    result = subprocess.run(command, cwd=directory, env=subprocess_environment(), capture_output=True, text=True,
                            timeout=300)
    assert result.returncode == 0, result.stdout + result.stderr + (directory / "log.lammps").read_text()[-3000:]
    return read_dump(directory / "dump.lammpstrj")


@pytest.mark.parametrize("ranks", [1, pytest.param(2, marks=pytest.mark.mpi)])
@pytest.mark.parametrize("gravity", [False, True], ids=["verlet", "gravity-respa"])
def test_ring_patch_trajectory_equals_granular(tmp_path, gravity, ranks):
    """1000 contact steps of a hot colliding patch in the sheared box with fix hill (flow rebuilds, remaps, a
    tilt flip when the run is long enough): positions and velocities of both styles agree to 1e-10 relative
    (measured: bitwise equal)."""
    config = ring_config(gravity)
    runs = {}
    for name in IMPLEMENTATIONS:
        directory = tmp_path / name
        kernel_config = config.replace(run={"contact_kernel": name})
        deck = Simulation(kernel_config, directory, progress=False).render().read_text()
        assert ("run_style       respa 2 4 hybrid 1 2 kspace 2" in deck) == gravity
        assert ("ring/contact" in deck) == (name == "fused") and ("granular" in deck) == (name == "granular")
        if name == "fused":
            # count the contacts on the thermo steps (energy steps in both runs, so nothing else changes)
            deck = re.sub(r"^(thermo_style    custom step time atoms ke pe press.*)$",
                          "compute         counts all pair ring/contact\n\\1 c_counts[1]", deck, flags=re.M)
        runs[name] = run_lmp(directory, deck, ranks)
    granular, fused = runs["granular"], runs["fused"]
    assert [f["step"] for f in fused] == [f["step"] for f in granular]
    assert granular[-1]["step"] * (4 if gravity else 1) == 1000
    tilts = np.array([f["xy"] for f in granular])
    assert np.any(np.diff(tilts) < 0) and [f["xy"] for f in fused] == list(tilts)    # the box flipped
    v = np.column_stack([granular[-1][c] for c in ("vx", "vy", "vz")])
    log = (tmp_path / "fused" / "log.lammps").read_text()
    contacts = [float(row.split()[-1]) for row in re.findall(r"^\s*\d+\s+[\d.eE+-]+\s+\d+(?:\s+[\d.eE+-]+){4,6}\s*$",
                                                             log, re.M)]
    print(f"contacts on the thermo steps: {contacts}")
    assert len(contacts) >= 5 and min(contacts[1:]) > 0 and sum(contacts) > 0.2 * len(v)    # colliding
    worst = {}
    for columns in (("x", "y", "z"), ("vx", "vy", "vz"), ("omegax", "omegay", "omegaz")):
        worst[columns[0]] = relative(np.array([np.column_stack([f[c] for c in columns]) for f in fused]),
                                     np.array([np.column_stack([g[c] for c in columns]) for g in granular]))
    print(f"max relative trajectory difference ({'respa' if gravity else 'verlet'}, {ranks} ranks): {worst}")
    assert worst["x"] < 1e-10 and worst["vx"] < 1e-10 and worst["omegax"] < 1e-10, worst


# ---------------------------------------------------------------- 3. two bodies: the existing scenarios, both styles

def paper_config(restitution, model="none", strength=0.0):
    return granular_config({"contact": {"restitution_n": restitution, "restitution_t": restitution},
                      "cohesion": {"model": model, "strength": strength}, "gravity": {"enabled": False}})


def reference_pair(config):
    c = config.physics.contact
    strength = config.physics.cohesion.strength if config.physics.cohesion.model == "bridge" else 0.0
    return reference.Pair.paper(config.physics.particle_mass, config.physics.particles.radius, config.physics.k_n, c.restitution_n,
                                c.restitution_t, c.mu_s, c.mu_r, c.mu_t, c.beta, strength=strength)


@pytest.mark.parametrize("restitution", [0.8, 0.55])
def test_head_on_restitution(restitution):
    """Head-on at 3 mm/s, 5 impact phases: both styles give the same trajectory, whose phase-averaged restitution is
    within 1% of the reference integrator (as tests/contacts/test_collisions.py checks for granular)."""
    config = paper_config(restitution)
    speed, dt = 0.003, config.contact_timestep
    exact = reference.head_on(reference_pair(config), speed)
    steps = int(round(45 * config.physics.contact_duration / 30 / dt))
    results = []
    for phase in np.linspace(0.02, 0.98, 5):
        gap = (2.0 + phase) * speed * dt
        bodies = [Body((-1.0 - gap / 2, 0.0, 0.0), (speed / 2, 0.0, 0.0)),
                  Body((1.0 + gap / 2, 0.0, 0.0), (-speed / 2, 0.0, 0.0))]
        runs = {name: run_bodies(make(config), bodies, dt, steps) for name, make in IMPLEMENTATIONS.items()}
        assert relative(runs["fused"].x, runs["granular"].x) < 1e-12
        assert relative(runs["fused"].v, runs["granular"].v) < 1e-12
        v = runs["fused"].v[-1]
        results.append((v[1, 0] - v[0, 0]) / speed)
    assert np.mean(results) == pytest.approx(exact.restitution, rel=0.01)


@pytest.mark.parametrize("restitution, angle_deg", [(0.8, 25.0), (0.8, 70.0), (0.55, 45.0)])
def test_oblique_frictional_collision(restitution, angle_deg):
    """Sticking and sliding oblique collisions with a spinning body: tangential velocities and spins within 2% of
    the reference, and equal to granular's."""
    config = paper_config(restitution)
    dt = config.contact_timestep
    angle = np.radians(angle_deg)
    x0, v0, w0 = oblique_start(angle_deg, dt)
    bodies = [Body(tuple(x0[k]), tuple(v0[k]), tuple(w0[k])) for k in (0, 1)]
    runs = {name: run_bodies(make(config), bodies, dt, 50, record=False) for name, make in IMPLEMENTATIONS.items()}
    for name in ("v", "omega"):
        assert relative(getattr(runs["fused"], name)[-1], getattr(runs["granular"], name)[-1]) < 1e-12
    state, _ = reference.integrate(reference_pair(config), reference.State(x0, v0, w0), 50 * dt, dt / 100)
    tangent = np.array([-np.sin(angle), np.cos(angle), 0.0])
    for body in (0, 1):
        assert runs["fused"].v[-1, body] @ tangent == pytest.approx(state.v[body] @ tangent, rel=0.02)
        assert runs["fused"].omega[-1, body, 2] == pytest.approx(state.w[body, 2], rel=0.02)
    assert abs(state.v[0] @ tangent - v0[0] @ tangent) > 0.1 * abs(v0[0] @ tangent)


@pytest.mark.parametrize("margin, bound", [(-0.02, True), (0.02, False)])
def test_static_pull_off_with_cohesion(margin, bound):
    """A ramped separating force 2% below F_C keeps the cohesive pair together, 2% above it separates them."""
    config = paper_config(0.55, "bridge", 2.0)
    commands = fused_contact_commands(config)
    f_c = commands.parameters.cohesion_force
    force = (1 + margin) * f_c
    half = 1.0 - 0.5 * f_c / config.physics.k_n
    bodies = [Body((-half, 0, 0), force=(-force, 0.0, 0.0)), Body((half, 0, 0), force=(force, 0.0, 0.0))]
    trajectory = run_bodies(commands, bodies, config.contact_timestep, 800 + 3000, record=False, ramp_steps=1500,
                            ramp_start=800)
    separation = np.linalg.norm(trajectory.x[-1, 1] - trajectory.x[-1, 0])
    assert (separation < 2.0 + 1e-3) == bound


def test_bridge_force_and_energy_for_unequal_radii():
    """F_C = c 4 (beta R_eff)^2 attractive for any radii, pair energy -F_C x, on top of the Hookean spring."""
    config = paper_config(0.8, "bridge", 2.0)
    r_i, r_j, overlap = 1.0, 0.4, 0.003
    bodies = [Body((0.0, 0.0, 0.0), radius=r_i), Body((r_i + r_j - overlap, 0.0, 0.0), radius=r_j)]
    trajectory = run_bodies(fused_contact_commands(config), bodies, config.contact_timestep, 0, record=False)
    f_c = 2.0 * 4 * (0.5 * r_i * r_j / (r_i + r_j)) ** 2
    assert trajectory.energy[0] == pytest.approx(-f_c * overlap, rel=1e-9)
    assert trajectory.force[0, 1, 0] == pytest.approx(config.physics.k_n * overlap - f_c, rel=1e-9)


@pytest.mark.parametrize("mode", ["rolling", "twisting"])
def test_relative_spin_decays_at_the_limiting_torque(mode):
    """A pressed (10 N), counter-spinning pair: the same spins as granular, decaying at 2 M_max / I."""
    config = granular_config({"gravity": {"enabled": False}})
    c = config.physics.contact
    inertia = 0.4 * config.physics.particle_mass * config.physics.particles.radius**2
    beta_r = c.beta * 2 * 0.5
    press = 10.0
    if mode == "rolling":
        limit, axis, spin = 0.25 * c.mu_r * beta_r * press, np.array([0.0, 0.0, 1.0]), 0.04
    else:
        limit, axis, spin = 0.65 * c.mu_t * beta_r * press, np.array([1.0, 0.0, 0.0]), 0.1
    rate = 2.0 * limit / inertia
    half = 1.0 - press / config.physics.k_n / 2
    bodies = [Body((-half, 0, 0), omega=tuple(spin / 2 * axis), force=(press, 0, 0)),
              Body((half, 0, 0), omega=tuple(-spin / 2 * axis), force=(-press, 0, 0))]
    steps = int(0.8 * spin / rate / config.contact_timestep)
    runs = {name: run_bodies(make(config), bodies, config.contact_timestep, steps) for name, make in IMPLEMENTATIONS.items()}
    assert relative(runs["fused"].omega, runs["granular"].omega) < 1e-12
    relative_spin = (runs["fused"].omega[:, 0] - runs["fused"].omega[:, 1]) @ axis
    window = slice(int(0.25 * steps), int(0.85 * steps))
    measured = -np.polyfit(runs["fused"].t[window], relative_spin[window], 1)[0]
    assert measured == pytest.approx(rate, rel=0.02)


@pytest.mark.parametrize("model", ["none", "bridge"])
def test_respa_matches_verlet(model):
    """rRESPA with M = 4 inner steps and the history springs divided by M reproduces Verlet at the inner step."""
    inner = 4
    config = paper_config(0.55, model, 0.5 if model == "bridge" else 0.0)
    angle = np.radians(40.0)
    normal = np.array([np.cos(angle), np.sin(angle), 0.0])
    bodies = [Body(tuple(-1.0005 * normal), (0.002, 0, 0), (0.0, 0.0005, 0.002)),
              Body(tuple(1.0005 * normal), (-0.002, 0, 0), (0.001, 0.0, 0.0))]
    dt = config.contact_timestep / inner
    steps = 4 * 40 * inner
    verlet = run_bodies(fused_contact_commands(config, 1), bodies, dt, steps, record=False)
    respa = run_bodies(fused_contact_commands(config, inner), bodies, dt * inner, steps // inner, record=False,
                       respa_inner=inner)
    for name in ("x", "v", "omega"):
        moved = getattr(verlet, name)[-1] - getattr(verlet, name)[0]
        assert relative(getattr(respa, name)[-1] - getattr(respa, name)[0], moved) < 1e-8, name


# ---------------------------------------------------------------- 4. restart: the history comes back

def test_restart_restores_the_contact_history(tmp_path):
    """A sheared dense packing (no cohesion, so runs are comparable to round-off): 150 steps, write_restart, read it
    into a new LAMMPS with pair_style/pair_coeff re-issued (as ringlmp resumes), 150 more steps, equals the same
    commands in one LAMMPS (to round-off: read_restart wraps positions into the box). A restart written by pair granular continues under ring/contact as under granular. Negative
    control: through write_data (which keeps no history) the run ends visibly elsewhere."""
    config = granular_config({"gravity": {"enabled": False}})
    fused = fused_contact_commands(config)
    granular = contact_commands(config)
    n = write_packing(tmp_path / "packing.data")
    dt = config.contact_timestep
    data = f"read_data {tmp_path / 'packing.data'}"

    def continuous(commands):
        # the same write_restart and second setup as the resumed run: in this dense sheared packing each of them
        # alone moves the trajectory by O(1) within 150 steps (the setup recomputes capped contacts with the
        # full-step velocities; docs/contact_model.md, item 6)
        lmp = packing_lammps(commands, data, dt)
        lmp.command("run 150")
        lmp.command(f"write_restart {tmp_path / 'scratch.restart'}")
        lmp.command("run 150")
        result = per_atom(lmp, n)
        lmp.close()
        return result

    def resumed(first, second, via="restart"):
        lmp = packing_lammps(first, data, dt)
        lmp.command("run 150")
        if via == "restart":
            lmp.command(f"write_restart {tmp_path / 'half.restart'}")
            source = f"read_restart {tmp_path / 'half.restart'}"
        else:
            lmp.command(f"write_data {tmp_path / 'half.data'}")
            source = f"read_data {tmp_path / 'half.data'}"
        lmp.close()
        lmp = packing_lammps(second, source, dt)
        lmp.command("run 150")
        result = per_atom(lmp, n)
        lmp.close()
        return result

    reference_run = continuous(fused)
    same = resumed(fused, fused)
    from_granular = resumed(granular, fused)
    granular_run = continuous(granular)
    lost = resumed(fused, fused, via="data")
    # (positions may sit in different periodic images: read_restart wraps them into the box)
    for name in ("v", "omega", "f", "torque"):
        assert relative(same[name], reference_run[name]) < 1e-10, name
        assert relative(from_granular[name], granular_run[name]) < 1e-10, name
    assert relative(lost["v"], reference_run["v"]) > 1e-3
    worst = max(relative(same[name], reference_run[name]) for name in ("v", "omega", "f", "torque"))
    print(f"restart vs uninterrupted: max relative difference {worst:.1e}; without history "
          f"{relative(lost['v'], reference_run['v']):.1e} in v")


