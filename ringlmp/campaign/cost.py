"""What a run costs beyond the dilute measurement: the structure its physics forms, and what its own log says.

The measured cost (ringlmp.campaign.presets) is that of a dilute self-gravitating layer. Real runs form structure
within the first orbit — self-gravity wakes, then, with cohesion, clumps — and the structure costs on every
contact step (benchmarks/RESULTS.md, "Clumpy and dense-wake states"): more touching neighbours in the contact
loop, many more neighbours inside gravity's real-space cutoff (coul/long; the wakes and clumps concentrate the
surface density), and neighbor-list rebuilds on nearly every gravity step instead of one in ~700 contact steps
(fix hill rebuilds when the fastest particle's motion off the shear flow could close the skin, and a wake or clump
always has some). Two estimates follow:

- `structure_factor(config)`: the ratio of the structured to the dilute cost per particle per contact step,
  measured from saved states of real runs, chosen by two dimensionless numbers of the statepoint: the Hill
  parameter r_h (gravity binds touching pairs for r_h >~ 0.7: wakes) and the escape speed of the cohesion over
  the shear speed across a particle, v_esc / (Omega R) (clumps above the ~2 Pa transition).
- `logged_cost(directory, ...)`: a run that has started says what it costs: the loop times LAMMPS logs for each
  chunk (log.lammps): the core-hours spent (wall time x ranks, as the machine gave them) and, for the rest of the
  run, the fastest chunk of its last half orbit (its present structure on a free core).
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from pathlib import Path

from ringlmp.io.folder_layout import LOG_NAME
from ringlmp.physics.cohesion import escape_speed

LOOP_PATTERN = re.compile(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms")
RECENT_ORBITS = 0.5  # the recent cost: the chunks of the last half orbit (structure forms over the first orbits)

# Measured structured / dilute cost per particle per contact step, 1 rank, with fix ring/stress, fused contact
# kernel (benchmarks/RESULTS.md, "Clumpy and dense-wake states from real runs"): each saved state
# against the dilute measurement patch run side by side, carried to the state's PPPM and M by run_cost_us. Wakes:
# the transition campaign's c = 0.32 Pa run after 2.6 orbits (29,973 particles, r_h 0.85): 4.0 (the run's own log
# gives the same, 0.16-0.18 us). Clumps: 7 Pa after 0.22 orbit at softening 1 (7,493 particles) 4.8, after 0.35
# orbit at softening 4 (16,860) 3.6: 4.2 with the granular law; pkdgrav's law (contact.law's default) on the 30k
# clumped state at softening 1 with its contacts computed in batches (benchmarks/RESULTS.md, "Issue 31: the
# pkdgrav law a batch of contacts at a time"): 0.200 us against 0.064 carried from the dilute measurement: 3.1
# (0.27-0.30 before the batches: 4.5).
STRUCTURE_FACTORS = {"dilute": 1.0, "wakes": 4.0, "clumps": 3.1}
# Wakes grow with the Hill parameter: none below r_h ~ 0.55, strong at the paper's r_h = 0.85 (rho = 1000 at
# a = 1e8 m; Salo et al. 2018); the factor is interpolated linearly in between (rho = 500, r_h = 0.67: 2.2;
# the performance target puts the settled tau 1.4, rho 500 wake state without cohesion at ~1.7x the dilute cost).
WAKE_HILL_RATIOS = (0.55, 0.85)
WAKE_TAU_DYN = 0.5  # wakes need a dense layer
# Cohesion holds clumps above the paper's ~2 Pa transition at k_n = 4.19e3 kg s^-2: v_esc / (Omega R) = 0.89 at
# 2.05 Pa (0.14 at 0.32 Pa, 3.0 at 7 Pa); softening keeps v_esc, so the ratio is the same at every softening.
CLUMP_ESCAPE_RATIO = 0.85


@dataclass(frozen=True)
class LoggedCost:
    """Cost of a run so far, from its log.lammps (all chunks of all its launches)."""

    core_seconds: float  # sum of loop time x ranks
    contact_steps: int  # contact steps done (LAMMPS steps x M)
    recent_us: float  # core-us per particle per contact step: fastest chunk of the last RECENT_ORBITS


def regime(config) -> str:
    """"dilute", "wakes" or "clumps": the structure the statepoint's physics forms in its first orbits."""
    if config.physics.cohesion.model != "none" and escape_ratio(config) >= CLUMP_ESCAPE_RATIO:
        return "clumps"
    return "wakes" if _wake_strength(config) > 0.0 else "dilute"


def escape_ratio(config) -> float:
    """v_esc / (Omega R) of two equal particles with the cohesion LAMMPS uses (0 without cohesion)."""
    if config.physics.cohesion.model == "none":
        return 0.0
    return escape_speed(config.physics.cohesion_force, config.physics.k_n, config.physics.reduced_mass) / (
        config.physics.omega_orbit * config.physics.reference_radius)


def _wake_strength(config) -> float:
    """0 (no self-gravity wakes) to 1 (the paper's strong wakes), linear in r_h between WAKE_HILL_RATIOS."""
    if not config.physics.gravity.enabled or config.physics.patch.tau_dyn < WAKE_TAU_DYN:
        return 0.0
    low, high = WAKE_HILL_RATIOS
    return min(max((min(config.physics.hill_radius_ratios) - low) / (high - low), 0.0), 1.0)


def structure_factor(config) -> float:
    """Cost per particle per contact step of the statepoint's structured layer over the dilute measurement."""
    kind = regime(config)
    if kind == "wakes":
        return 1.0 + (STRUCTURE_FACTORS["wakes"] - 1.0) * _wake_strength(config)
    return STRUCTURE_FACTORS[kind]


def logged_cost(directory: Path, contact_steps_per_lammps_step: int, lammps_steps_per_orbit: float
                ) -> LoggedCost | None:
    """What the run in `directory` has cost (None before its first chunk finished)."""
    log = Path(directory) / LOG_NAME
    if not log.is_file():
        return None
    loops = [(float(s), int(p), int(n), int(a)) for s, p, n, a in LOOP_PATTERN.findall(log.read_text(errors="replace"))]
    loops = [loop for loop in loops if loop[2] > 0]
    if not loops:
        return None
    recent, recent_steps = [], 0
    for loop in reversed(loops):
        if recent and recent_steps >= RECENT_ORBITS * lammps_steps_per_orbit:
            break
        recent.append(loop)
        recent_steps += loop[2]
    m = contact_steps_per_lammps_step
    # the fastest chunk: loop times are wall times, and on a shared machine other work slows chunks by up to several
    # times (as in every benchmark here, the minimum is the cost on a free core); the window is short enough that
    # the structure, and so the cost, changes little within it
    recent_us = min(1e6 * s * p / (n * a * m) for s, p, n, a in recent)
    return LoggedCost(core_seconds=sum(s * p for s, p, _, _ in loops),
                      contact_steps=sum(n for _, _, n, _ in loops) * m, recent_us=recent_us)


def run_core_hours(n_particles: int, contact_steps: int, model_us: float, logged: LoggedCost | None
                   ) -> tuple[float, float]:
    """(core-hours of the whole run, of it already spent): from the log where the run has one (spent, plus the
    remaining steps at the recent cost), else from the model."""
    if logged is None:
        return n_particles * contact_steps * model_us / 3.6e9, 0.0
    remaining = max(contact_steps - logged.contact_steps, 0)
    spent = logged.core_seconds / 3600.0
    return spent + n_particles * remaining * logged.recent_us / 3.6e9, spent


def hours_left(run, plan) -> float | None:
    """Wall hours a started run (run_states.RunState) still needs on free cores: its remaining orbits (to run.orbits: at
    most, with run.stop_after_equilibrium) at the cost its log shows for the last half orbit, over the ranks it is
    configured with; None before its first chunk. plan: its RunPlan."""
    schedule = plan.schedule
    logged = logged_cost(run.directory, plan.respa_inner, schedule.lammps_steps_per_orbit)
    if logged is None:
        return None
    remaining = max(run.orbits_total - run.orbits_done, 0.0) * schedule.lammps_steps_per_orbit * plan.respa_inner
    return plan.config.physics.n_particles * remaining * logged.recent_us / 3.6e9 / plan.config.run.ranks


__all__ = ["LoggedCost", "STRUCTURE_FACTORS", "escape_ratio", "hours_left", "logged_cost", "regime", "run_core_hours",
           "structure_factor"]
