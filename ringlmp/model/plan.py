"""The run plan: everything a run needs beyond its config, derived once (contact numbers, PPPM, rRESPA, steps).

``make_plan(config)`` raises every ConfigError a config can still cause (PPPM mesh, z images, rRESPA), so once a
plan exists nothing fails later for a bad setting. Names keep the two clocks apart: *contact* steps of
``contact_dt`` (the contact model's step) and *LAMMPS* steps of ``lammps_dt`` = M contact_dt, M the rRESPA inner
count (M = 1 under Verlet). LAMMPS's ``ntimestep``, dumps, restarts and the deck's intervals count LAMMPS steps.
"""

from __future__ import annotations

import functools
from dataclasses import dataclass

import numpy as np

from ringlmp.model import contacts
from ringlmp.model import gravity
from ringlmp.config import Config, ConfigError, run_end_step
from ringlmp.model.contacts.granular import ContactParameters
from ringlmp.model.contacts.pkdgrav import PkdgravParameters
from ringlmp.model.gravity import PPPMSettings
from ringlmp.physics.constants import G
from ringlmp.physics.ring import particles_surface_density, toomre_wavelength


GRAVITY_VIRIAL_SAMPLES_PER_ORBIT = 500  # samples of the gravitational virial per orbit (viscosity measurement)
STRESS_SAMPLES_PER_CONTACT = 6  # samples of the translational and collisional stress per contact duration
STRESS_MIN_SAMPLES = 100  # fewer samples per output interval than this: sample every contact step
RETAINED_CHECKPOINT_ORBITS = 1.0  # an older checkpoint kept per this many orbits (frames lost to a cut are
# recomputed from the newest one before them; disk: one restart file, ~3 frames' worth, per orbit)


@dataclass(frozen=True)
class StepSchedule:
    """A run counted in LAMMPS steps (each = respa_inner contact steps of contact_dt).

    contact_dt and lammps_dt in s; n_lammps_steps is the whole run (run.orbits); output_every and checkpoint_every
    in LAMMPS steps (checkpoints fall on output steps)."""

    contact_dt: float
    respa_inner: int
    lammps_steps_per_orbit: float
    n_lammps_steps: int
    output_every: int
    checkpoint_every: int
    stress_every: int = 1  # contact steps between samples of the translational and collisional stress

    @property
    def lammps_dt(self) -> float:
        """One LAMMPS step, s: respa_inner x contact_dt."""
        return self.contact_dt * self.respa_inner

    def time(self, lammps_step: int) -> float:
        """Simulated time at a LAMMPS step, s."""
        return lammps_step * self.lammps_dt

    def orbits(self, lammps_step: int) -> float:
        """Orbits done at a LAMMPS step."""
        return lammps_step / self.lammps_steps_per_orbit

    def target_step(self, done: int, run, to_orbits: float | None = None, more_orbits: float | None = None) -> int:
        """The LAMMPS step a run at step `done` is advanced to: by `more_orbits`, to `to_orbits` in all (the
        run-end rule of run_end_step with run.output_interval), else to the whole run."""
        if more_orbits is not None:
            return done + self.steps_for(more_orbits)
        if to_orbits is not None:
            return run_end_step(to_orbits, run.output_interval, self.lammps_steps_per_orbit)
        return self.n_lammps_steps

    def steps_for(self, orbits: float) -> int:
        """LAMMPS steps of `orbits` orbits (at least 1)."""
        return max(1, int(round(orbits * self.lammps_steps_per_orbit)))

    @property
    def retained_checkpoint_every(self) -> int:
        """LAMMPS steps between the older checkpoints a run keeps (a multiple of checkpoint_every, ~1 orbit)."""
        per_orbit = RETAINED_CHECKPOINT_ORBITS * self.lammps_steps_per_orbit / self.checkpoint_every
        return max(1, int(round(per_orbit))) * self.checkpoint_every

    @property
    def gravity_virial_every(self) -> int:
        """LAMMPS steps between samples of the gravitational virial (fix ring/stress gravity_every): ~500 per orbit,
        at least one per output interval. The patch's gravity virial changes on the orbital time scale; tallying
        it costs coul/long a per-pair virial on each sampled step (+35 % of a run at M = 41 when every step)."""
        return max(1, min(self.output_every, int(round(self.lammps_steps_per_orbit / GRAVITY_VIRIAL_SAMPLES_PER_ORBIT))))


def schedule(config: Config, respa_inner: int) -> StepSchedule:
    """The LAMMPS-step schedule of `config` with `respa_inner` contact steps per LAMMPS step."""
    contact_dt = config.contact_timestep
    steps_per_orbit = config.physics.orbital_period / (contact_dt * respa_inner)

    def steps(value) -> int:
        if isinstance(value, float):  # orbits
            return max(1, int(round(value * steps_per_orbit)))
        return max(1, int(round(value / respa_inner)))  # contact steps

    output_every = steps(config.run.output_interval)
    checkpoint_every = max(1, int(round(steps(config.run.checkpoint_interval) / output_every))) * output_every
    # a contact lasts contact_duration: a few samples of it give its stress as well as every step does (the mean
    # over an output interval of ~10^4 contact steps is the same to its statistical error), at ~1/5 of the cost;
    # short intervals (tests, movies) keep every step
    stress_every = max(1, int(round(config.physics.contact_duration / contact_dt / STRESS_SAMPLES_PER_CONTACT)))
    if output_every * respa_inner < STRESS_MIN_SAMPLES * stress_every:
        stress_every = 1
    return StepSchedule(contact_dt=contact_dt, respa_inner=respa_inner, lammps_steps_per_orbit=steps_per_orbit,
                        n_lammps_steps=run_end_step(config.run.orbits, config.run.output_interval,
                                                    steps_per_orbit),
                        output_every=output_every, checkpoint_every=checkpoint_every, stress_every=stress_every)


@dataclass(frozen=True)
class RunPlan:
    """A config with its derived model: box height (m), contact numbers, PPPM settings (None without gravity) and
    the step schedule. Built by make_plan; immutable and picklable (the MPI workers receive it)."""

    config: Config
    box_height: float
    contact: ContactParameters | PkdgravParameters  # the numbers of the config's contact law
    gravity: PPPMSettings | None
    schedule: StepSchedule

    @property
    def respa_inner(self) -> int:
        """Contact steps per LAMMPS step M (1 = Verlet)."""
        return self.schedule.respa_inner

    def trajectory_parameters(self, masses) -> dict:
        """The trajectory's /parameters; N, Sigma and lambda_c from the particles' masses [kg] (a start read from a
        file need not hold the config's N)."""
        physics, steps = self.config.physics, self.schedule
        sigma = particles_surface_density(masses, physics.patch_size[0] * physics.patch_size[1])
        return {"omega_orbit": physics.omega_orbit, "surface_density": sigma,
                "toomre_wavelength": toomre_wavelength(sigma, physics.omega_orbit, G),
                "patch_size": np.array([*physics.patch_size, self.box_height]), "n_particles": len(masses),
                "timestep": steps.lammps_dt, "contact_timestep": steps.contact_dt, "G": G, "k_n": physics.k_n,
                "respa_inner": self.respa_inner, **physics.size_parameters()}  # size fields only if polydisperse

    @property
    def box_lammps(self) -> tuple[float, float, float]:
        """(L_X, L_Y, L_Z) of the LAMMPS box, m (X = y_hill, Y = -x_hill)."""
        radial, azimuthal = self.config.physics.patch_size
        return (azimuthal, radial, self.box_height)


def respa_inner(config: Config) -> int:
    """M: gravity's rRESPA inner count, or `[gravity] respa_inner` without gravity (1 by default)."""
    if config.physics.gravity.enabled:
        return gravity.respa_inner_steps(config)
    return 1 if config.physics.gravity.respa_inner == "auto" else int(config.physics.gravity.respa_inner)


@functools.lru_cache(maxsize=512)
def make_plan(config: Config) -> RunPlan:
    """The run plan of `config` (cached: the same config gives the same plan object). Raises ConfigError."""
    if not isinstance(config, Config):
        raise ConfigError(f"make_plan needs a ringlmp Config, got {type(config).__name__}")
    inner = respa_inner(config)
    height = gravity.box_height(config)
    settings = gravity.plan_pppm(config, height) if config.physics.gravity.enabled else None
    return RunPlan(config=config, box_height=height, contact=contacts.contact_parameters(config, inner),
                   gravity=settings, schedule=schedule(config, inner))
