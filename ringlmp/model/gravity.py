"""Self-gravity of a ring patch from LAMMPS's PPPM: parameter choice, error estimates and deck commands.

Gravity is Coulomb with the sign flipped (``dielectric -1.0``) and charges q_i = m_i sqrt(G / qqr2e). PPPM's own
tuning cannot be used (a negative dielectric makes its error estimates negative, DESIGN.md §4), so this module
chooses g_ewald, the mesh, the real-space cutoff and the assignment order itself, from error estimates adapted to a
thin self-gravitating sheet, and hands LAMMPS fixed values with ``kspace_modify gewald G mesh nx ny nz order P``.

Accuracy convention
-------------------
``[gravity] accuracy`` is the rms force error per particle divided by the reference force

.. math:: F_\\mathrm{ref} = 2 \\pi G \\sigma m,

the force of the sheet's own mean field on one particle (the vertical pull at the layer's surface; the in-plane
force of a density wave of relative amplitude 1). It depends only on sigma and m, not on N or the box, and it is
the force scale of everything gravity does in the paper (Toomre wakes, vertical confinement). For the default patch
(tau 1.4, R 1 m, rho 1000 kg m^-3) F_ref = 3.3e-3 N, 11x the pull of two touching particles, G m^2 / (2R)^2.
Close pairs (r < rc) are summed exactly in real space, so the error is a smooth-field error and F_ref is the
natural scale for it. LAMMPS's "relative" accuracy (relative to two unit charges 1 Angstrom apart, 2.3e-8 N in
units si) means nothing here; the number given to ``kspace_style pppm`` is only logged.

Error budget (all relative to F_ref, added in quadrature):

* real space (erfc cut at rc), for random positions in a thin sheet of N_A = N / A particles per m^2:
  eps_r = exp(-g^2 rc^2) / (pi rc sqrt(2 N_A))   (the 2-d analogue of Kolafa & Perram's estimate; derivation in
  docs/gravity.md)
* k space, ik differentiation (Hockney & Eastwood; Deserno & Holm 1998 as coded in LAMMPS's estimate_ik_error), per
  mesh direction with spacing h: eps_d = (G m^2 / F_ref) (h g)^P sqrt(n_eff g sqrt(2 pi) sum_m a_m^(P) (h g)^2m),
  with the sheet's effective number density n_eff = N_A min(SHEET_DENSITY_FACTOR g, 1 / (2R)). That estimate
  assumes errors of random pairs add incoherently; a sheet's mean vertical field is coherent (every particle's
  error from the z mesh has the same pattern), and measured against direct summation it dominates. Its estimate,
  calibrated on layers 0 - 14 R thick (docs/gravity.md), is eps_coh = VERTICAL_COHERENT_FACTOR (h_z g)^P
  sqrt(sum_m a_m (h_z g)^2m). Then eps_k = sqrt(mean_d eps_d^2 + eps_coh^2);
* z images: the box is z-periodic; a density mode of wavenumber k >= 2 pi / L_max and relative amplitude A sees its
  images at multiples of L_z: eps_img = 2 A q / (1 - q), q = exp(-2 pi L_z / L_max), A = IMAGE_MODE_AMPLITUDE.

The uniform part of the sheet is exact in every L_z once fix hill's ``background G_eff`` keyword removes the
neutralising background's vertical field, f_z,i += -(4 pi G m_i M / V)(z_i - z_cm). The same linear term also
restores the coherent vertical part of the real-space cut: the erfc pair forces a thin layer loses beyond rc pull
every particle toward the layer's centre with 2 pi G m_i (M / A)(z_i - z_cm) erfc(g rc) / rc (for |dz| << rc), the
largest error of all against direct summation when left in (8e-4 of F_ref for a 6 R layer at g rc = 2;
docs/gravity.md, "Error model"). Both go into one coefficient: G_eff = G (1 + L_z erfc(g rc) / (2 rc)), see
PPPMSettings.background_gravity.
"""

from __future__ import annotations

import collections
import dataclasses
import math
from dataclasses import dataclass

from ringlmp.config import Config, ConfigError
from ringlmp.physics.constants import COULOMB_QQR2E_SI, G

NEIGHBOR_SKIN_RADII = 0.5  # neighbor skin in particle radii (best of 0.5-2 R with shear-aware rebuilds, docs/performance.md); the deck's, which the cost model's lists and ghosts include

# ik-differentiation error coefficients a_m^(P) of Deserno & Holm, J. Chem. Phys. 109, 7698 (1998), Table I
# (the same numbers LAMMPS tabulates); index [P][m], m = 0 .. P-1.
_IK_ERROR_COEFFS = {
    2: (1.0 / 50.0, 5.0 / 294.0),
    3: (1.0 / 588.0, 7.0 / 1440.0, 21.0 / 3872.0),
    4: (1.0 / 4320.0, 3.0 / 1936.0, 7601.0 / 2271360.0, 143.0 / 28800.0),
    5: (1.0 / 23232.0, 7601.0 / 13628160.0, 143.0 / 69120.0, 517231.0 / 106536960.0, 106640677.0 / 11737571328.0),
    6: (691.0 / 68140800.0, 13.0 / 57600.0, 47021.0 / 35512320.0, 9694607.0 / 2095994880.0,
        733191589.0 / 59609088000.0, 326190917.0 / 11700633600.0),
    7: (1.0 / 345600.0, 3617.0 / 35512320.0, 745739.0 / 838397952.0, 56399353.0 / 12773376000.0,
        25091609.0 / 1560084480.0, 1755948832039.0 / 36229939200000.0, 4887769399.0 / 37838389248.0),
}
ORDERS = tuple(sorted(_IK_ERROR_COEFFS))

VERTICAL_COHERENT_FACTOR = 0.2  # eps_coh prefactor; measured 0.01-0.17 (docs/gravity.md)
SHEET_DENSITY_FACTOR = 1.0  # n_eff = N_A * factor * g_ewald for a sheet thinner than 1/g (calibrated, docs/gravity.md)
IMAGE_MODE_AMPLITUDE = 0.5  # assumed relative amplitude delta sigma / sigma of the box-scale density mode
IMAGE_SHARE = 1.0 / 3.0  # fraction of the accuracy given to z images when the box height is derived
MAX_FFT_POINTS = 2**27  # refuse meshes above this (about 2 GB of FFT work arrays)

# Cost model, microseconds on one core (fit in benchmarks/bench_gravity.py, docs/gravity.md): per pair in the
# coul/long neighbour list (half list, rc + skin), per particle per stencil point (make_rho + fieldforce), per mesh
# point per FFT (times log2 of the mesh size; ik PPPM does 4 FFTs per step) and per mesh point for the Green's
# function that fix deform makes PPPM recompute every (outer) step; and per extra ghost atom (the shell the gravity
# cutoff adds beyond the contacts' one) per inner step, for its forward communication (the decks run newton off,
# so no reverse communication; measured at N = 8000: comm time with a 14.3 m ghost cutoff against the contacts'
# own, 0.58x of the newton-on cost, docs/records/2026-12-14_performance_benchmarks.md).
COST_PER_PAIR = 0.0093
COST_PER_STENCIL_POINT = 0.002
COST_PER_FFT_POINT_LOG = 0.0035
COST_PER_GREENS_POINT = 0.105
COST_PER_GHOST_STEP = 0.017


def reference_force(config: Config) -> float:
    """F_ref = 2 pi G sigma m, the force scale against which `[gravity] accuracy` is measured, N."""
    return 2.0 * math.pi * G * config.physics.surface_density * config.physics.particle_mass


def particle_charge(mass: float) -> float:
    """Charge that makes LAMMPS's Coulomb law (units si, dielectric -1) Newtonian gravity: m sqrt(G / qqr2e), C.

    mass in kg.
    """
    return mass * math.sqrt(G / COULOMB_QQR2E_SI)


def image_error(box_height: float, side_max: float, amplitude: float = IMAGE_MODE_AMPLITUDE) -> float:
    """Relative force error from the z images of the box-scale density mode, 2 A q / (1 - q), q = exp(-2 pi L_z / L).

    box_height L_z and side_max L (largest in-plane side) in m; amplitude A = delta sigma / sigma.
    """
    q = math.exp(-2.0 * math.pi * box_height / side_max)
    return 2.0 * amplitude * q / (1.0 - q)


def required_box_height(config: Config) -> float:
    """Smallest L_z (m) whose z-image error is IMAGE_SHARE of `[gravity] accuracy`: L/(2 pi) ln(1 + 2A/eps_img)."""
    side_max = max(config.physics.patch_size)
    eps = IMAGE_SHARE * config.physics.gravity.accuracy
    return side_max / (2.0 * math.pi) * math.log1p(2.0 * IMAGE_MODE_AMPLITUDE / eps)


def required_height_factor(config: Config) -> float:
    """`patch.height_factor` that gives required_box_height (L_z over the largest in-plane side)."""
    return required_box_height(config) / max(config.physics.patch_size)


def real_space_error(g_ewald: float, cutoff: float, number_per_area: float) -> float:
    """Relative rms error of the erfc real-space sum cut at `cutoff`, for a thin random sheet.

    eps_r = exp(-g^2 rc^2) / (pi rc sqrt(2 N_A)); g_ewald in m^-1, cutoff in m, number_per_area N_A in m^-2.
    """
    return math.exp(-(g_ewald * cutoff) ** 2) / (math.pi * cutoff * math.sqrt(2.0 * number_per_area))


def _effective_density(g_ewald: float, number_per_area: float, radius: float) -> float:
    """Number density (m^-3) that stands for a sheet in the 3-d k-space estimate."""
    return number_per_area * min(SHEET_DENSITY_FACTOR * g_ewald, 1.0 / (2.0 * radius))


def _ik_series(hg: float, order: int) -> float:
    return sum(a * hg ** (2 * m) for m, a in enumerate(_IK_ERROR_COEFFS[order]))


def vertical_coherent_error(spacing_z: float, g_ewald: float, order: int) -> float:
    """Relative rms error of the sheet's mean vertical field from a z mesh of spacing `spacing_z` (m), order P."""
    hg = spacing_z * g_ewald
    return VERTICAL_COHERENT_FACTOR * hg**order * math.sqrt(_ik_series(hg, order))


def kspace_error_direction(spacing: float, g_ewald: float, order: int, number_per_area: float, radius: float) -> float:
    """Relative rms k-space error contributed by one mesh direction of spacing `spacing` (m), order P.

    Hockney-Eastwood / Deserno-Holm ik estimate, divided by F_ref = 2 pi G N_A m^2 (G m^2 cancels).
    """
    hg = spacing * g_ewald
    series = _ik_series(hg, order)
    density = _effective_density(g_ewald, number_per_area, radius)
    absolute_over_gm2 = hg**order * math.sqrt(density * g_ewald * math.sqrt(2.0 * math.pi) * series)
    return absolute_over_gm2 / (2.0 * math.pi * number_per_area)


def mesh_spacings(mesh: tuple[int, int, int], box_lammps: tuple[float, float, float]) -> tuple[float, float, float]:
    """Real-space mesh spacings (m) along the three lattice vectors at the largest tilt |xy| = L_X / 2.

    box_lammps = (L_X, L_Y, L_Z) in LAMMPS axes; the tilted vector (xy, L_Y, 0) is longest just before a flip.
    """
    length_x, length_y, length_z = box_lammps
    tilted = math.hypot(length_y, 0.5 * length_x)
    return (length_x / mesh[0], tilted / mesh[1], length_z / mesh[2])


def kspace_error(mesh, box_lammps, g_ewald, order, number_per_area, radius) -> float:
    """Relative rms k-space error sqrt(mean_d eps_d^2 + eps_coh^2) for a mesh (nx, ny, nz)."""
    spacings = mesh_spacings(mesh, box_lammps)
    errors = [kspace_error_direction(h, g_ewald, order, number_per_area, radius) for h in spacings]
    coherent = vertical_coherent_error(spacings[2], g_ewald, order)
    return math.sqrt(sum(e * e for e in errors) / 3.0 + coherent**2)


def _factorable(n: int) -> bool:
    for factor in (2, 3, 5):
        while n % factor == 0:
            n //= factor
    return n == 1


def _next_factorable(n: int) -> int:
    n = max(n, 2)
    while not _factorable(n):
        n += 1
    return n


def _largest_spacing(error_of_spacing, target: float, g_ewald: float) -> float:
    """Largest mesh spacing (m) with error_of_spacing(h) <= target (bisection; the error grows with h)."""
    low, high = 1e-6 / g_ewald, 10.0 / g_ewald
    if error_of_spacing(high) <= target:
        return high
    for _ in range(60):
        mid = math.sqrt(low * high)
        if error_of_spacing(mid) <= target:
            low = mid
        else:
            high = mid
    return low


def box_height(config: Config) -> float:
    """Vertical period L_z of the z-periodic box, m.

    With self-gravity the box is tall (height_factor x the larger in-plane side; "auto": the least height whose
    z-images stay below the force tolerance, required_box_height); without it, 10 initial layer thicknesses hold
    the layer with room to spare (a tall empty box costs neighbor bins)."""
    if config.physics.gravity.enabled:
        if config.physics.patch.height_factor == "auto":
            return required_box_height(config)
        return config.physics.patch.height_factor * max(config.physics.patch_size)
    return 10.0 * config.physics.patch.initial_thickness * config.physics.reference_radius


def box_lammps(config: Config, box_height_: float | None = None) -> tuple[float, float, float]:
    """(L_X, L_Y, L_Z) of the LAMMPS box, m: X = y_hill (orbital side), Y = -x_hill (radial side)."""
    radial, azimuthal = config.physics.patch_size
    return (azimuthal, radial, box_height(config) if box_height_ is None else box_height_)


def extra_ghosts_per_particle(cutoff: float, box: tuple[float, float, float], radius: float) -> float:
    """Ghost atoms per particle that a gravity cutoff (m) adds to the contacts' ghost shell (2R + skin wide)."""
    skin = NEIGHBOR_SKIN_RADII * radius
    area = box[0] * box[1]

    def shell(width):
        return (box[0] + 2.0 * width) * (box[1] + 2.0 * width) / area - 1.0
    return max(0.0, shell(cutoff + skin) - shell(2.0 * radius + skin))


def estimated_cost(cutoff: float, order: int, mesh: tuple[int, int, int], n_particles: int,
                   number_per_area: float, radius: float, box: tuple[float, float, float],
                   inner_steps: int) -> float:
    """Estimated gravity cost per particle per force evaluation, microseconds (see the COST_* constants), when
    one evaluation serves `inner_steps` contact steps (its ghosts are communicated on every one of them)."""
    reach = cutoff + NEIGHBOR_SKIN_RADII * radius
    pairs = 0.5 * math.pi * reach**2 * number_per_area
    points = mesh[0] * mesh[1] * mesh[2]
    per_particle_points = points / n_particles
    return (COST_PER_PAIR * pairs + COST_PER_STENCIL_POINT * order**3
            + per_particle_points * (4.0 * COST_PER_FFT_POINT_LOG * math.log2(points) + COST_PER_GREENS_POINT)
            + COST_PER_GHOST_STEP * inner_steps * extra_ghosts_per_particle(cutoff, box, radius))


@dataclass(frozen=True)
class PPPMSettings:
    """Chosen PPPM gravity parameters for one config, their estimated errors and the LAMMPS commands.

    Lengths in m, g_ewald in m^-1, charge in C, reference_force in N, errors relative to reference_force, cost in
    microseconds per particle per gravity evaluation (cost model, one core).
    """

    g_ewald: float
    mesh: tuple[int, int, int]
    cutoff: float
    order: int
    charge: float
    reference_force: float
    box_height: float
    accuracy: float
    error_real: float
    error_kspace: float
    error_images: float
    estimated_cost: float

    @property
    def error_total(self) -> float:
        """Estimated relative rms force error (real, k-space and image parts in quadrature)."""
        return math.sqrt(self.error_real**2 + self.error_kspace**2 + self.error_images**2)

    @property
    def background_gravity(self) -> float:
        """G_eff (m^3 kg^-1 s^-2) for fix hill's ``background`` keyword: G (1 + L_z erfc(g rc) / (2 rc)).

        4 pi G_eff M / V = 4 pi G M / V (neutralising background) + 2 pi G (M / A) erfc(g rc) / rc (the vertical
        pull of the layer's erfc forces cut off beyond rc), both acting as -coefficient * m_i (z_i - z_cm).
        """
        return G * (1.0 + self.box_height * math.erfc(self.g_ewald * self.cutoff) / (2.0 * self.cutoff))

    def describe(self) -> list[str]:
        """Human-readable lines for the run log."""
        nx, ny, nz = self.mesh
        return [f"gravity PPPM: g_ewald {self.g_ewald:.6g} 1/m, mesh {nx} x {ny} x {nz}, order {self.order}, "
                f"coul/long cutoff {self.cutoff:.4g} m, L_z {self.box_height:.4g} m",
                f"gravity PPPM: estimated rms force error {self.error_total:.3g} of F_ref = 2 pi G sigma m = "
                f"{self.reference_force:.4g} N (real {self.error_real:.2g}, kspace {self.error_kspace:.2g}, "
                f"z images {self.error_images:.2g}; target {self.accuracy:.3g})",
                f"gravity PPPM: charge per particle {self.charge:.6g} C, estimated cost "
                f"{self.estimated_cost:.3g} us per particle per evaluation"]


def settings_for(config: Config, g_ewald: float, mesh: tuple[int, int, int], cutoff: float, order: int,
                 box_height: float | None = None) -> PPPMSettings:
    """PPPMSettings with given parameters (no optimisation), with their estimated errors."""
    if order not in ORDERS:
        raise ConfigError(f"PPPM order = {order!r}: allowed are {', '.join(map(str, ORDERS))}")
    box = box_lammps(config, box_height)
    number_per_area = config.physics.n_particles / (box[0] * box[1])
    radius = config.physics.reference_radius
    return PPPMSettings(
        g_ewald=g_ewald, mesh=tuple(int(n) for n in mesh), cutoff=cutoff, order=order,
        charge=particle_charge(config.physics.particle_mass), reference_force=reference_force(config),
        box_height=box[2], accuracy=config.physics.gravity.accuracy,
        error_real=real_space_error(g_ewald, cutoff, number_per_area),
        error_kspace=kspace_error(mesh, box, g_ewald, order, number_per_area, radius),
        error_images=image_error(box[2], max(box[0], box[1])),
        estimated_cost=estimated_cost(cutoff, order, mesh, config.physics.n_particles, number_per_area, radius, box,
                                      respa_inner_steps(config)))


def choose_pppm(config: Config, box_height: float | None = None, cutoffs=None, orders=ORDERS) -> PPPMSettings:
    """Cheapest (cost model) g_ewald, mesh, cutoff and order whose estimated error meets `[gravity] accuracy`.

    box_height: L_z in m (default config.box_height); cutoffs: candidate real-space cutoffs in m (default a
    geometric series from 3 R to half the smallest box side); orders: candidate PPPM orders. Raises ConfigError if the z images alone exceed the accuracy
    or no mesh below MAX_FFT_POINTS meets it.
    """
    box = box_lammps(config, box_height)
    accuracy = config.physics.gravity.accuracy
    side_max = max(box[0], box[1])
    eps_img = image_error(box[2], side_max)
    if eps_img >= 0.9 * accuracy:
        raise ConfigError(f"patch.height_factor = {box[2] / side_max:.3g}: the z images alone give a relative "
                          f"gravity error {eps_img:.2g}, above 0.9 x gravity.accuracy = {0.9 * accuracy:.2g}; "
                          f"use height_factor >= {required_height_factor(config):.3g}")
    budget = math.sqrt(accuracy**2 - eps_img**2)
    number_per_area = config.physics.n_particles / (box[0] * box[1])
    radius = config.physics.reference_radius
    inner_steps = respa_inner_steps(config)
    longest_cutoff = 0.5 * min(box)
    best = None
    if cutoffs is None:
        cutoffs = []
        cutoff = 3.0 * radius
        while cutoff <= longest_cutoff:
            cutoffs.append(cutoff)
            cutoff *= 1.1
    for cutoff in cutoffs:
        for real_share in (0.2, 0.35, 0.5, 0.65, 0.8):
            eps_real = budget * math.sqrt(real_share)
            eps_k = budget * math.sqrt(1.0 - real_share)
            # exp(-g^2 rc^2) = eps_r pi rc sqrt(2 N_A)
            arg = eps_real * math.pi * cutoff * math.sqrt(2.0 * number_per_area)
            g_ewald = math.sqrt(-math.log(arg)) / cutoff if arg < 1.0 else 1.0 / cutoff
            for order in orders:
                def in_plane(h, order=order, g_ewald=g_ewald):
                    return math.sqrt(2.0 / 3.0) * kspace_error_direction(h, g_ewald, order, number_per_area, radius)

                def vertical(h, order=order, g_ewald=g_ewald):
                    incoherent = kspace_error_direction(h, g_ewald, order, number_per_area, radius)
                    return math.sqrt(incoherent**2 / 3.0 + vertical_coherent_error(h, g_ewald, order) ** 2)

                for plane_share in (0.3, 0.5, 0.7):
                    h_plane = _largest_spacing(in_plane, eps_k * math.sqrt(plane_share), g_ewald)
                    h_z = _largest_spacing(vertical, eps_k * math.sqrt(1.0 - plane_share), g_ewald)
                    # the tilted direction's spacing is hypot(L_Y, L_X / 2) / ny
                    mesh = (_next_factorable(math.ceil(box[0] / h_plane)),
                            _next_factorable(math.ceil(math.hypot(box[1], 0.5 * box[0]) / h_plane)),
                            _next_factorable(math.ceil(box[2] / h_z)))
                    if mesh[0] * mesh[1] * mesh[2] > MAX_FFT_POINTS:
                        continue
                    cost = estimated_cost(cutoff, order, mesh, config.physics.n_particles, number_per_area, radius, box,
                                          inner_steps)
                    if best is None or cost < best[0]:
                        best = (cost, g_ewald, mesh, cutoff, order)
    if best is None:
        raise ConfigError(f"gravity.accuracy = {accuracy:g}: no PPPM mesh below {MAX_FFT_POINTS} points meets it "
                          f"for this patch; relax the accuracy or shrink the patch")
    _, g_ewald, mesh, cutoff, order = best
    return settings_for(config, g_ewald, mesh, cutoff, order, box[2])


KICK_VELOCITY_FRACTION = 0.05  # largest gravity kick per outer step, in units of Omega R
SLOW_TIME_FRACTION = 5.0e-3  # largest outer step, in units of min(1/Omega, 1/sqrt(G rho))
MAX_INNER_STEPS = 256


def respa_inner_steps(config: Config) -> int:
    """Inner (contact + Hill) steps per gravity step M for ``run_style respa 2 M``; `[gravity] respa_inner` if set.

    "auto": the largest M (at most MAX_INNER_STEPS) whose outer step M dt keeps
    (1) the gravity kick per outer step below 5 % of the particle-scale velocity, 2 pi G sigma M dt <= 0.05 Omega R
        (the kick a particle resting in an aggregate receives; the velocity dispersion is >= Omega R, and the
        escape speed of two touching particles is 2.7 Omega R for the default particles), and
    (2) M dt <= 5e-3 min(1/Omega, 1/sqrt(G rho)), the times on which the smooth field changes (tree codes use
        ~1e-2 of the dynamical time for the whole step).
    Gravity's stiffness between touching particles (2 G m^2 / r^3 ~ 3e-4 N/m) is 1e-7 of k_n, so outer steps longer
    than a contact cannot excite the contact springs (no MTS resonance). 1 without gravity. Default particles at
    the paper's stiffness: M = 167 (outer step 12.4 s = 1/2600 orbit). The measured effect of M on the physics is in
    docs/gravity.md and benchmarks/RESULTS.md (rRESPA sweep).
    """
    if not config.physics.gravity.enabled:
        return 1
    if config.physics.gravity.respa_inner != "auto":
        return int(config.physics.gravity.respa_inner)
    dt = config.contact_timestep
    sheet_acceleration = 2.0 * math.pi * G * config.physics.surface_density
    by_kick = KICK_VELOCITY_FRACTION * config.physics.omega_orbit * config.physics.reference_radius / sheet_acceleration
    slow_time = min(1.0 / config.physics.omega_orbit, 1.0 / math.sqrt(G * config.physics.particles.density))
    by_slow_force = SLOW_TIME_FRACTION * slow_time
    return max(1, min(MAX_INNER_STEPS, int(math.floor(min(by_kick, by_slow_force) / dt + 1e-9))))


def charge_per_mass() -> float:
    """C kg^-1 that makes LAMMPS's Coulomb law (units si, dielectric -1) Newtonian gravity: q_i = m_i sqrt(G / qqr2e)."""
    return math.sqrt(G / COULOMB_QQR2E_SI)


PLAN_CACHE_SIZE = 256  # PPPM choices kept (a sweep's statepoints without cohesion)
_plans: collections.OrderedDict = collections.OrderedDict()


def plan_pppm(config: Config, height: float) -> PPPMSettings:
    """choose_pppm for a config with gravity, for a box of height `height` m; remembered per physics without its
    cohesion and per contact timestep, on which alone the choice depends (a cohesion sweep, the paper's 9 values,
    costs one choice; the run control changes nothing)."""
    if not config.physics.gravity.enabled:
        raise ConfigError("gravity.enabled = false: no gravity plan to make")
    key = (dataclasses.replace(config.physics, cohesion=type(config.physics.cohesion)()), config.contact_timestep,
           height)
    if key in _plans:
        _plans.move_to_end(key)
        return _plans[key]
    _plans[key] = choice = choose_pppm(config, height)
    if len(_plans) > PLAN_CACHE_SIZE:
        _plans.popitem(last=False)
    return choice
