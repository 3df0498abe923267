"""The granular contact law (contact.law = "granular"): LAMMPS pair granular's sub-models with the paper's
parameters (the law a run record without contact.law reads as: config.RECORD_DEFAULTS); its numbers, LAMMPS words
and styles.

The paper's soft-sphere model (Lu et al. 2018 Eq. 4; Schwartz et al. 2012; Zhang et al. 2017) maps onto
``pair_style granular`` sub-models (hooke + coeff_restitution, linear_history, rolling sds, twisting sds), and its
constant-force cohesion (Eqs. 5-6) onto our plugin pair style ``cohesion/bridge`` (or LAMMPS's native JKR normal
model); the plugin pair style ``ring/contact`` computes the same in one loop (the default kernel). contact.pkdgrav_parts
takes parts of pkdgrav's law one at a time (for attribution). docs/contact_model.md derives every number below.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from ringlmp.config import Config, ConfigError
from ringlmp.model.contacts.commands import ContactCommands, check_respa_inner, coefficient
from ringlmp.model.contacts.dashpot import restitution_damping
from ringlmp.physics.cohesion import binding_energy, bridge_force

# the pkdgrav parts that are rules of the ring/contact kernel (config.KERNEL_RULE_PARTS; the others change numbers
# only): their pair_style keywords
KERNEL_PARTS = {"sliding": "sliding reset", "limit_springs": "limits hold", "history_transfer": "transfer symmetric"}

# Rotational resistance after Zhang et al. 2017 / Jiang et al. 2015: a contact disc of radius beta r carrying the normal
# springs (rolling: second moment 1/4) and the tangential springs (twisting: polar moment 1/2, full-slip limit ~2/3).
# r is the common radius 2 R_eff (= R for equal spheres), the same length the paper's cohesion area
# 4 (beta R_eff)^2 = (2 beta R_eff)^2 is built on; with it the paper's parameters pile at ~30 degrees as the paper
# says (with r = R_eff: ~24 degrees; docs/contact_model.md, "Angle of repose").
COMMON_RADIUS_FACTOR = 2.0  # common radius r = 2 R_eff
ROLLING_STIFFNESS_FACTOR = 0.25  # Zhang et al. 2017: k_R = 1/4 k_N (beta R)^2 (second moment of a contact disc)
ROLLING_DAMPING_FACTOR = 0.25  # C_R = 1/4 C_N (beta R)^2
ROLLING_LIMIT_FACTOR = 0.25  # M_R,max = 1/4 mu_R beta R |F_N|
TWISTING_STIFFNESS_FACTOR = 0.5  # k_T,tw = 1/2 k_T (beta R)^2 (polar moment of a contact disc)
TWISTING_DAMPING_FACTOR = 0.5  # C_T,tw = 1/2 C_T (beta R)^2
TWISTING_LIMIT_FACTOR = 0.65  # M_T,max = 0.65 mu_T beta R |F_N|
TANGENTIAL_STIFFNESS_RATIO = 2.0 / 7.0  # k_t / k_n (paper Sect. 2.3)
TANGENTIAL_MASS_RATIO = 2.0 / 7.0  # m_t / m_eff for the contact point of two uniform spheres
# pkdgrav's parts (contact.pkdgrav_parts): its tangential dashpot from the reduced mass, its rolling limit
# mu_R beta R_eff |F_N| and twisting limit mu_T beta R_eff mu_s |F_N| (docs/contact_model.md)
PKDGRAV_ROLLING_LIMIT_FACTOR = 1.0  # M_R,max = mu_R beta R_eff |F_N|: mu_roll = mu_R beta
PKDGRAV_TWISTING_LIMIT_FACTOR = 1.0  # M_T,max = mu_T beta R_eff mu_s |F_N|

JKR_POISSON = 0.3  # Poisson ratio handed to the JKR model (its stiffness is fixed by matching k_n, below)


@dataclass(frozen=True)
class ContactParameters:
    """Numbers of the contact model for a pair of equal particles (SI units)."""

    k_n: float  # normal spring, kg s^-2
    eta_n: float  # normal dashpot (what damping coeff_restitution produces), kg s^-1
    k_t: float  # tangential spring, kg s^-2
    eta_t: float  # tangential dashpot, kg s^-1
    tangential_damping_ratio: float  # eta_t / eta_n (LAMMPS's x_gamma,t)
    mu_s: float  # sliding friction
    k_roll: float  # LAMMPS rolling spring (acts on R_eff x relative rotation), kg s^-2
    gamma_roll: float  # LAMMPS rolling dashpot, kg s^-1
    mu_roll: float  # LAMMPS rolling limit: |F_roll| <= mu_roll |F_N|, torque = R_eff F_roll
    k_twist: float  # twisting spring, N m rad^-1
    gamma_twist: float  # twisting dashpot, N m s rad^-1
    mu_twist: float  # twisting limit: |M_tw| <= mu_twist |F_N|, m
    cohesion_force: float  # F_C for two equal particles, N (0 without cohesion)
    respa_inner: int  # M; history springs above are already divided by M
    per_pair: "PerPairCoefficients | None" = None  # a size distribution: the R_eff- and m_eff-free coefficients

    @property
    def binding_energy(self) -> float:
        """Depth F_C^2 / (2 k_n) of the constant-force cohesive well, J."""
        return binding_energy(self.cohesion_force, self.k_n)


@dataclass(frozen=True)
class PerPairCoefficients:
    """The rolling damping and the twisting law of a size distribution, per pair i, j (pair ring/contact's
    ``reff`` mode). With eta_n = the pair's normal dashpot (d sqrt(m_eff k_n)) and R_eff its effective radius:

    rolling dashpot g_r = gamma_roll_factor eta_n (LAMMPS form: acts on R_eff w x n, torque R_eff F);
    twisting spring k_tw = k_twist_per_area R_eff^2, dashpot g_tw = gamma_twist_factor eta_n R_eff^2,
    limit mu_tw = mu_twist_per_length R_eff.
    The rolling spring and limit (k_roll, mu_roll) are R_eff-free already and k_twist_per_area is divided by M
    under rRESPA like the other history springs."""

    gamma_roll_factor: float  # 1
    k_twist_per_area: float  # kg s^-2 (N m rad^-1 per m^2 of R_eff^2)
    gamma_twist_factor: float  # 1
    mu_twist_per_length: float  # 1


def contact_parameters(config: Config, respa_inner: int = 1) -> ContactParameters:
    """The contact model's numbers for `config`; history stiffnesses divided by `respa_inner` (see module doc)."""
    check_respa_inner(respa_inner)
    contact = config.physics.contact
    if contact.law != "granular":
        raise ConfigError(f"contact.law = {contact.law!r}: these are the numbers of the law 'granular'")
    parts = contact.pkdgrav_parts
    radius = config.physics.reference_radius  # R; for a size distribution R_max: the numbers below are for the largest pair
    m_eff = config.physics.reduced_mass  # kg, two equal particles
    r_eff = 0.5 * radius  # m
    k_n = config.physics.k_n
    eta_n = restitution_damping(contact.restitution_n, m_eff, k_n)
    k_t = TANGENTIAL_STIFFNESS_RATIO * k_n
    tangential_mass = m_eff if "tangential_damping" in parts else TANGENTIAL_MASS_RATIO * m_eff
    eta_t = restitution_damping(contact.restitution_t, tangential_mass, k_t)
    if eta_n > 0.0:
        ratio = eta_t / eta_n
    elif eta_t == 0.0:
        ratio = 0.0
    else:
        raise ConfigError(f"contact.restitution_t = {contact.restitution_t:g} < 1 needs contact.restitution_n < 1: "
                          "LAMMPS scales tangential damping from normal damping")
    beta = contact.beta
    # LAMMPS's rolling spring acts on R_eff * (relative rotation) and its torque is R_eff * force, so dividing the
    # torque laws (disc radius a = beta * 2 R_eff) by R_eff^2 (stiffness, damping) and R_eff (limit) gives the
    # radius-free LAMMPS coefficients.
    disc = beta * COMMON_RADIUS_FACTOR  # contact disc radius a in units of R_eff
    k_roll = ROLLING_STIFFNESS_FACTOR * disc**2 * k_n
    gamma_roll = ROLLING_DAMPING_FACTOR * disc**2 * eta_n
    mu_roll = ROLLING_LIMIT_FACTOR * disc * contact.mu_r
    if "rolling_limit" in parts:
        mu_roll = PKDGRAV_ROLLING_LIMIT_FACTOR * beta * contact.mu_r
    k_twist = TWISTING_STIFFNESS_FACTOR * k_t * (disc * r_eff) ** 2
    gamma_twist = TWISTING_DAMPING_FACTOR * eta_t * (disc * r_eff) ** 2
    twist_limit_per_length = TWISTING_LIMIT_FACTOR * contact.mu_t * disc  # of R_eff
    if "twisting_limit" in parts:
        twist_limit_per_length = PKDGRAV_TWISTING_LIMIT_FACTOR * contact.mu_t * beta * contact.mu_s
    mu_twist = twist_limit_per_length * r_eff
    cohesion_force = 0.0
    if config.physics.cohesion.model != "none":
        cohesion_force = bridge_force(config.physics.cohesion_strength, beta, radius, radius)
    # Under rRESPA pair granular advances its history springs by the outer timestep at every inner call, so they
    # grow M times too fast; dividing their stiffness by M restores the Verlet forces exactly.
    scale = 1.0 / respa_inner
    per_pair = None
    if config.physics.particles.polydisperse:
        # the torque laws of the module doc with a = beta 2 R_eff, eta_n and eta_t = x_t eta_n of each pair
        per_pair = PerPairCoefficients(
            gamma_roll_factor=ROLLING_DAMPING_FACTOR * disc**2,
            k_twist_per_area=TWISTING_STIFFNESS_FACTOR * k_t * disc**2 * scale,
            gamma_twist_factor=TWISTING_DAMPING_FACTOR * ratio * disc**2,
            mu_twist_per_length=twist_limit_per_length)
    return ContactParameters(k_n=k_n, eta_n=eta_n, k_t=k_t * scale, eta_t=eta_t, tangential_damping_ratio=ratio,
                             mu_s=contact.mu_s, k_roll=k_roll * scale, gamma_roll=gamma_roll, mu_roll=mu_roll,
                             k_twist=k_twist * scale, gamma_twist=gamma_twist, mu_twist=mu_twist,
                             cohesion_force=cohesion_force, respa_inner=respa_inner, per_pair=per_pair)


def jkr_parameters(config: Config) -> tuple[float, float, float, float]:
    """(Young's modulus E in Pa, Poisson ratio, surface energy gamma in J m^-2, viscoelastic damping d in m^-1 s^-1).

    For ``granular jkr E d nu gamma damping viscoelastic``. gamma makes LAMMPS's JKR pull-off force 3 pi gamma R_eff
    equal the paper's F_C. E makes the Hertzian part reach the same peak overlap x_h = v_max sqrt(m_eff / k_n) as the
    Hookean spring at the design speed v_max: (8/15) E* sqrt(R_eff) x_h^(5/2) = m_eff v_max^2 / 2, with
    E* = E / (2 (1 - nu^2)) for two equal materials. d gives viscoelastic damping d m_eff a the Hookean eta_n at the
    contact radius a = sqrt(R_eff x_h) (see docs/contact_model.md for what differs).
    """
    radius = config.physics.particles.radius
    r_eff = 0.5 * radius
    m_eff = 0.5 * config.physics.particle_mass
    f_c = bridge_force(config.physics.cohesion_strength, config.physics.contact.beta, radius, radius)
    gamma = f_c / (3.0 * math.pi * r_eff)
    v_design = config.physics.contact.v_max
    x_peak = v_design * math.sqrt(m_eff / config.physics.k_n)
    e_star = 15.0 * m_eff * v_design**2 / (16.0 * math.sqrt(r_eff) * x_peak**2.5)
    youngs = e_star * 2.0 * (1.0 - JKR_POISSON**2)
    eta_n = restitution_damping(config.physics.contact.restitution_n, m_eff, config.physics.k_n)
    damp = eta_n / (m_eff * math.sqrt(r_eff * x_peak))
    return youngs, JKR_POISSON, gamma, damp


def granular_commands(config: Config, respa_inner: int = 1, parameters: ContactParameters | None = None
                      ) -> ContactCommands:
    """LAMMPS's own ``pair_style granular`` (+ ``cohesion/bridge``) sub-styles and pair_coeff lines for `config`.

    respa_inner: contact steps per LAMMPS step M (1 for Verlet); the history spring stiffnesses are divided by M
    (see contact_parameters). parameters: the plan's numbers, if already made.
    """
    p = parameters or contact_parameters(config, respa_inner)
    if p.per_pair is not None:
        raise ConfigError("a size distribution needs run.contact_kernel = 'fused' or 'auto': pair granular takes "
                          "one pair's rolling damping and twisting law")
    rules = [part for part in config.physics.contact.pkdgrav_parts if part in KERNEL_PARTS]
    if rules:
        raise ConfigError(f"contact.pkdgrav_parts = {list(config.physics.contact.pkdgrav_parts)!r}: pair granular has no rule "
                          f"{rules[0]!r}; use pair ring/contact (run.contact_kernel = 'auto')")
    contact = config.physics.contact
    model = config.physics.cohesion.model
    c = coefficient
    tangential = f"tangential linear_history {c(p.k_t)} {c(p.tangential_damping_ratio)} {c(p.mu_s)}"
    rolling = f"rolling sds {c(p.k_roll)} {c(p.gamma_roll)} {c(p.mu_roll)}"
    twisting = f"twisting sds {c(p.k_twist)} {c(p.gamma_twist)} {c(p.mu_twist)}"
    if model == "jkr":
        youngs, poisson, gamma, damp = jkr_parameters(config)
        normal = f"jkr {c(youngs)} {c(damp)} {c(poisson)} {c(gamma)} damping viscoelastic"
    else:
        normal = f"hooke {c(p.k_n)} {c(contact.restitution_n)} damping coeff_restitution"
    coeffs = [f"* * granular {normal} {tangential} {rolling} {twisting}"]
    styles = ["granular"]
    if model == "bridge":
        styles.append("cohesion/bridge")
        coeffs.append(f"* * cohesion/bridge {c(config.physics.cohesion_strength)} {c(contact.beta)}")
    return ContactCommands(styles=tuple(styles), pair_style=" ".join(styles), pair_coeffs=tuple(coeffs),
                           respa_levels=tuple(1 for _ in styles), requirements=("comm_modify vel yes",),
                           parameters=p)


def fused_commands(config: Config, respa_inner: int = 1, parameters: ContactParameters | None = None
                   ) -> ContactCommands:
    """The same contacts as `granular_commands`, as the one plugin pair style ``ring/contact``.

    ``pair_style ring/contact`` computes hooke + coeff_restitution, linear_history, rolling sds, twisting sds and the
    bridge cohesion of ``granular cohesion/bridge`` in one neighbor loop (plugins/pair_ring_contact.h). Its pair_coeff
    takes the same numbers as the granular line (history springs already divided by `respa_inner`), then c and beta:
    ``* * ring/contact kn e kt xt mu kr gr mur ktw gtw mutw c beta``. Without cohesion c = 0. JKR cohesion has no
    fused form (ConfigError). For a size distribution gr, ktw, gtw and mutw are the per-pair coefficients
    (PerPairCoefficients) and the line ends in ``reff``. The pkdgrav parts that are rules (KERNEL_PARTS) are
    pair_style keywords.
    """
    model = config.physics.cohesion.model
    if model not in ("none", "bridge"):
        raise ConfigError(f"cohesion.model = {model!r}: pair ring/contact has the bridge cohesion only "
                          "(set run.contact_kernel = \"granular\" for 'jkr')")
    p = parameters or contact_parameters(config, respa_inner)
    strength = config.physics.cohesion_strength if model == "bridge" else 0.0
    rolling_damping, twist = p.gamma_roll, (p.k_twist, p.gamma_twist, p.mu_twist)
    if p.per_pair is not None:  # a size distribution: ring/contact scales these with each pair's R_eff, eta_n
        rolling_damping = p.per_pair.gamma_roll_factor
        twist = (p.per_pair.k_twist_per_area, p.per_pair.gamma_twist_factor, p.per_pair.mu_twist_per_length)
    numbers = (p.k_n, config.physics.contact.restitution_n, p.k_t, p.tangential_damping_ratio, p.mu_s, p.k_roll,
               rolling_damping, p.mu_roll, *twist, strength, config.physics.contact.beta)
    coeff = "* * ring/contact " + " ".join(coefficient(value) for value in numbers)
    if p.per_pair is not None:
        coeff += " reff"
    style = " ".join(["ring/contact"] + [KERNEL_PARTS[part] for part in config.physics.contact.pkdgrav_parts
                                         if part in KERNEL_PARTS])
    return ContactCommands(styles=("ring/contact",), pair_style=style, pair_coeffs=(coeff,), respa_levels=(1,),
                           requirements=("comm_modify vel yes",), parameters=p)


def contact_commands(config: Config, respa_inner: int = 1, parameters: ContactParameters | None = None
                     ) -> ContactCommands:
    """The granular law's contacts of a run: ring/contact unless run.contact_kernel = "granular" (or "auto" with
    JKR cohesion, which only pair granular has)."""
    kernel = config.run.contact_kernel
    if kernel == "granular" or (kernel == "auto" and config.physics.cohesion.model == "jkr"):
        return granular_commands(config, respa_inner, parameters)
    return fused_commands(config, respa_inner, parameters)
