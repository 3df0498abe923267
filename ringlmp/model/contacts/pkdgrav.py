"""The pkdgrav contact law (contact.law = "pkdgrav", the default): pkdgrav's soft-sphere DEM (DoDEM in its
smoothfcn.c, the code family of the paper's runs) in the plugin pair style ``ring/contact pkdgrav``; its numbers,
LAMMPS words and styles.

pkdgrav takes the paper's own parameters (k_n, k_t, eps_n, eps_t, mu_s, mu_r, mu_t, beta, c) and derives every
coefficient per pair from the pair's reduced mass and radius; the kernel does the same, so any sizes work.
docs/contact_model.md maps the paper's equations to pkdgrav's lines and to the kernel.
"""

from __future__ import annotations

from dataclasses import dataclass

from ringlmp.config import Config, ConfigError
from ringlmp.model.contacts.commands import ContactCommands, check_respa_inner, coefficient
from ringlmp.model.contacts.dashpot import restitution_damping
from ringlmp.physics.cohesion import binding_energy

TANGENTIAL_STIFFNESS_RATIO = 2.0 / 7.0  # k_t / k_n (paper Sect. 2.3)


@dataclass(frozen=True)
class PkdgravParameters:
    """pkdgrav's contact parameters (SI) and, for a pair of equal particles (the largest of a size distribution),
    the forces they give."""

    k_n: float  # normal spring, kg s^-2
    k_t: float  # tangential spring, kg s^-2
    restitution_n: float
    restitution_t: float
    mu_s: float  # sliding friction
    mu_r: float  # rolling friction: M_R,max = mu_r beta R_eff |F_N|
    mu_t: float  # twisting friction: M_T,max = mu_t beta R_eff mu_s |F_N|
    beta: float  # shape parameter
    cohesion_strength: float  # c, Pa (0 without cohesion)
    respa_inner: int  # contact steps per LAMMPS step (the kernel divides the LAMMPS step by it)
    eta_n: float  # normal dashpot of the equal pair, kg s^-1
    eta_t: float  # tangential dashpot of the equal pair (from its reduced mass, as pkdgrav), kg s^-1
    cohesion_force: float  # F_C = c 4 (beta R_eff)^2 of the equal pair, N

    @property
    def binding_energy(self) -> float:
        """Depth F_C^2 / (2 k_n) of the constant-force cohesive well, J."""
        return binding_energy(self.cohesion_force, self.k_n)


def contact_parameters(config: Config, respa_inner: int = 1) -> PkdgravParameters:
    """pkdgrav's parameters for `config` (k_t = 2/7 k_n; c softened with the springs, Config.cohesion_strength)."""
    check_respa_inner(respa_inner)
    contact = config.physics.contact
    if contact.law != "pkdgrav":
        raise ConfigError(f"contact.law = {contact.law!r}: these are the numbers of the law 'pkdgrav'")
    k_n = config.physics.k_n
    k_t = TANGENTIAL_STIFFNESS_RATIO * k_n
    m_eff = config.physics.reduced_mass
    strength = config.physics.cohesion_strength if config.physics.cohesion.model == "bridge" else 0.0
    return PkdgravParameters(
        k_n=k_n, k_t=k_t, restitution_n=contact.restitution_n, restitution_t=contact.restitution_t,
        mu_s=contact.mu_s, mu_r=contact.mu_r, mu_t=contact.mu_t, beta=contact.beta, cohesion_strength=strength,
        respa_inner=respa_inner, eta_n=restitution_damping(contact.restitution_n, m_eff, k_n),
        eta_t=restitution_damping(contact.restitution_t, m_eff, k_t), cohesion_force=config.physics.cohesion_force)


def contact_commands(config: Config, respa_inner: int = 1, parameters: PkdgravParameters | None = None
                     ) -> ContactCommands:
    """``pair_style ring/contact pkdgrav [inner M]`` and ``pair_coeff * * ring/contact kn kt en et mu_s mu_r mu_t
    beta c`` (Config refuses run.contact_kernel = 'granular' with this law: LAMMPS's pair granular cannot compute
    it)."""
    p = parameters or contact_parameters(config, respa_inner)
    numbers = (p.k_n, p.k_t, p.restitution_n, p.restitution_t, p.mu_s, p.mu_r, p.mu_t, p.beta, p.cohesion_strength)
    style = "ring/contact pkdgrav" + (f" inner {p.respa_inner}" if p.respa_inner > 1 else "")
    coeff = "* * ring/contact " + " ".join(coefficient(value) for value in numbers)
    return ContactCommands(styles=("ring/contact",), pair_style=style, pair_coeffs=(coeff,), respa_levels=(1,),
                           requirements=("comm_modify vel yes",), parameters=p)
