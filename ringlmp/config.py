"""The physics of one run (a statepoint, :class:`Physics`) and its run control (:class:`Run`), validated from TOML
into frozen objects; :class:`Config` holds the two.

Every field is checked where it enters: a bad value raises :class:`ConfigError` naming the field, the value and what
is allowed, before any LAMMPS process starts. Derived quantities (Omega, sigma, lambda_c, N, k_n, dt) are computed
properties, never stored; what needs the LAMMPS model (PPPM, rRESPA, the step schedule) is the run plan
(ringlmp.model.plan), built once from a Config.

A relative path in a config (``patch.initial_state``) is relative to the folder of the config file it was read
from; :func:`load` resolves it, so the copy of the config a run folder keeps records the absolute path.
"""

from __future__ import annotations

import dataclasses
import math
import re
import tomllib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ringlmp.io import toml_writer
from ringlmp.physics.cohesion import bridge_force
from ringlmp.physics.constants import B_RING_RADIUS, G, SATURN_GM, SHEAR_RATE
from ringlmp.physics.hill import orbital_frequency
from ringlmp.physics.ring import hill_radius_ratio, mean_sphere_volume, sphere_mass, surface_density, toomre_wavelength
from ringlmp.physics.sizes import radius_moment

COHESION_MODELS = ("none", "bridge", "jkr")
CONTACT_LAWS = ("pkdgrav", "granular")  # pkdgrav's DoDEM (the paper's code), LAMMPS pair granular's sub-models
# parts of pkdgrav's law the granular law can take one at a time (attribution runs; docs/contact_model.md)
PKDGRAV_PARTS = ("sliding", "tangential_damping", "rolling_limit", "twisting_limit", "limit_springs",
                 "history_transfer")
KERNEL_RULE_PARTS = ("sliding", "limit_springs", "history_transfer")  # rules of pair ring/contact, not numbers
CONTACT_KERNELS = ("auto", "fused", "granular")  # the same forces (ring/contact = granular + cohesion/bridge)
# run.launcher's named launchers (the mpich wheel's mpiexec: ranks on this machine; Slurm's srun: any nodes of the
# job); any other value is a site's launcher command, to which ringlmp appends -n RANKS (ringlmp.engine.launcher)
LAUNCHERS = ("mpiexec", "srun")
_LAUNCHER_WORD = re.compile(r"^[A-Za-z0-9_./+@:=,%-]+$")
PACKING_LIMIT_TAU = 10.0  # largest dynamical optical depth accepted (a multi-layer, very dense ring)
MAX_INITIAL_FILLING = 0.3  # largest volume fraction of the initial layer the jittered-lattice placement fills
VELOCITY_DISTRIBUTIONS = ("gaussian", "uniform")  # a fresh start's velocity about the shear, per Hill axis
INITIAL_SPINS = ("hill", "inertial")  # the frame in which a fresh start's spins are zero
STEPS_PER_CONTACT = 30.0  # "auto" timestep: the paper's 30 steps per contact (0.074 s for its k_n)
MIN_STEPS_PER_CONTACT = 10.0  # a given timestep must resolve a contact with at least this many steps
MAX_OVERLAP_RADII = 0.1  # the spring must keep the overlap at the collision speed scale below this many radii
SIZE_INDEX_RANGE = (0.0, 6.0)  # allowed q of dN/dR ~ R^-q (rings: 2.7-3.1; 6 is far steeper than any observed)
SKIN_LIMIT = 50.0  # largest run.neighbor_skin accepted, m
MAX_SIZE_RATIO = 100.0  # largest R_max / R_min (the timestep follows the smallest pair, N grows as (R_max/R_min)^(q-1))
_SAFE_PATH = re.compile(r"^[A-Za-z0-9_./+@:=,~ -]+$")


DEFAULT_CONFIG_PATH = Path(__file__).resolve().parent / "presets" / "default.toml"  # `ringlmp run`'s built-in patch

# Physics fields a run record may lack (one an earlier ringlmp wrote), each with the value that reproduces the physics
# of a record without it: such a record (a run folder's config.toml, a trajectory's /parameters, a campaign's
# statepoint.json) has that value (from_record), and the statepoint id omits the field at that value, so the ids of
# those records stay (ringlmp.model.statepoint; the compatibility code is listed in ringlmp.compatibility).
RECORD_DEFAULTS: dict[tuple[str, str], Any] = {
    ("contact", "law"): "granular",
    ("contact", "pkdgrav_parts"): (),
    ("patch", "velocity_distribution"): "gaussian",
    ("patch", "velocity_half_width"): 2.0 * math.sqrt(3.0),  # Patch's default, the only value 'gaussian' accepts
    ("patch", "initial_spin"): "hill",
}


class ConfigError(ValueError):
    """A config value is missing, of the wrong type or outside its allowed range."""


def _number(where: str, value: Any, low: float | None = None, high: float | None = None,
            low_open: bool = False, high_open: bool = False) -> float:
    """Check that `value` is a finite real number in [low, high] (open ends if asked); return it as float."""
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        raise ConfigError(f"{where} = {value!r}: must be a number")
    value = float(value)
    if not math.isfinite(value):
        raise ConfigError(f"{where} = {value!r}: must be finite")
    lo_txt = "-inf" if low is None else f"{low:g}"
    hi_txt = "inf" if high is None else f"{high:g}"
    allowed = f"{'(' if low_open or low is None else '['}{lo_txt}, {hi_txt}{')' if high_open or high is None else ']'}"
    if low is not None and (value < low or (low_open and value == low)):
        raise ConfigError(f"{where} = {value:g}: allowed range is {allowed}")
    if high is not None and (value > high or (high_open and value == high)):
        raise ConfigError(f"{where} = {value:g}: allowed range is {allowed}")
    return value


def _integer(where: str, value: Any, low: int, high: int | None = None) -> int:
    """Check that `value` is an integer in [low, high]."""
    if isinstance(value, bool) or not isinstance(value, int):
        raise ConfigError(f"{where} = {value!r}: must be an integer")
    if value < low or (high is not None and value > high):
        raise ConfigError(f"{where} = {value}: allowed range is [{low}, {'inf' if high is None else high}]")
    return value


def _choice(where: str, value: Any, choices: tuple[str, ...]) -> str:
    if not isinstance(value, str) or value not in choices:
        raise ConfigError(f"{where} = {value!r}: must be one of {', '.join(repr(c) for c in choices)}")
    return value


def _launcher(where: str, value: Any) -> str:
    """A named launcher (LAUNCHERS) or a site's launcher command of plain words (it is run without a shell)."""
    if value in LAUNCHERS:
        return value
    words = value.split() if isinstance(value, str) else []
    if not words or not all(_LAUNCHER_WORD.match(word) for word in words):
        raise ConfigError(f"{where} = {value!r}: must be 'mpiexec' (the mpich wheel's, ranks on this machine), 'srun' "
                          "(Slurm's, ranks on the job's nodes) or a site's MPI launcher command of plain words, e.g. "
                          "'/opt/mpich/bin/mpiexec -bind-to core' (ringlmp appends -n RANKS)")
    return value


def _auto_or_number(where: str, value: Any, **limits) -> float | str:
    """Either the string "auto" or a number in range."""
    if isinstance(value, str):
        if value != "auto":
            raise ConfigError(f"{where} = {value!r}: must be \"auto\" or a number")
        return value
    return _number(where, value, **limits)


def _pair(where: str, value: Any, low: float) -> tuple[float, float]:
    if not isinstance(value, (list, tuple)) or len(value) != 2:
        raise ConfigError(f"{where} = {value!r}: must be a list of two numbers [radial, azimuthal]")
    return (_number(f"{where}[0]", value[0], low, low_open=True), _number(f"{where}[1]", value[1], low, low_open=True))


def _safe_path(where: str, value: Any) -> str:
    """A file path that may be written into a LAMMPS deck: no newline, $, &, quotes, ; or shell metacharacters."""
    if not isinstance(value, str) or not value or not _SAFE_PATH.match(value):
        raise ConfigError(f"{where} = {value!r}: must be a plain file path (letters, digits, _ . / + @ : = , ~ - "
                          "and spaces only; no newline, $, &, quotes or ;)")
    return value


def _interval(where: str, value: Any) -> int | float:
    """An output cadence: a positive integer number of steps, or a string "X orbits" (returns the float X)."""
    if isinstance(value, str):
        match = re.fullmatch(r"\s*([0-9]*\.?[0-9]+(?:[eE][-+]?[0-9]+)?)\s*orbits?\s*", value)
        if not match or float(match.group(1)) <= 0:
            raise ConfigError(f"{where} = {value!r}: must be a positive number of steps or a string like \"0.05 orbits\"")
        return float(match.group(1))
    return _integer(where, value, 1)


@dataclass(frozen=True)
class Planet:
    """The central planet and the patch's orbit."""

    gm: float = SATURN_GM  # m^3 s^-2
    orbit_radius: float = B_RING_RADIUS  # m

    def __post_init__(self):
        _number("planet.gm", self.gm, 0.0, low_open=True)
        _number("planet.orbit_radius", self.orbit_radius, 0.0, low_open=True)


@dataclass(frozen=True)
class Particles:
    """Ring particles: identical spheres of `radius`, or a power-law size distribution dN/dR ~ R^-q between
    `radius_min` and `radius_max` (q = `size_index`, default 3). The two forms exclude each other; the fields of the
    one not used stay None and are left out of to_dict, so an identical-particle statepoint (and its campaign id)
    hashes as a record without size fields does."""

    radius: float | None = None  # m, identical particles (1.0 if no distribution is given)
    density: float = 1000.0  # kg m^-3
    radius_min: float | None = None  # m, smallest particle of a size distribution
    radius_max: float | None = None  # m, largest particle of a size distribution
    size_index: float | None = None  # q in dN/dR ~ R^-q (3.0 if a distribution is given)

    def __post_init__(self):
        _number("particles.density", self.density, 0.0, 2.0e4, low_open=True)
        given = [name for name in ("radius_min", "radius_max") if getattr(self, name) is not None]
        if not given:
            if self.size_index is not None:
                raise ConfigError(f"particles.size_index = {self.size_index!r} without a size distribution: give "
                                  "particles.radius_min and particles.radius_max, or leave size_index out")
            object.__setattr__(self, "radius", 1.0 if self.radius is None else self.radius)
            _number("particles.radius", self.radius, 0.0, low_open=True)
            return
        if self.radius is not None:
            raise ConfigError(f"particles.radius = {self.radius!r} with particles.{given[0]}: give either radius "
                              "(identical particles) or radius_min and radius_max (a size distribution), not both")
        if len(given) == 1:
            missing = "radius_max" if given == ["radius_min"] else "radius_min"
            raise ConfigError(f"particles.{given[0]} given without particles.{missing}: a size distribution needs "
                              "both")
        _number("particles.radius_min", self.radius_min, 0.0, low_open=True)
        _number("particles.radius_max", self.radius_max, 0.0, low_open=True)
        if not self.radius_min < self.radius_max:
            raise ConfigError(f"particles.radius_min = {self.radius_min:g} >= particles.radius_max = "
                              f"{self.radius_max:g}: the allowed range is radius_min < radius_max (identical "
                              "particles: give particles.radius)")
        _number("particles.radius_max", self.radius_max, low=self.radius_min,
                high=MAX_SIZE_RATIO * self.radius_min)
        object.__setattr__(self, "size_index", 3.0 if self.size_index is None else self.size_index)
        _number("particles.size_index", self.size_index, *SIZE_INDEX_RANGE)

    @property
    def polydisperse(self) -> bool:
        """Whether the particles follow a size distribution (radius_min < radius_max)."""
        return self.radius_min is not None

    @property
    def smallest_radius(self) -> float:
        """R_min (R for identical particles), m."""
        return self.radius_min if self.polydisperse else self.radius

    @property
    def largest_radius(self) -> float:
        """R_max (R for identical particles), m."""
        return self.radius_max if self.polydisperse else self.radius

    def radius_moment(self, order: float) -> float:
        """<R^order> over the number distribution, m^order (R^order for identical particles)."""
        if not self.polydisperse:
            return self.radius**order
        return radius_moment(order, self.radius_min, self.radius_max, self.size_index)


@dataclass(frozen=True)
class Patch:
    """Geometry and initial state of the shearing-sheet patch."""

    tau_dyn: float = 1.4  # dynamical optical depth N pi R^2 / S
    size_lambda: tuple[float, float] | None = (4.0, 4.0)  # [radial, azimuthal] in Toomre wavelengths
    size_m: tuple[float, float] | None = None  # [radial, azimuthal] in m; overrides size_lambda
    height_factor: float | str = "auto"  # with self-gravity: L_z / larger in-plane side, "auto" = just enough
    velocity_dispersion: float = 2.0  # initial Gaussian dispersion per axis, in units of Omega R
    velocity_distribution: str = "gaussian"  # "gaussian" (sigma velocity_dispersion) | "uniform" (in +-half width)
    velocity_half_width: float = 2.0 * math.sqrt(3.0)  # "uniform" only: w per axis, Omega R (rms w/sqrt(3) = 2)
    initial_spin: str = "hill"  # zero spin in the "hill" frame, or in the "inertial" one (-Omega z-hat in Hill)
    initial_thickness: float = 10.0  # initial layer full thickness, in particle radii
    seed: int = 1
    initial_state: str | None = None  # H5MD file whose last frame is the starting state

    def __post_init__(self):
        _number("patch.tau_dyn", self.tau_dyn, 0.0, PACKING_LIMIT_TAU, low_open=True)
        if self.size_lambda is not None:  # a tuple even when size_m overrides it: the config is hashed
            object.__setattr__(self, "size_lambda", _pair("patch.size_lambda", self.size_lambda, 0.0))
        if self.size_m is not None:
            object.__setattr__(self, "size_m", _pair("patch.size_m", self.size_m, 0.0))
        elif self.size_lambda is None:
            raise ConfigError("patch: one of size_lambda or size_m must be given")
        _auto_or_number("patch.height_factor", self.height_factor, low=0.2, high=20.0)
        _number("patch.velocity_dispersion", self.velocity_dispersion, 0.0, 1.0e3)
        _choice("patch.velocity_distribution", self.velocity_distribution, VELOCITY_DISTRIBUTIONS)
        _number("patch.velocity_half_width", self.velocity_half_width, 0.0, 1.0e3)
        self._check_velocity_width_applies()
        _choice("patch.initial_spin", self.initial_spin, INITIAL_SPINS)
        _number("patch.initial_thickness", self.initial_thickness, 2.0, 1.0e4)
        _integer("patch.seed", self.seed, 0, 2**31 - 1)
        if self.initial_state is not None:
            _safe_path("patch.initial_state", self.initial_state)

    def _check_velocity_width_applies(self) -> None:
        """Each distribution has its own width field; the other one, given at a value of its own, would be
        silently ignored: ConfigError naming it (the class attributes hold the field defaults). The defaults are
        therefore fixed: every recorded config carries both fields, and a changed default would reject it."""
        if self.velocity_distribution == "gaussian" and self.velocity_half_width != Patch.velocity_half_width:
            raise ConfigError(f"patch.velocity_half_width = {self.velocity_half_width:g} with "
                              "patch.velocity_distribution = 'gaussian': it applies to 'uniform' only (the Gaussian's "
                              "width is patch.velocity_dispersion)")
        if self.velocity_distribution == "uniform" and self.velocity_dispersion != Patch.velocity_dispersion:
            raise ConfigError(f"patch.velocity_dispersion = {self.velocity_dispersion:g} with "
                              "patch.velocity_distribution = 'uniform': it applies to 'gaussian' only (the uniform "
                              "draw's width is patch.velocity_half_width)")


@dataclass(frozen=True)
class Contact:
    """Soft-sphere contact parameters (paper Eq. 4, Schwartz et al. 2012, Zhang et al. 2017)."""

    k_n: float | str = "auto"  # normal spring, kg s^-2, or "auto" = m (v_max / x_max)^2 (Eq. 7)
    v_max: float = 0.01  # m s^-1, largest expected impact speed for k_n = "auto"
    x_max: float = 0.01  # largest allowed overlap for k_n = "auto", in particle radii
    restitution_n: float = 0.8
    restitution_t: float = 0.8
    mu_s: float = 1.0  # static (sliding) friction
    mu_r: float = 1.05  # rolling friction
    mu_t: float = 1.3  # twisting friction
    beta: float = 0.5  # shape parameter
    softening: float = 1.0  # k_n divided by softening^2 (dt auto grows by softening); cohesion rescaled, see below
    law: str = "pkdgrav"  # "pkdgrav" (DoDEM, the paper's code) or "granular" (LAMMPS pair granular's sub-models)
    pkdgrav_parts: tuple[str, ...] = ()  # law "granular" only: the parts of pkdgrav's law it takes (PKDGRAV_PARTS)

    def __post_init__(self):
        _choice("contact.law", self.law, CONTACT_LAWS)
        if not isinstance(self.pkdgrav_parts, (list, tuple)) or not all(isinstance(p, str) for p in self.pkdgrav_parts):
            raise ConfigError(f"contact.pkdgrav_parts = {self.pkdgrav_parts!r}: must be a list of names from "
                              f"{', '.join(repr(p) for p in PKDGRAV_PARTS)}")
        for part in self.pkdgrav_parts:
            _choice("contact.pkdgrav_parts[]", part, PKDGRAV_PARTS)
        if self.pkdgrav_parts and self.law != "granular":
            raise ConfigError(f"contact.pkdgrav_parts = {list(self.pkdgrav_parts)!r} with contact.law = {self.law!r}: "
                              "the parts apply to law 'granular' only (the pkdgrav law has all of them)")
        # canonical: each part once, in PKDGRAV_PARTS order (the config is hashed)
        object.__setattr__(self, "pkdgrav_parts", tuple(p for p in PKDGRAV_PARTS if p in self.pkdgrav_parts))
        _auto_or_number("contact.k_n", self.k_n, low=0.0, low_open=True)
        _number("contact.v_max", self.v_max, 0.0, low_open=True)
        _number("contact.x_max", self.x_max, 0.0, 0.5, low_open=True)
        _number("contact.restitution_n", self.restitution_n, 0.0, 1.0, low_open=True)
        _number("contact.restitution_t", self.restitution_t, 0.0, 1.0, low_open=True)
        for name in ("mu_s", "mu_r", "mu_t"):
            _number(f"contact.{name}", getattr(self, name), 0.0)
        _number("contact.beta", self.beta, 0.0, 1.0, low_open=True)
        _number("contact.softening", self.softening, 1.0, 100.0)


@dataclass(frozen=True)
class Cohesion:
    """Inter-particle cohesion (paper Eqs. 5-6)."""

    model: str = "none"  # "none" | "bridge" | "jkr"
    strength: float = 0.0  # cohesive tensile strength c, Pa

    def __post_init__(self):
        _choice("cohesion.model", self.model, COHESION_MODELS)
        _number("cohesion.strength", self.strength, 0.0, 1.0e6)


@dataclass(frozen=True)
class Gravity:
    """Self-gravity from PPPM."""

    enabled: bool = True
    accuracy: float = 1.0e-3  # relative rms force error
    respa_inner: int | str = "auto"  # inner (contact) steps per gravity step, or "auto"; 1 = plain Verlet

    def __post_init__(self):
        if not isinstance(self.enabled, bool):
            raise ConfigError(f"gravity.enabled = {self.enabled!r}: must be true or false")
        _number("gravity.accuracy", self.accuracy, 1.0e-6, 0.1)
        if self.respa_inner != "auto":
            _integer("gravity.respa_inner", self.respa_inner, 1, 1024)


@dataclass(frozen=True)
class Run:
    """Run control: how long, how often to write; not part of the physics."""

    orbits: float = 1.0
    timestep: float | str = "auto"  # s, or "auto" = contact duration / 30
    output_interval: int | float = 0.05  # steps (int) or orbits (float, from "X orbits")
    checkpoint_interval: int | float = 0.25  # steps (int) or orbits (float)
    ranks: int = 1
    launcher: str = "mpiexec"  # starts the ranks of a run with ranks > 1: "mpiexec", "srun" or a site command
    contact_kernel: str = "auto"  # "fused" (pair ring/contact), "granular" (granular + cohesion/bridge), "auto"
    viscosity: bool = True  # interval-averaged pressure tensor parts and viscosities in every frame (fix ring/stress)
    # orbits after the kinetic energy's detected equilibrium start at which the run ends early; false: run.orbits
    stop_after_equilibrium: float | bool = False
    # neighbour skin, m (fixed), or "auto": 0.5 R, under rRESPA following the layer up to 4 R (a particle may move at
    # most half the skin off the flow within one gravity step; engine.deck.skin_range)
    neighbor_skin: float | str = "auto"

    def __post_init__(self):
        _number("run.orbits", self.orbits, 0.0, 1.0e4, low_open=True)
        _auto_or_number("run.timestep", self.timestep, low=0.0, low_open=True)
        for name in ("output_interval", "checkpoint_interval"):
            value = getattr(self, name)
            if isinstance(value, float):  # already parsed orbits
                _number(f"run.{name}", value, 0.0, low_open=True)
            else:
                object.__setattr__(self, name, _interval(f"run.{name}", value))
        _integer("run.ranks", self.ranks, 1, 1024)
        _launcher("run.launcher", self.launcher)
        _choice("run.contact_kernel", self.contact_kernel, CONTACT_KERNELS)
        if not isinstance(self.viscosity, bool):
            raise ConfigError(f"run.viscosity = {self.viscosity!r}: must be true or false")
        if self.stop_after_equilibrium is not False:
            if self.stop_after_equilibrium is True:
                raise ConfigError("run.stop_after_equilibrium = true: must be false or a number of orbits in [0, 1e4]")
            object.__setattr__(self, "stop_after_equilibrium",
                               _number("run.stop_after_equilibrium", self.stop_after_equilibrium, 0.0, 1.0e4))
        object.__setattr__(self, "neighbor_skin",
                           _auto_or_number("run.neighbor_skin", self.neighbor_skin, low=0.0, high=SKIN_LIMIT,
                                           low_open=True))


PHYSICS_SECTIONS = {"planet": Planet, "particles": Particles, "patch": Patch, "contact": Contact,
                    "cohesion": Cohesion, "gravity": Gravity}
_SECTIONS = {**PHYSICS_SECTIONS, "run": Run}


@dataclass(frozen=True)
class Physics:
    """A statepoint: everything that defines a run's physics (all sections but [run])."""

    planet: Planet = field(default_factory=Planet)
    particles: Particles = field(default_factory=Particles)
    patch: Patch = field(default_factory=Patch)
    contact: Contact = field(default_factory=Contact)
    cohesion: Cohesion = field(default_factory=Cohesion)
    gravity: Gravity = field(default_factory=Gravity)

    def __post_init__(self):
        if self.cohesion.model == "none" and self.cohesion.strength != 0.0:
            raise ConfigError(f"cohesion.strength = {self.cohesion.strength:g} with cohesion.model = 'none': "
                              "choose model 'bridge' or 'jkr', or set strength = 0")
        if self.contact.law == "pkdgrav" and self.cohesion.model == "jkr":
            raise ConfigError("cohesion.model = 'jkr' with contact.law = 'pkdgrav': pkdgrav's law has the paper's "
                              "bridge cohesion only; use cohesion.model = 'bridge' (or contact.law = 'granular')")
        if self.particles.polydisperse and self.cohesion.model == "jkr":
            raise ConfigError("cohesion.model = 'jkr' with a size distribution (particles.radius_min/radius_max): "
                              "the JKR path (pair granular) has the rolling and twisting laws of one pair only; use "
                              "'bridge'")
        lx, ly = self.patch_size
        if min(lx, ly) < 8.0 * self.reference_radius:
            raise ConfigError(f"patch size {lx:g} m x {ly:g} m: each side must be at least 8 particle radii "
                              f"({8 * self.reference_radius:g} m)")
        if self.n_particles < 2:
            raise ConfigError(f"patch holds {self.n_particles} particles at tau_dyn = {self.patch.tau_dyn:g}: "
                              "needs at least 2 (enlarge the patch)")
        filling = 4.0 * self.patch.tau_dyn * self._volume_radius_ratio / (3.0 * self.patch.initial_thickness)
        if filling > MAX_INITIAL_FILLING and self.patch.initial_state is None:
            raise ConfigError(f"patch.tau_dyn = {self.patch.tau_dyn:g} cannot be packed without overlap into an initial "
                              f"layer of patch.initial_thickness = {self.patch.initial_thickness:g} radii (volume "
                              f"fraction {filling:.2f} > {MAX_INITIAL_FILLING}); raise initial_thickness to at least "
                              f"{4.0 * self.patch.tau_dyn * self._volume_radius_ratio / (3.0 * MAX_INITIAL_FILLING):.3g}")
        if self.n_particles > 5_000_000:
            raise ConfigError(f"patch holds {self.n_particles} particles: at most 5,000,000 are allowed")
        overlap = self.collision_speed_scale * math.sqrt(self.reduced_mass / self.k_n)
        if overlap > MAX_OVERLAP_RADII * self.reference_radius:
            k_min = self.reduced_mass * (self.collision_speed_scale / (MAX_OVERLAP_RADII * self.reference_radius)) ** 2
            raise ConfigError(f"contact.k_n = {self.k_n:.3g} kg s^-2 (contact.softening = {self.contact.softening:g} "
                              f"applied): particles colliding at {self.collision_speed_scale:.3g} m/s would overlap by "
                              f"{overlap:.3g} m, more than {MAX_OVERLAP_RADII:g} radii; the allowed range is k_n >= "
                              f"{k_min:.3g} kg s^-2 after softening")

    @property
    def omega_orbit(self) -> float:
        """Keplerian orbital frequency Omega = sqrt(GM/r^3), s^-1."""
        return orbital_frequency(self.planet.gm, self.planet.orbit_radius)

    @property
    def orbital_period(self) -> float:
        """2 pi / Omega, s."""
        return 2.0 * math.pi / self.omega_orbit

    @property
    def reference_radius(self) -> float:
        """The radius in which the config's "in radii" fields count (patch.initial_thickness, contact.x_max,
        patch.velocity_dispersion in Omega R, the neighbor skin, the 8-radii patch minimum), m: R, or R_max for a
        size distribution (the largest particle sets packing, overlap and collision scales)."""
        return self.particles.largest_radius

    @property
    def _volume_radius_ratio(self) -> float:
        """<R^3> / (<R^2> R_ref): 1 for identical particles."""
        if not self.particles.polydisperse:
            return 1.0
        return self.particles.radius_moment(3) / (self.particles.radius_moment(2) * self.reference_radius)

    @property
    def particle_mass(self) -> float:
        """Mass of one particle, kg; for a size distribution the mean mass (4/3) pi rho <R^3> (the m of the
        gravity force scale 2 pi G sigma m)."""
        if not self.particles.polydisperse:
            return float(sphere_mass(self.particles.radius, self.particles.density))
        return mean_sphere_volume(self.particles.radius_moment(3)) * self.particles.density

    @property
    def largest_mass(self) -> float:
        """Mass of the largest particle (of every particle if identical), kg."""
        return float(sphere_mass(self.particles.largest_radius, self.particles.density))

    @property
    def smallest_mass(self) -> float:
        """Mass of the smallest particle (of every particle if identical), kg."""
        return float(sphere_mass(self.particles.smallest_radius, self.particles.density))

    @property
    def reduced_mass(self) -> float:
        """m_eff of the heaviest pair (two largest particles; two equal particles if identical), kg."""
        return 0.5 * self.largest_mass

    @property
    def surface_density(self) -> float:
        """sigma = tau_dyn (4/3) rho <R^3> / <R^2> (tau_dyn (4/3) R rho for identical particles), kg m^-2."""
        if not self.particles.polydisperse:
            return surface_density(self.patch.tau_dyn, self.particles.radius, self.particles.density)
        radius = self.particles.radius_moment(3) / self.particles.radius_moment(2)
        return surface_density(self.patch.tau_dyn, radius, self.particles.density)

    @property
    def hill_radius_ratios(self) -> tuple[float, float]:
        """r_h = R_Hill / (R_i + R_j), R_Hill = ((m_i + m_j) / (3 M))^(1/3) a, of the smallest and the largest
        equal pair (Salo et al. 2018; r_h < ~0.7 lets gravity bind touching pairs only weakly). For equal pairs it
        depends on the density and the orbit only, so both are the same; see mixed_hill_radius_ratio."""
        particles = self.particles
        return tuple(hill_radius_ratio(mass, mass, radius, radius, self.planet.gm, self.planet.orbit_radius, G)
                     for mass, radius in ((self.smallest_mass, particles.smallest_radius),
                                          (self.largest_mass, particles.largest_radius)))

    @property
    def mixed_hill_radius_ratio(self) -> float:
        """r_h of the smallest particle touching the largest (smaller than the equal pairs' for R_max > R_min)."""
        particles = self.particles
        return hill_radius_ratio(self.smallest_mass, self.largest_mass, particles.smallest_radius,
                                 particles.largest_radius, self.planet.gm, self.planet.orbit_radius, G)

    @property
    def toomre_wavelength(self) -> float:
        """lambda_c = 4 pi^2 G sigma / Omega^2 (paper Eq. 10), m."""
        return toomre_wavelength(self.surface_density, self.omega_orbit, G)

    @property
    def patch_size(self) -> tuple[float, float]:
        """(L_x radial, L_y azimuthal), m."""
        if self.patch.size_m is not None:
            return self.patch.size_m
        lam = self.toomre_wavelength
        return (self.patch.size_lambda[0] * lam, self.patch.size_lambda[1] * lam)

    @property
    def n_particles(self) -> int:
        """N = tau_dyn S / (pi R^2), or tau_dyn S / (pi <R^2>) for a size distribution."""
        lx, ly = self.patch_size
        if not self.particles.polydisperse:
            return int(round(self.patch.tau_dyn * lx * ly / (math.pi * self.particles.radius**2)))
        return int(round(self.patch.tau_dyn * lx * ly / (math.pi * self.particles.radius_moment(2))))

    @property
    def collision_speed_scale(self) -> float:
        """The largest impact speed the contacts must hold, m/s: max(contact.v_max, the initial dispersion (the
        Gaussian's sigma or the uniform start's half width per axis), the shear across one diameter
        SHEAR_RATE Omega 2R, at which neighbours meet even in a cold layer)."""
        shear_impact = SHEAR_RATE * self.omega_orbit * 2.0 * self.reference_radius
        spread = (self.patch.velocity_half_width if self.patch.velocity_distribution == "uniform"
                  else self.patch.velocity_dispersion)
        return max(self.contact.v_max, spread * self.omega_orbit * self.reference_radius, shear_impact)

    @property
    def k_n(self) -> float:
        """Normal spring constant used, kg s^-2: Eq. 7 if "auto", divided by contact.softening^2.

        Eq. 7, k_n = m (v_max / x_max)^2, is written for one mass; for a size distribution it takes the largest
        particle's mass and x_max in units of R_max: the heaviest pair then overlaps by x_max R_max / sqrt(2) at
        v_max, exactly as the paper's equal pair, and every lighter pair by a smaller fraction of its smaller
        radius (docs/sizes.md)."""
        if self.contact.k_n != "auto":
            stiffness = float(self.contact.k_n)
        else:
            x_max = self.contact.x_max * self.reference_radius
            stiffness = self.largest_mass * (self.contact.v_max / x_max) ** 2
        return stiffness / self.contact.softening**2

    @property
    def cohesion_strength(self) -> float:
        """Cohesive strength c used, Pa: cohesion.strength / contact.softening.

        A constant-force contact of stiffness k_n binds with energy F_C^2 / (2 k_n), so its escape speed is
        F_C / sqrt(k_n m_eff); softening k_n by s^2 and F_C by s keeps the escape speed (DESIGN sec. 2)."""
        return self.cohesion.strength / self.contact.softening

    @property
    def cohesion_force(self) -> float:
        """F_C = c 4 (beta R_eff)^2 of two equal particles (the two largest of a size distribution) with the c
        LAMMPS uses, N (0 without cohesion). Each pair's own F_C uses its R_eff (pair ring/contact)."""
        if self.cohesion.model == "none":
            return 0.0
        radius = self.reference_radius
        return bridge_force(self.cohesion_strength, self.contact.beta, radius, radius)

    @property
    def contact_duration(self) -> float:
        """Undamped half period of the normal spring of the shortest contact, pi sqrt(m_eff / k_n), s: two equal
        particles, or the two smallest of a size distribution (the lightest pair, m_eff = m_min / 2)."""
        if not self.particles.polydisperse:
            return math.pi * math.sqrt(self.reduced_mass / self.k_n)
        return math.pi * math.sqrt(0.5 * self.smallest_mass / self.k_n)

    def size_parameters(self) -> dict[str, float]:
        """The derived numbers of a size distribution (SI; empty for identical particles), for logs, H5MD
        /parameters and campaign reports: <R^2>, <R^3>, N, sigma, lambda_c, r_h of the smallest, largest and mixed
        pair, the k_n mass and the shortest contact."""
        particles = self.particles
        if not particles.polydisperse:
            return {}
        r_h_small, r_h_large = self.hill_radius_ratios
        return {"radius_min": particles.radius_min, "radius_max": particles.radius_max,
                "size_index": particles.size_index, "mean_radius_squared": particles.radius_moment(2),
                "mean_radius_cubed": particles.radius_moment(3), "n_particles": float(self.n_particles),
                "surface_density": self.surface_density, "toomre_wavelength": self.toomre_wavelength,
                "hill_ratio_smallest_pair": r_h_small, "hill_ratio_largest_pair": r_h_large,
                "hill_ratio_mixed_pair": self.mixed_hill_radius_ratio, "k_n": self.k_n,
                "shortest_contact_duration": self.contact_duration}

    def to_dict(self) -> dict[str, dict[str, Any]]:
        """The statepoint as TOML-ready tables (every field, defaults included)."""
        data = {}
        for name in PHYSICS_SECTIONS:
            section = dataclasses.asdict(getattr(self, name))
            data[name] = {key: (list(value) if isinstance(value, tuple) else value)
                          for key, value in section.items() if value is not None}
        return data


RUN_END_SNAP = 1e-3  # largest relative change of a run's length that makes it end on its last output interval


def run_end_step(orbits: float, output_interval: float | int, steps_per_orbit: float) -> int:
    """The step (of steps_per_orbit per orbit) a run of `orbits` orbits ends at: the nearest step, except when the
    output interval is given in orbits and `orbits` is a whole number k of them: then k output intervals of whole
    steps exactly, if that changes the run's length by at most RUN_END_SNAP, so its last regular frame is its end
    (no second frame a few steps later; docs/h5md_layout.md, "Frame times")."""
    exact = orbits * steps_per_orbit
    if isinstance(output_interval, float):
        intervals = orbits / output_interval
        if abs(intervals - round(intervals)) <= 1e-6 * max(1.0, intervals):
            snapped = max(1, int(round(intervals)) * max(1, int(round(output_interval * steps_per_orbit))))
            if abs(snapped - exact) <= max(0.5, RUN_END_SNAP * exact):
                return snapped
    return max(1, int(round(exact)))


@dataclass(frozen=True)
class Config:
    """A validated, immutable run: its physics (a statepoint) and its run control.

    The physics' sections and derived quantities are config.physics.<name> (config.physics.patch,
    config.physics.omega_orbit, ...); the contact timestep is the one derived number that needs both (run.timestep
    overrides the automatic one).
    """

    physics: Physics = field(default_factory=Physics)
    run: Run = field(default_factory=Run)

    def __post_init__(self):
        if self.run.contact_kernel == "fused" and self.physics.cohesion.model == "jkr":
            raise ConfigError("run.contact_kernel = 'fused' with cohesion.model = 'jkr': the fused pair style has the "
                              "bridge cohesion only; use 'granular' or 'auto'")
        if self.physics.particles.polydisperse and self.run.contact_kernel == "granular":
            raise ConfigError("run.contact_kernel = 'granular' with a size distribution: pair granular takes the "
                              "rolling damping and twisting coefficients of one pair, not per R_eff; use 'fused' or "
                              "'auto' (pair ring/contact computes them per pair)")
        contact = self.physics.contact
        if self.run.contact_kernel == "granular" and contact.law == "pkdgrav":
            raise ConfigError("run.contact_kernel = 'granular' with contact.law = 'pkdgrav': LAMMPS's pair granular "
                              "cannot compute pkdgrav's law; use run.contact_kernel = 'auto' (or contact.law = "
                              "'granular')")
        rules = [part for part in contact.pkdgrav_parts if part in KERNEL_RULE_PARTS]
        if self.run.contact_kernel == "granular" and rules:
            raise ConfigError(f"contact.pkdgrav_parts = {list(contact.pkdgrav_parts)!r} with run.contact_kernel = "
                              f"'granular': pair granular has no rule {rules[0]!r}; use run.contact_kernel = 'auto'")
        if self.run.timestep != "auto":
            duration = self.physics.contact_duration
            if float(self.run.timestep) > duration / MIN_STEPS_PER_CONTACT:
                raise ConfigError(f"run.timestep = {float(self.run.timestep):g} s: a contact lasts {duration:.4g} s "
                                  f"at k_n = {self.physics.k_n:.4g} kg s^-2, so the allowed range is (0, "
                                  f"{duration / MIN_STEPS_PER_CONTACT:.4g}] s ({MIN_STEPS_PER_CONTACT:g} steps per "
                                  f"contact; \"auto\" gives {STEPS_PER_CONTACT:g})")

    @property
    def contact_timestep(self) -> float:
        """Contact (inner) timestep, s ("auto": 30 steps per contact, the paper's 0.074 s for its values)."""
        if self.run.timestep != "auto":
            return float(self.run.timestep)
        return self.physics.contact_duration / STEPS_PER_CONTACT

    @property
    def contact_steps_per_orbit(self) -> float:
        return self.physics.orbital_period / self.contact_timestep

    @property
    def n_contact_steps(self) -> int:
        """Contact steps of the whole run (run.orbits; run_end_step's rule, one LAMMPS step per contact step)."""
        return run_end_step(self.run.orbits, self.run.output_interval, self.contact_steps_per_orbit)

    # ---- conversion ------------------------------------------------------------------------------------------
    def replace(self, **sections: dict) -> "Config":
        """A new Config with some fields of some sections changed, e.g. replace(run={"orbits": 2})."""
        data = self.to_dict()
        for name, values in sections.items():
            if name not in _SECTIONS:
                raise ConfigError(f"unknown section [{name}]: allowed are {', '.join(_SECTIONS)}")
            data[name].update(values)
        return from_dict(data)

    def to_dict(self) -> dict[str, dict[str, Any]]:
        data = self.physics.to_dict()
        run = dataclasses.asdict(self.run)
        for name in ("output_interval", "checkpoint_interval"):
            if isinstance(run[name], float):
                run[name] = f"{run[name]!r} orbits"
        data["run"] = run
        return data

    def to_toml(self) -> str:
        return toml_writer.dumps(self.to_dict())


def from_dict(data: dict[str, Any], base_dir: str | Path | None = None) -> Config:
    """Validate a nested mapping (as parsed from TOML) into a Config.

    base_dir: folder against which relative paths (patch.initial_state) are resolved (default: the working
    directory)."""
    if not isinstance(data, dict):
        raise ConfigError("config must be a table of sections")
    sections = {}
    for name, values in data.items():
        if name not in _SECTIONS:
            raise ConfigError(f"unknown section [{name}]: allowed are {', '.join(_SECTIONS)}")
        if not isinstance(values, dict):
            raise ConfigError(f"[{name}] must be a table")
        cls = _SECTIONS[name]
        allowed = {f.name for f in dataclasses.fields(cls)}
        for key in values:
            if key not in allowed:
                raise ConfigError(f"unknown field {name}.{key}: allowed are {', '.join(sorted(allowed))}")
        values = dict(values)
        if name == "patch" and "size_m" in values:
            values.setdefault("size_lambda", None)
        if name == "patch" and isinstance(values.get("initial_state"), str) and values["initial_state"]:
            values["initial_state"] = str(Path(base_dir or Path.cwd()).joinpath(values["initial_state"]).resolve())
        if name == "run":
            for key in ("output_interval", "checkpoint_interval"):
                if isinstance(values.get(key), float):
                    raise ConfigError(f"run.{key} = {values[key]!r}: give an integer number of steps "
                                      "or a string like \"0.05 orbits\"")
        try:
            sections[name] = cls(**values)
        except TypeError as err:
            raise ConfigError(f"[{name}]: {err}") from None
    run = sections.pop("run", Run())
    return Config(physics=Physics(**sections), run=run)


def from_record(data: dict[str, Any], base_dir: str | Path | None = None) -> Config:
    """`from_dict` for a config a run recorded: a field it lacks because it was written before the field existed
    gets the value that reproduces its physics (RECORD_DEFAULTS), not the field's default."""
    data = {name: dict(values) if isinstance(values, dict) else values for name, values in data.items()}
    for (section, key), value in RECORD_DEFAULTS.items():
        if isinstance(data.get(section, {}), dict):
            data.setdefault(section, {}).setdefault(key, value)
    return from_dict(data, base_dir=base_dir)


def read_toml(path: str | Path, what: str = "config", error: type[ConfigError] = ConfigError) -> dict:
    """The tables of a TOML file; `error` (naming `what` and the file) if it cannot be read or parsed."""
    path = Path(path)
    try:
        text = path.read_text(encoding="utf-8")
    except OSError as err:
        raise error(f"cannot read {what} {path}: {err.strerror}") from None
    except UnicodeDecodeError:
        raise error(f"{path}: not a TOML {what} (not UTF-8 text)") from None
    try:
        return tomllib.loads(text)
    except tomllib.TOMLDecodeError as err:
        raise error(f"{path}: not valid TOML ({err})") from None


def load(path: str | Path) -> Config:
    """Read and validate a TOML config file (relative paths in it are relative to its folder)."""
    path = Path(path)
    return from_dict(read_toml(path), base_dir=path.resolve().parent)


def load_record(path: str | Path) -> Config:
    """Read a config a run recorded (a run folder's config.toml): `load` with `from_record`'s missing fields."""
    path = Path(path)
    return from_record(read_toml(path), base_dir=path.resolve().parent)
