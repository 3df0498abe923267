"""The particles a run starts from, in the Hill frame and SI units: a fresh jittered-lattice layer, an H5MD frame, or
a REBOUND shearing-sheet snapshot (a .bin file; ringlmp.io.rebound)."""

from __future__ import annotations

import math
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from ringlmp.config import Config, ConfigError
from ringlmp.io.h5md import Trajectory, TrajectoryError
from ringlmp.physics.hill import shear_velocity_hill, wrap_into_patch
from ringlmp.physics.lattice import ShearLattice
from ringlmp.physics.overlaps import contact_pairs
from ringlmp.physics.ring import particles_surface_density, sphere_mass
from ringlmp.physics.sizes import stratified_radii
from ringlmp.physics.overlaps import MAX_OVERLAP_DIAMETERS

_CLEARANCE = 1.02  # lattice spacing is at least this many particle diameters


@dataclass(frozen=True)
class ParticleState:
    """Particles in the Hill frame: positions (N,3) m, velocities (N,3) m/s (shear included), spins (N,3) rad/s,
    radii (N,) m, masses (N,) kg, and the azimuthal offset of the radial image (m, the box tilt)."""

    positions: np.ndarray
    velocities: np.ndarray
    spins: np.ndarray
    radii: np.ndarray
    masses: np.ndarray
    image_offset: float = 0.0

    @property
    def n_particles(self) -> int:
        return len(self.radii)


def jittered_lattice(config: Config) -> ParticleState:
    """N = config.physics.n_particles non-overlapping spheres at tau_dyn: random sites of a cubic lattice filling the patch
    in a layer `patch.initial_thickness` radii thick, each jittered inside its cell; Keplerian shear plus the
    patch's peculiar velocities (_peculiar_velocities) and spins (_initial_spins)."""
    radius = config.physics.particles.radius
    length_x, length_y = config.physics.patch_size
    thickness = config.physics.patch.initial_thickness * radius
    n_wanted = config.physics.n_particles
    min_spacing = 2.0 * radius * _CLEARANCE
    layers = max(1, int(thickness // min_spacing))  # as many layers as fit: spread the particles vertically
    per_layer = -(-n_wanted // layers)
    spacing = math.sqrt(length_x * length_y / per_layer)
    while int(length_x // spacing) * int(length_y // spacing) < per_layer and spacing >= min_spacing:
        spacing *= 0.995
    counts = (int(length_x // spacing), int(length_y // spacing), layers)
    cell = np.array([length_x / max(counts[0], 1), length_y / max(counts[1], 1), thickness / layers])
    if counts[0] * counts[1] * layers < n_wanted or cell.min() < min_spacing:
        raise ConfigError(f"patch.initial_thickness = {config.physics.patch.initial_thickness:g}: {n_wanted} particles at "
                          f"tau_dyn = {config.physics.patch.tau_dyn:g} do not fit without overlap in a layer that thick; "
                          "raise it")
    rng = np.random.default_rng(config.physics.patch.seed)
    sites = rng.choice(counts[0] * counts[1] * counts[2], size=n_wanted, replace=False)
    index = np.stack(np.unravel_index(sites, counts), axis=1)
    origin = np.array([-0.5 * length_x, -0.5 * length_y, -0.5 * thickness])
    centres = origin + (index + 0.5) * cell
    play = 0.5 * (cell - 2.0 * radius * _CLEARANCE)
    positions = centres + rng.uniform(-1.0, 1.0, size=(n_wanted, 3)) * play
    velocities = shear_velocity_hill(positions, config.physics.omega_orbit) + _peculiar_velocities(config, rng, n_wanted)
    return ParticleState(positions=positions, velocities=velocities, spins=_initial_spins(config, n_wanted),
                         radii=np.full(n_wanted, radius), masses=np.full(n_wanted, config.physics.particle_mass))


def _peculiar_velocities(config: Config, rng: np.random.Generator, n: int) -> np.ndarray:
    """A fresh start's velocities about the Keplerian shear, (n, 3) m/s, independent per Hill axis: Gaussian of
    sigma `patch.velocity_dispersion` * Omega R_ref, or ("uniform", pkdgrav patchic's default) uniform in
    +-`patch.velocity_half_width` * Omega R_ref; R_ref = config.physics.reference_radius (R, or R_max)."""
    patch = config.physics.patch
    omega_r = config.physics.omega_orbit * config.physics.reference_radius
    if patch.velocity_distribution == "uniform":
        half_width = patch.velocity_half_width * omega_r
        return rng.uniform(-half_width, half_width, size=(n, 3))
    return rng.normal(0.0, patch.velocity_dispersion * omega_r, size=(n, 3))


def _initial_spins(config: Config, n: int) -> np.ndarray:
    """A fresh start's spins in the Hill frame, (n, 3) rad/s: zero ("hill"), or zero in the inertial frame
    ("inertial"), which the Hill frame, turning at +Omega z-hat, sees as -Omega z-hat."""
    spins = np.zeros((n, 3))
    if config.physics.patch.initial_spin == "inertial":
        spins[:, 2] = -config.physics.omega_orbit
    return spins


def _tau_tolerance(config: Config) -> float:
    """Largest relative difference between the drawn set's sum(pi R^2) / A and tau_dyn: N rounds to an integer
    (0.5 / N) and stratified sampling puts the sum of R^2 within R_max^2 - R_min^2 of N <R^2>."""
    particles = config.physics.particles
    n = config.physics.n_particles
    spread = (particles.largest_radius**2 - particles.smallest_radius**2) / particles.radius_moment(2)
    return (0.5 + spread) / n


def random_packing(config: Config) -> ParticleState:
    """A size distribution's particles: N radii drawn from dN/dR ~ R^-q (stratified inverse-CDF sampling with the
    config's seed), placed largest first at uniformly random non-overlapping positions (gap >= 2 % of the pair's
    radius sum) in the patch (periodic in x and y) and a layer `patch.initial_thickness` R_max thick; velocities and
    spins as jittered_lattice's, with the velocity widths in units of Omega R_max.

    The drawn optical depth sum(pi R_i^2) / (L_x L_y) is within _tau_tolerance of tau_dyn (checked)."""
    particles = config.physics.particles
    length_x, length_y = config.physics.patch_size
    thickness = config.physics.patch.initial_thickness * config.physics.reference_radius
    n_wanted = config.physics.n_particles
    rng = np.random.default_rng(config.physics.patch.seed)
    radii = np.sort(stratified_radii(n_wanted, particles.radius_min, particles.radius_max, particles.size_index,
                                     rng))[::-1]
    tau_drawn = np.sum(np.pi * radii**2) / (length_x * length_y)
    if abs(tau_drawn / config.physics.patch.tau_dyn - 1.0) > _tau_tolerance(config) * (1 + 1e-9):
        raise AssertionError(f"drawn tau_dyn {tau_drawn} outside the stratified-sampling bound")  # cannot happen
    cell = 2.0 * particles.radius_max * _CLEARANCE
    counts = np.maximum(1, np.floor(np.array([length_x, length_y, thickness]) / cell).astype(int))
    cell_size = np.array([length_x, length_y, thickness]) / counts
    cells: dict[tuple[int, int, int], list[int]] = {}
    positions = np.zeros((n_wanted, 3))
    low = np.array([-0.5 * length_x, -0.5 * length_y, -0.5 * thickness])
    period = np.array([length_x, length_y, 0.0])
    for i, radius in enumerate(radii):
        for _attempt in range(100_000):
            candidate = low + rng.uniform(0.0, 1.0, 3) * np.array([length_x, length_y, thickness - 2 * radius])
            candidate[2] += radius
            home = np.floor((candidate - low) / cell_size).astype(int)
            neighbours = []
            for dx in (-1, 0, 1):
                for dy in (-1, 0, 1):
                    for dz in (-1, 0, 1):
                        key = ((home[0] + dx) % counts[0], (home[1] + dy) % counts[1], home[2] + dz)
                        neighbours.extend(cells.get(key, ()))
            if neighbours:
                separation = positions[neighbours] - candidate
                separation -= np.round(separation / np.where(period > 0, period, 1.0)) * period
                gaps = np.sqrt(np.sum(separation**2, axis=1)) - _CLEARANCE * (radii[neighbours] + radius)
                if np.any(gaps < 0.0):
                    continue
            positions[i] = candidate
            key = (home[0] % counts[0], home[1] % counts[1], min(home[2], counts[2] - 1))
            cells.setdefault(key, []).append(i)
            break
        else:
            raise ConfigError(f"patch.initial_thickness = {config.physics.patch.initial_thickness:g}: particle {i} of "
                              f"{n_wanted} (radius {radius:.3g} m) found no free place; raise it")
    order = rng.permutation(n_wanted)  # no ordering by size in the particle ids
    positions, radii = positions[order], radii[order]
    velocities = shear_velocity_hill(positions, config.physics.omega_orbit) + _peculiar_velocities(config, rng, n_wanted)
    masses = np.asarray(sphere_mass(radii, particles.density), dtype=float)
    return ParticleState(positions=positions, velocities=velocities, spins=_initial_spins(config, n_wanted),
                         radii=radii, masses=masses)


def from_h5md(config: Config, path: str | Path) -> ParticleState:
    """The last frame of an H5MD file (Hill frame, SI, positions relative to the patch centre, with radii), read
    and validated by ringlmp.analysis.Trajectory; masses default to the config's density.

    The file's in-plane box must match the config's patch size (to 1e-6 relative)."""
    path = Path(path)
    if not path.is_file():
        raise ConfigError(f"patch.initial_state = {path}: no such file")
    try:
        trajectory = Trajectory(path, omega_orbit=config.physics.omega_orbit)
        frame = trajectory[len(trajectory) - 1]
    except TrajectoryError as err:
        raise ConfigError(f"patch.initial_state = {err}") from None
    radii = trajectory.radius
    masses = trajectory.mass if trajectory.has_mass else sphere_mass(radii, config.physics.particles.density)
    if not (np.all(np.isfinite(masses)) and np.all(masses > 0)):
        raise ConfigError(f"patch.initial_state = {path}: '/particles/ring/mass' has non-finite or non-positive "
                          "values (allowed: > 0 kg)")
    edges = frame.box_edges_hill
    _check_patch(config, path, edges)
    _check_surface_density(config, path, masses)
    # particles outside the patch (a tiled or hand-made start) move in by lattice vectors with the shear flow of
    # their image, as the shearing sheet's periodicity requires (read_data alone would wrap them without it)
    positions, velocities = wrap_into_patch(frame.positions_hill, frame.velocities_hill, edges, config.physics.omega_orbit)
    _check_overlaps(path, positions, radii, edges)
    return ParticleState(positions=positions, velocities=velocities, spins=frame.angular_velocities_hill,
                         radii=radii, masses=masses, image_offset=float(edges[0, 1]))


def _check_overlaps(path: Path, positions: np.ndarray, radii: np.ndarray, edges: np.ndarray) -> None:
    """ConfigError naming the worst pair if two start particles overlap by more than MAX_OVERLAP_DIAMETERS
    of the smaller diameter (a start a run would stop at as a blow-up)."""
    pairs, overlap = contact_pairs(positions, radii, ShearLattice.from_edges(edges))
    if not len(overlap):
        return
    relative = overlap / (2.0 * np.minimum(radii[pairs[:, 0]], radii[pairs[:, 1]]))
    worst = int(np.argmax(relative))
    if relative[worst] > MAX_OVERLAP_DIAMETERS:
        i, j = pairs[worst]
        raise ConfigError(f"patch.initial_state = {path}: particles {i} and {j} overlap by {overlap[worst]:.3g} m "
                          f"({relative[worst]:.2f} of the smaller diameter; allowed: up to "
                          f"{MAX_OVERLAP_DIAMETERS:g}): {int(np.sum(relative > MAX_OVERLAP_DIAMETERS))} such pairs")


def _check_patch(config: Config, path: Path, edges: np.ndarray) -> None:
    length_x, length_y = config.physics.patch_size
    if not (math.isclose(edges[0, 0], length_x, rel_tol=1e-6) and math.isclose(edges[1, 1], length_y, rel_tol=1e-6)):
        raise ConfigError(f"patch.initial_state = {path}: its patch is {edges[0, 0]:g} m x {edges[1, 1]:g} m but "
                          f"the config's is {length_x:g} m x {length_y:g} m; set patch.size_m to match")


SIGMA_TOLERANCE = 0.02  # largest relative difference of a start file's surface density from the config's (gravity)


def _check_surface_density(config: Config, path: Path, masses: np.ndarray) -> None:
    """With gravity, the config's Sigma = tau_dyn (4/3) rho <R^3>/<R^2> sets PPPM's force scale and accuracy and
    rRESPA's step: a start file whose particles' Sigma = sum(m) / (L_x L_y) differs by more than SIGMA_TOLERANCE
    would run with gravity tuned for another patch. ConfigError naming patch.tau_dyn and the value to set."""
    if not config.physics.gravity.enabled:
        return
    length_x, length_y = config.physics.patch_size
    sigma_file = particles_surface_density(masses, length_x * length_y)
    ratio = sigma_file / config.physics.surface_density
    if abs(ratio - 1.0) > SIGMA_TOLERANCE:
        raise ConfigError(f"patch.initial_state = {path}: its particles' surface density is {sigma_file:.4g} kg m^-2 "
                          f"but the config's patch.tau_dyn = {config.physics.patch.tau_dyn:g} makes {config.physics.surface_density:.4g} "
                          f"(gravity is set from it); set patch.tau_dyn = {config.physics.patch.tau_dyn * ratio:.4g} (allowed: "
                          f"within {SIGMA_TOLERANCE:.0%} of the file's)")


def particle_count(config: Config) -> int:
    """N of a fresh run of `config`: its start file's particles if it has one, else config.physics.n_particles."""
    if config.physics.patch.initial_state is None:
        return config.physics.n_particles
    return len(initial_particles(config).radii)


def from_rebound(config: Config, path: str | Path) -> ParticleState:
    """The last snapshot of a REBOUND shearing-sheet file (Simulationarchive or save_to_file; SI units), converted
    to the Hill frame by ringlmp.io.rebound. Its OMEGA must be the config's (to 1e-6 relative: a REBOUND run in
    other units fails here) and its patch the config's; spins from the side file of an archive ringlmp wrote
    (ringlmp.io.rebound.spins_path), else zero (REBOUND particles do not spin)."""
    from ringlmp.io import rebound
    path = Path(path)
    try:
        frame = rebound.read(path)
    except rebound.ReboundError as err:
        raise ConfigError(f"patch.initial_state = {err}") from None
    if not math.isclose(frame.omega_orbit, config.physics.omega_orbit, rel_tol=1e-6):
        raise ConfigError(f"patch.initial_state = {path}: its OMEGA = {frame.omega_orbit:.6g} s-1 but the config's "
                          f"Omega is {config.physics.omega_orbit:.6g} s-1 (planet.gm, planet.orbit_radius; REBOUND file in "
                          "SI units?)")
    _check_patch(config, path, frame.box_edges)
    _check_surface_density(config, path, frame.masses)
    return ParticleState(positions=frame.positions, velocities=frame.velocities, spins=frame.spins,
                         radii=frame.radii, masses=frame.masses, image_offset=frame.image_offset)


def check_initial_state(config: Config) -> None:
    """Raise ConfigError if patch.initial_state is set and its file is missing, unreadable or of another patch
    (or, for REBOUND, another Omega): what a fresh run would find only when it starts. A resume does not read it."""
    if config.physics.patch.initial_state is not None:
        initial_particles(config)


def initial_particles(config: Config) -> ParticleState:
    """The starting particles of a fresh run of `config`."""
    if config.physics.patch.initial_state is not None:
        from ringlmp.io.rebound import is_rebound_file
        if is_rebound_file(config.physics.patch.initial_state):
            return from_rebound(config, config.physics.patch.initial_state)
        return from_h5md(config, config.physics.patch.initial_state)
    if config.physics.particles.polydisperse:
        return random_packing(config)
    return jittered_lattice(config)
