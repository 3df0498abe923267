"""Render a Config into a LAMMPS input deck (jinja2 templates) and a LAMMPS data file of the initial particles."""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import jinja2
import numpy as np

from ringlmp import __version__, contacts
from ringlmp.config import Config
from ringlmp.constants import SHEAR_RATE
from ringlmp.frames import hill_to_lammps
from ringlmp.initial_state import ParticleState

DECK_NAME = "in.lmp"
DATA_NAME = "initial.data"
DUMP_NAME = "dump.lammpstrj"
CHECKPOINT_STEM = "checkpoint"
DUMP_COLUMNS = "id x y z vx vy vz omegax omegay omegaz radius mass"  # read by ringlmp.analysis.dump
TEMPLATE_NAME = "ring_patch.lmp.j2"
NEIGHBOR_SKIN_RADII = 0.5  # neighbor skin, in particle radii (best of 0.5-2 R with shear-aware rebuilds, docs/performance.md)


def template_directory() -> Path:
    """templates/ installed inside the package, or beside it in a source checkout."""
    here = Path(__file__).resolve().parent
    for candidate in (here / "templates", here.parent / "templates"):
        if (candidate / TEMPLATE_NAME).is_file():
            return candidate
    raise FileNotFoundError(f"{TEMPLATE_NAME} not found in {here / 'templates'} or {here.parent / 'templates'}")


def _environment() -> jinja2.Environment:
    return jinja2.Environment(loader=jinja2.FileSystemLoader(str(template_directory())),
                              undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
                              keep_trailing_newline=True, autoescape=False)


def _fmt(value: float) -> str:
    """Exact decimal text of a float for a deck (round-trips bitwise)."""
    return repr(float(value))


@dataclass(frozen=True)
class Schedule:
    """A run counted in LAMMPS steps: under rRESPA a LAMMPS step is one outer (gravity) step of respa_inner
    contact steps. timestep in s; intervals in LAMMPS steps; checkpoints fall on output steps."""

    timestep: float
    total_steps: int
    output_every: int
    checkpoint_every: int
    steps_per_orbit: float


def schedule(config: Config, respa_inner: int) -> Schedule:
    """The LAMMPS-step schedule of `config` with `respa_inner` contact steps per LAMMPS step."""
    timestep = config.timestep * respa_inner
    steps_per_orbit = config.orbital_period / timestep

    def steps(value) -> int:
        if isinstance(value, float):  # orbits
            return max(1, int(round(value * steps_per_orbit)))
        return max(1, int(round(value / respa_inner)))  # contact steps

    output_every = steps(config.run.output_interval)
    checkpoint_every = max(1, int(round(steps(config.run.checkpoint_interval) / output_every))) * output_every
    return Schedule(timestep=timestep, total_steps=max(1, int(round(config.run.orbits * steps_per_orbit))),
                    output_every=output_every, checkpoint_every=checkpoint_every, steps_per_orbit=steps_per_orbit)


@dataclass(frozen=True)
class Interactions:
    """Pair, kspace and integrator settings of a run, as deck text."""

    pair_style: str
    pair_coeffs: tuple[str, ...]
    gravity_commands: tuple[str, ...]
    run_style: str
    hill_keywords: str
    charge_per_mass: float  # C kg^-1: gravity as Coulomb with a flipped sign (q = m sqrt(G / qqr2e))
    respa_inner: int
    gravity_summary: str
    schedule: Schedule


def interactions(config: Config) -> Interactions:
    """Contacts from ringlmp.contacts; self-gravity from ringlmp.gravity (PPPM) when enabled."""
    if config.gravity.enabled:
        from ringlmp import gravity
        plan = gravity.plan(config)
        respa_inner = plan.respa_inner
    else:
        plan = None
        respa_inner = 1 if config.gravity.respa_inner == "auto" else config.gravity.respa_inner
    contact = contacts.contact_commands(config, respa_inner=respa_inner)
    pair_style = f"hybrid/overlay {contact.pair_style}"
    levels = list(contact.respa_levels)
    gravity_commands: tuple[str, ...] = ()
    summary = "self-gravity off"
    if plan is not None:
        pair_style += f" {plan.pair_substyle}"
        levels.append(2)
        gravity_commands = tuple(plan.commands)
        summary = plan.summary
    coeffs = contact.pair_coeffs + ((plan.pair_coeff,) if plan is not None else ())
    hill_keywords = f" {plan.hill_keyword}" if plan is not None else ""
    if respa_inner > 1:
        kspace = " kspace 2" if plan is not None else ""
        run_style = f"run_style       respa 2 {respa_inner} hybrid {' '.join(map(str, levels))}{kspace}"
        hill_keywords += f" respa {respa_inner}"
    else:
        run_style = "run_style       verlet"
    charge_per_mass = plan.charge_per_mass if plan is not None else 0.0
    return Interactions(pair_style=pair_style, pair_coeffs=coeffs, gravity_commands=gravity_commands,
                        run_style=run_style, hill_keywords=hill_keywords, charge_per_mass=charge_per_mass,
                        respa_inner=respa_inner, gravity_summary=summary, schedule=schedule(config, respa_inner))


def render_deck(config: Config, interactions_: Interactions, *, standalone: bool,
                restart_file: str | None = None) -> str:
    """Deck text. standalone=True adds a dump and the run command so `lmp -in in.lmp` does the whole run; the
    driver renders standalone=False and runs the same deck in chunks."""
    plan = interactions_.schedule
    values = dict(
        version=__version__, omega_orbit=_fmt(config.omega_orbit), timestep=_fmt(plan.timestep),
        steps_per_orbit=f"{plan.steps_per_orbit:.6g}", n_particles=config.n_particles,
        restart_file=restart_file or "", data_file=DATA_NAME,
        neighbor_skin=_fmt(neighbor_skin(config)),
        pair_style=interactions_.pair_style, pair_coeffs=interactions_.pair_coeffs,
        gravity_commands=interactions_.gravity_commands, run_style=interactions_.run_style,
        tilt_rate=_fmt(tilt_rate(config)), hill_keywords=interactions_.hill_keywords,
        output_interval=plan.output_every, checkpoint_interval=plan.checkpoint_every, standalone=standalone,
        dump_file=DUMP_NAME, dump_columns=DUMP_COLUMNS, checkpoint_stem=CHECKPOINT_STEM,
        run_steps=plan.total_steps, respa=interactions_.respa_inner > 1,
    )
    return _environment().get_template(TEMPLATE_NAME).render(**values)


def neighbor_skin(config: Config) -> float:
    """Neighbor skin, m: NEIGHBOR_SKIN_RADII R.

    fix hill (reneighbor flow) rebuilds the lists only when particles have moved off the shear flow, or the flow
    has sheared pairs, by about a skin; the skin therefore need not grow with the patch or with the rRESPA outer
    step (docs/performance.md)."""
    return NEIGHBOR_SKIN_RADII * config.particles.radius


def tilt_rate(config: Config) -> float:
    """d(xy)/dt of the LAMMPS box, m/s: the shear velocity 1.5 Omega L_x of the radial image."""
    return SHEAR_RATE * config.omega_orbit * config.patch_size[0]


def write_data_file(path: Path, config: Config, particles: ParticleState, charge_per_mass: float) -> None:
    """LAMMPS data file (atom_style hybrid sphere charge) of `particles`, converted from Hill to LAMMPS axes.

    The box is centred on the patch: X (orbital) in [-L_y/2, L_y/2], Y (radial inward) in [-L_x/2, L_x/2]."""
    length_x, length_y = config.patch_size
    height = config.box_height
    positions = hill_to_lammps(particles.positions)
    velocities = hill_to_lammps(particles.velocities)
    spins = hill_to_lammps(particles.spins)
    # Hill image offset s (radial image at y - s) is LAMMPS tilt xy = -s.
    tilt = (-particles.image_offset + 0.5 * length_y) % length_y - 0.5 * length_y
    positions[:, 2] = (positions[:, 2] + 0.5 * height) % height - 0.5 * height
    densities = particles.masses / (4.0 / 3.0 * np.pi * particles.radii**3)
    charges = particles.masses * charge_per_mass
    n = particles.n_particles
    lines = [f"ringlmp {__version__} initial particles (LAMMPS axes X = y_hill, Y = -x_hill, Z = z; SI)", "",
             f"{n} atoms", "1 atom types", "",
             f"{_fmt(-0.5 * length_y)} {_fmt(0.5 * length_y)} xlo xhi",
             f"{_fmt(-0.5 * length_x)} {_fmt(0.5 * length_x)} ylo yhi",
             f"{_fmt(-0.5 * height)} {_fmt(0.5 * height)} zlo zhi",
             f"{_fmt(tilt)} 0.0 0.0 xy xz yz", "", "Atoms # hybrid", ""]
    for i in range(n):
        x, y, z = positions[i]
        lines.append(f"{i + 1} 1 {_fmt(x)} {_fmt(y)} {_fmt(z)} {_fmt(2.0 * particles.radii[i])} "
                     f"{_fmt(densities[i])} {_fmt(charges[i])}")
    lines += ["", "Velocities", ""]
    for i in range(n):
        vx, vy, vz = velocities[i]
        wx, wy, wz = spins[i]
        lines.append(f"{i + 1} {_fmt(vx)} {_fmt(vy)} {_fmt(vz)} {_fmt(wx)} {_fmt(wy)} {_fmt(wz)}")
    path.write_text("\n".join(lines) + "\n")
