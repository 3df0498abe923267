"""All LAMMPS text of a run: the input deck (templates/ring_patch.lmp.j2, jinja2) and the data file of the initial
particles, from a run plan (ringlmp.model.plan). The model modules (contacts, gravity) hold numbers only; here they become
pair styles, pair_coeff lines, kspace and fix keywords.
"""

from __future__ import annotations

import math
from pathlib import Path

import jinja2
import numpy as np

from ringlmp._version import __version__
from ringlmp.config import Config
from ringlmp.model.contacts import ContactCommands, contact_commands
from ringlmp.model.gravity import NEIGHBOR_SKIN_RADII, PPPMSettings, charge_per_mass
from ringlmp.model.initial_state import ParticleState
from ringlmp.io.dump import DUMP_COLUMNS
from ringlmp.io.folder_layout import DATA_NAME, DUMP_NAME, checkpoint_name
from ringlmp.physics.constants import SHEAR_RATE
from ringlmp.physics.hill import hill_to_lammps
from ringlmp.physics.ring import sphere_volume
from ringlmp.model.plan import RunPlan

TEMPLATE_NAME = "ring_patch.lmp.j2"


def template_directory() -> Path:
    """templates/ installed inside the package, or beside it in a source checkout."""
    here = Path(__file__).resolve().parent.parent  # the ringlmp package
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


# ---- self-gravity (Coulomb with a flipped sign, ringlmp.model.gravity) --------------------------------------------------
def gravity_pair_substyle(settings: PPPMSettings) -> str:
    """The pair sub-style of gravity's real-space part: ``coul/long rc``."""
    return f"coul/long {settings.cutoff:.6g}"


def gravity_commands(settings: PPPMSettings) -> tuple[str, ...]:
    """kspace_style, kspace_modify and dielectric, in this order, after pair_style/pair_coeff."""
    nx, ny, nz = settings.mesh
    return (f"kspace_style    pppm {settings.accuracy:.6g}",
            f"kspace_modify   gewald {settings.g_ewald:.10g} mesh {nx} {ny} {nz} order {settings.order}",
            "dielectric      -1.0")


def charge_command(settings: PPPMSettings, group: str = "all") -> str:
    """Set every particle's gravitational charge (equal masses; after the atoms exist)."""
    return f"set group {group} charge {settings.charge:.10e}"


def background_keyword(settings: PPPMSettings) -> str:
    """Keyword of ``fix ID all hill Omega``: the background and real-space-cut vertical correction, G_eff."""
    return f"background {settings.background_gravity!r}"


# ---- the viscosity measurement (fix ring/stress, plugins/fix_ring_stress.h) ----------------------------------------
STRESS_FIX_ID = "stress"
STRESS_PARTS = ("translational", "collisional", "gravitational")  # blocks of 9 values of the fix's vector, in order
STRESS_VECTOR_LENGTH = 29  # 3 x 9 tensor components (LAMMPS axes, row-major), contact steps, gravity steps


def stress_fix_command(plan: RunPlan, contact: ContactCommands) -> str:
    """``fix stress all ring/stress Omega N contact ... [gravity coul/long [gravity_every K]] [contact_every J]
    [respa M]``: interval means of the momentum-flux tensor parts over each output interval of N LAMMPS steps (the
    contact parts on every J-th contact step with the fused kernel)."""
    command = (f"fix             {STRESS_FIX_ID} all ring/stress {_fmt(plan.config.physics.omega_orbit)} "
               f"{plan.schedule.output_every} contact {' '.join(contact.styles)}")
    if plan.gravity is not None:
        command += " gravity coul/long"
        if contact.fused:  # other contact styles need the LAMMPS virial on every step
            command += f" gravity_every {plan.schedule.gravity_virial_every}"
    if contact.fused and plan.schedule.stress_every > 1:
        command += f" contact_every {plan.schedule.stress_every}"
    if plan.respa_inner > 1:
        command += f" respa {plan.respa_inner}"
    return command


def stress_means(vector) -> dict[str, np.ndarray]:
    """The fix's vector as {part: (3, 3) interval-mean tensor in LAMMPS axes (N m)} (NaN where no step counted)."""
    values = np.asarray(vector, dtype=float)
    if values.shape != (STRESS_VECTOR_LENGTH,):
        raise ValueError(f"fix {STRESS_FIX_ID} gives {STRESS_VECTOR_LENGTH} values, got shape {values.shape}")
    return {part: values[9 * k: 9 * k + 9].reshape(3, 3) for k, part in enumerate(STRESS_PARTS)}


# ---- the deck ----------------------------------------------------------------------------------------------------
def neighbor_skin(config: Config) -> float:
    """Neighbor skin a run starts with, m: run.neighbor_skin, or NEIGHBOR_SKIN_RADII R for "auto".

    fix hill (reneighbor flow) rebuilds the lists only when particles have moved off the shear flow, or the flow
    has sheared pairs, by about a skin, so it need not grow with the patch (docs/performance.md). Under rRESPA the
    lists are built at the start of an outer step and PPPM runs at its end: no particle may move more than half the
    skin off the flow within one outer step (a hot layer's fastest ones can: benchmarks/RESULTS.md, issue 30), so
    there the skin follows the layer within skin_range."""
    if config.run.neighbor_skin != "auto":
        return float(config.run.neighbor_skin)
    return NEIGHBOR_SKIN_RADII * config.physics.reference_radius


SKIN_CAP_RADII = 4.0  # the largest skin "auto" may reach under rRESPA, in radii (0.1 m/s off the flow at R = 1 m and
# the paper's 12.4 s gravity step); the neighbour pages are sized for it


def skin_range(plan: RunPlan) -> tuple[float, float]:
    """(floor, cap) of the skins fix hill may advise, m: under rRESPA with run.neighbor_skin = "auto", from the
    starting skin up to SKIN_CAP_RADII R; else the one fixed skin (fix hill still stops the run, with an error, before
    a particle could outrun it)."""
    floor = neighbor_skin(plan.config)
    if plan.respa_inner <= 1 or plan.config.run.neighbor_skin != "auto":
        return floor, floor
    return floor, max(floor, SKIN_CAP_RADII * plan.config.physics.reference_radius)


# before each rRESPA chunk (deck and driver alike): the skin fix hill advises for the particles' speeds now
CHUNK_SKIN_COMMAND = "neighbor        $(f_hill[2]:%.17g) bin"


def size_collections(config: Config) -> tuple[float, ...]:
    """Upper particle-diameter bounds (m) of the neighbor collections of a size distribution: factor-2 classes
    of radius from R_min up, the last ending just above 2 R_max (LAMMPS puts an atom in the first collection
    whose bound is at least its diameter)."""
    particles = config.physics.particles
    n_classes = max(1, math.ceil(math.log2(particles.radius_max / particles.radius_min) - 1e-9))
    ratio = (particles.radius_max / particles.radius_min) ** (1.0 / n_classes)
    bounds = [2.0 * particles.radius_min * ratio ** (k + 1) for k in range(n_classes)]
    bounds[-1] = 2.0 * particles.radius_max * (1.0 + 1e-6)
    return tuple(bounds)


def neighbor_commands(config: Config, gravity: bool) -> tuple[str, ...]:
    """``neighbor`` (and ``neigh_modify collection/interval``): one bin grid for identical particles or with
    gravity (the coul/long cutoff, many radii, sets the bins there); ``multi`` binning by size class for a size
    distribution without gravity, so a small particle's stencil spans small neighbours' distances only
    (benchmarks/bench_sizes.py, benchmarks/RESULTS.md)."""
    skin = _fmt(neighbor_skin(config))
    if not config.physics.particles.polydisperse or gravity:
        return (f"neighbor        {skin} bin",)
    bounds = size_collections(config)
    return (f"neighbor        {skin} multi",
            f"neigh_modify    collection/interval {len(bounds)} " + " ".join(_fmt(b) for b in bounds))


DENSEST_PACKING = 0.7405  # equal spheres packed as densely as they can be (fcc; overlaps stay < 1 %)
LAMMPS_NEIGH_ONE = 2000  # LAMMPS's default bound on one atom's neighbors


def neighbor_list_bounds(plan: RunPlan) -> tuple[int, int]:
    """(one, page) of ``neigh_modify``: the most neighbours one particle can have within the longest list cutoff
    (gravity's real-space cutoff, else the contacts', plus the largest skin) when its surroundings are packed as densely as
    spheres can be, never below LAMMPS's default; page = 10 x one. A dense clump at paper stiffness overflowed the
    default 2000 (the c = 0.32 Pa science run at 3.5 orbits)."""
    config = plan.config
    r_min, r_max = config.physics.particles.smallest_radius, config.physics.particles.largest_radius
    reach = max(plan.gravity.cutoff if plan.gravity is not None else 0.0, 3.0 * r_max) + skin_range(plan)[1]
    packed = DENSEST_PACKING * ((reach + r_max) / r_min) ** 3
    one = max(LAMMPS_NEIGH_ONE, int(math.ceil(packed / 100.0)) * 100)
    return one, 10 * one


BALANCE_ORBITS = 1.0 / 250.0  # interval of the load rebalance (10 LAMMPS steps at the paper's stiffness with gravity)


def balance_every(steps, ranks: int) -> int:
    """LAMMPS steps between load rebalances (fix balance), about BALANCE_ORBITS; steps: the run's StepSchedule.
    0 (no fix balance) for one rank: it would force a neighbor rebuild every interval for nothing."""
    if ranks <= 1:
        return 0
    return max(1, round(steps.lammps_steps_per_orbit * BALANCE_ORBITS))


def tilt_rate(config: Config) -> float:
    """d(xy)/dt of the LAMMPS box, m/s: the shear velocity SHEAR_RATE Omega L_x of the radial image."""
    return SHEAR_RATE * config.physics.omega_orbit * config.physics.patch_size[0]


def _path(directory: Path | None, name: str) -> str:
    """A file name for the deck: bare (standalone, relative to the run folder) or in `directory`, quoted."""
    return name if directory is None else f'"{Path(directory) / name}"'


def render_deck(plan: RunPlan, *, standalone: bool, restart_file: str | None = None,
                directory: Path | None = None) -> str:
    """Deck text. standalone=True adds a dump and the run command so `lmp -in in.lmp` does the whole run; the
    driver renders standalone=False, with `directory` (the run folder) naming its files, and runs the same deck in
    chunks. restart_file: a checkpoint name to start from instead of the data file."""
    config, steps = plan.config, plan.schedule
    contact = contact_commands(config, plan.respa_inner, plan.contact)
    pair_style = f"hybrid/overlay {contact.pair_style}"
    pair_coeffs = list(contact.pair_coeffs)
    levels = list(contact.respa_levels)
    kspace: tuple[str, ...] = ()
    hill_keywords = ""
    if plan.gravity is not None:
        pair_style += f" {gravity_pair_substyle(plan.gravity)}"
        pair_coeffs.append("* * coul/long")
        levels.append(2)
        kspace = gravity_commands(plan.gravity)
        hill_keywords = f" {background_keyword(plan.gravity)}"
    if plan.respa_inner > 1:
        run_style = (f"run_style       respa 2 {plan.respa_inner} hybrid {' '.join(map(str, levels))}"
                     + (" kspace 2" if plan.gravity is not None else ""))
        hill_keywords += f" respa {plan.respa_inner}"
    else:
        run_style = "run_style       verlet"
    values = dict(
        version=__version__, omega_orbit=_fmt(config.physics.omega_orbit), lammps_dt=_fmt(steps.lammps_dt),
        contact_dt=_fmt(steps.contact_dt), respa_inner=plan.respa_inner,
        steps_per_orbit=f"{steps.lammps_steps_per_orbit:.6g}", n_particles=config.physics.n_particles,
        restart_file=_path(directory, restart_file) if restart_file else "", data_file=_path(directory, DATA_NAME),
        neighbor_commands=neighbor_commands(config, plan.gravity is not None), neigh_bounds=neighbor_list_bounds(plan), pair_style=pair_style, pair_coeffs=tuple(pair_coeffs),
        gravity_commands=kspace, run_style=run_style, tilt_rate=_fmt(tilt_rate(config)),
        hill_keywords=hill_keywords, skin_keyword=" skin {} {}".format(*map(_fmt, skin_range(plan))),
        chunk_skin_command=CHUNK_SKIN_COMMAND, output_interval=steps.output_every, checkpoint_interval=steps.checkpoint_every,
        checkpoint_pattern=_path(directory, checkpoint_name("*", partial=not standalone)), standalone=standalone,
        dump_file=DUMP_NAME, dump_columns=" ".join(DUMP_COLUMNS), run_steps=steps.n_lammps_steps,
        respa=plan.respa_inner > 1, balance_every=balance_every(steps, config.run.ranks),
        stress_fix=stress_fix_command(plan, contact) if config.run.viscosity else "",
    )
    return _environment().get_template(TEMPLATE_NAME).render(**values)


def write_data_file(path: Path, plan: RunPlan, particles: ParticleState) -> None:
    """LAMMPS data file (atom_style hybrid sphere charge) of `particles`, converted from Hill to LAMMPS axes.

    The box is centred on the patch: X (orbital) in [-L_y/2, L_y/2], Y (radial inward) in [-L_x/2, L_x/2]."""
    config = plan.config
    length_x, length_y = config.physics.patch_size
    height = plan.box_height
    positions = hill_to_lammps(particles.positions)
    velocities = hill_to_lammps(particles.velocities)
    spins = hill_to_lammps(particles.spins)
    # Hill image offset s (radial image at y - s) is LAMMPS tilt xy = -s.
    tilt = (-particles.image_offset + 0.5 * length_y) % length_y - 0.5 * length_y
    positions[:, 2] = (positions[:, 2] + 0.5 * height) % height - 0.5 * height
    densities = particles.masses / sphere_volume(particles.radii)
    charges = particles.masses * (charge_per_mass() if plan.gravity is not None else 0.0)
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
