"""Shipped campaigns (ringlmp/campaign/presets/*.toml) and cost estimates in core-hours.

The cost of a run is N x (contact steps) x (cost per particle per contact step). That cost is measured once on
this machine with a short self-gravitating run of the default patch (loop time over N x LAMMPS steps x M, the
contact steps each LAMMPS step holds under rRESPA) and cached in ~/.cache/ringlmp/cost_per_particle_step.json; it
never depends on the working directory (see docs/campaign.md for the number used for the presets).
"""

from __future__ import annotations

import functools
import json
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from ringlmp.campaign import cost as cost_model
from ringlmp.campaign.spec import Campaign, CampaignError
from ringlmp.config import DEFAULT_CONFIG_PATH, load
from ringlmp.lifecycle.run_folder import RunFolder
from ringlmp.model.plan import make_plan

PRESET_DIRECTORY = Path(__file__).resolve().parent / "presets"
COST_KEY = "cost_per_particle_step_us"
CACHE_PATH = Path(os.environ.get("XDG_CACHE_HOME", Path.home() / ".cache")) / "ringlmp" / "cost_per_particle_step.json"
MEASURE_ORBITS = 0.002  # ~870 contact steps of the measurement patch (1114 particles) with self-gravity: ~10 s
# The measurement patch: the default patch's physics at the paper's rho = 1000 and unsoftened springs on 50 m x 50 m
# (a dilute patch without wakes, fixed apart from the default): the presets' cost per contact step, measured in ~10 s
MEASURE_PHYSICS = {"particles": {"density": 1000.0}, "patch": {"size_m": [50.0, 50.0]}, "contact": {"softening": 1.0}}


def preset_names() -> list[str]:
    return sorted(path.stem for path in PRESET_DIRECTORY.glob("*.toml"))


def preset_path(name: str) -> Path:
    path = PRESET_DIRECTORY / f"{name}.toml"
    if not path.is_file():
        raise CampaignError(f"--preset {name!r}: unknown; shipped presets are {', '.join(preset_names())}")
    return path


@functools.lru_cache(maxsize=1)
def measurement_config():
    """The patch the cost is measured on (the default's physics with MEASURE_PHYSICS: fixed, so a new default
    changes neither the number nor its run time)."""
    return load(DEFAULT_CONFIG_PATH).replace(gravity={"enabled": True}, **MEASURE_PHYSICS)


def measure_cost_per_particle_step(orbits: float = MEASURE_ORBITS) -> float:
    """Core-microseconds per particle per contact step of a short 1-rank run of the default patch's physics on the
    measurement patch (MEASURE_PHYSICS) with self-gravity (from the loop times LAMMPS logs, excluding start-up; each
    LAMMPS step is M contact steps)."""
    config = measurement_config().replace(run={"orbits": orbits, "output_interval": "0.001 orbits",
                                               "checkpoint_interval": "0.002 orbits", "ranks": 1})
    with tempfile.TemporaryDirectory() as tmp:
        given, run = Path(tmp) / "measure.toml", RunFolder(Path(tmp) / "run")
        given.write_text(config.to_toml())
        subprocess.run([sys.executable, "-m", "ringlmp.cli", "run", str(given), "--out", str(run.path)], check=True,
                       capture_output=True)
        log = run.log_file.read_text()
    seconds, particle_steps = 0.0, 0
    for match in re.finditer(r"Loop time of ([0-9.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", log):
        seconds += float(match.group(1)) * int(match.group(2))
        particle_steps += int(match.group(3)) * int(match.group(4)) * make_plan(config).respa_inner
    if particle_steps == 0:
        raise RuntimeError("cost measurement: no loop times in log.lammps")
    return 1e6 * seconds / particle_steps


def _cached_measurement() -> dict | None:
    """The cached measurement record of this machine (its COST_KEY value per contact step, its time), or None."""
    try:
        cached = json.loads(CACHE_PATH.read_text()) if CACHE_PATH.is_file() else {}
    except ValueError:
        return None
    return cached if COST_KEY in cached and cached.get("unit") == "contact step" else None


def cached_cost_per_particle_step() -> float | None:
    """This machine's measured dilute cost (core-us per particle per contact step) if it is cached, else None
    (nothing is measured)."""
    cached = _cached_measurement()
    return None if cached is None else float(cached[COST_KEY])


def expected_wall_hours(config, measured_us: float) -> float:
    """Wall hours of a whole fresh run of `config` on `run.ranks` free cores of a machine whose dilute measurement
    is `measured_us` (cached_cost_per_particle_step): carried to its PPPM and M (run_cost_us), times its structure
    factor, over its ranks (2 ranks measured at 2.0x one on a 30k clumped state)."""
    us = run_cost_us(config, measured_us, measurement_config()) * cost_model.structure_factor(config)
    return config.physics.n_particles * config.n_contact_steps * us / 3.6e9 / config.run.ranks


def cost_per_particle_step() -> tuple[float, str]:
    """(core-microseconds per particle per contact step, where the number came from)."""
    cached = _cached_measurement()
    if cached is not None:
        when = time.strftime('%Y-%m-%d', time.localtime(cached.get("time", 0.0)))
        return float(cached[COST_KEY]), f"measured {when}, cached in {CACHE_PATH}"
    value = measure_cost_per_particle_step()
    try:
        CACHE_PATH.parent.mkdir(parents=True, exist_ok=True)
        CACHE_PATH.write_text(json.dumps({COST_KEY: value, "time": time.time(), "unit": "contact step",
                                          "method": "default patch + self-gravity, 1 rank"}))
    except OSError:
        pass
    return value, "measured now (default patch with self-gravity, 1 rank)"


def _gravity_us_per_contact_step(config) -> float:
    """The cost model's gravity part per particle per contact step (ringlmp.model.gravity: one evaluation per M), us."""
    plan = make_plan(config)
    return 0.0 if plan.gravity is None else plan.gravity.estimated_cost / plan.respa_inner


def run_cost_us(config, measured_us: float, reference_config) -> float:
    """Core-us per particle per contact step of `config`: the measured cost of `reference_config` with its gravity
    part (cost model) replaced by that of `config` (whose PPPM and rRESPA M differ: softening lowers M)."""
    contacts = max(measured_us - _gravity_us_per_contact_step(reference_config), 0.2 * measured_us)
    return contacts + _gravity_us_per_contact_step(config)


def estimate_cost(campaign: Campaign, cost_us: float | None = None) -> dict:
    """Total particle-steps and core-hours of the campaign's runs (all of them, done or not).

    cost_us: one cost per particle per contact step for every run, as given. Default: the cost measured on the
    dilute measurement patch, carried to each run's PPPM and M by the gravity cost model (run_cost_us) and
    multiplied by the structure factor of the run's regime (ringlmp.campaign.cost: self-gravity wakes and cohesive
    clumps cost several times the dilute layer); a run that has logged LAMMPS chunks is counted from its log
    instead (core-hours spent, plus its remaining contact steps at its cost over the last half orbit)."""
    steps = [sp.config.physics.n_particles * sp.config.n_contact_steps for sp in campaign.statepoints]
    particle_steps = float(sum(steps))
    if cost_us is not None:
        per_run = [n * cost_us / 3.6e9 for n in steps]
        return {"particle_steps": particle_steps, "cost_per_particle_step_us": cost_us, "cost_source": "given",
                "core_hours": sum(per_run), "max_run_core_hours": max(per_run), "core_hours_spent": 0.0,
                "dilute_core_hours": sum(per_run), "runs_from_log": 0, "runs": []}
    measured, source = cost_per_particle_step()
    reference = measurement_config()
    runs = []
    for sp in campaign.statepoints:
        config = sp.config
        plan = make_plan(config)
        dilute_us = run_cost_us(config, measured, reference)
        model_us = dilute_us * cost_model.structure_factor(config)
        logged = cost_model.logged_cost(campaign.run_directory(sp), plan.respa_inner,
                                        plan.schedule.lammps_steps_per_orbit)
        total, spent = cost_model.run_core_hours(config.physics.n_particles, config.n_contact_steps, model_us, logged)
        runs.append({"id": sp.id, "regime": cost_model.regime(config), "dilute_us": dilute_us, "model_us": model_us,
                     "logged_us": None if logged is None else logged.recent_us, "core_hours": total,
                     "core_hours_spent": spent,
                     "dilute_core_hours": config.physics.n_particles * config.n_contact_steps * dilute_us / 3.6e9})
    core_hours = sum(run["core_hours"] for run in runs)
    return {"particle_steps": particle_steps, "cost_per_particle_step_us": core_hours * 3.6e9 / particle_steps,
            "cost_source": source, "core_hours": core_hours, "max_run_core_hours": max(r["core_hours"] for r in runs),
            "core_hours_spent": sum(run["core_hours_spent"] for run in runs),
            "dilute_core_hours": sum(run["dilute_core_hours"] for run in runs),
            "runs_from_log": sum(run["logged_us"] is not None for run in runs), "runs": runs}


def describe_estimate(campaign: Campaign, estimate: dict) -> str:
    """The line `ringlmp sweep` prints: total core-hours, what is spent, and where the cost per step came from."""
    n_runs, from_log = len(campaign.statepoints), estimate["runs_from_log"]
    regimes = sorted({run["regime"] for run in estimate["runs"] if run["logged_us"] is None})
    factors = ", ".join(f"{name} x{cost_model.STRUCTURE_FACTORS[name]:g}" for name in regimes)
    spent = f", {estimate['core_hours_spent']:.3g} spent" if estimate["core_hours_spent"] > 0 else ""
    how = [f"{from_log} run{'s' if from_log != 1 else ''} from {'their' if from_log != 1 else 'its'} own log"] \
        if from_log else []
    if n_runs > from_log and estimate["runs"]:
        how.append(f"{n_runs - from_log} from the dilute cost ({estimate['cost_source']}) x structure ({factors})")
    elif not estimate["runs"]:
        how.append(estimate["cost_source"])
    return (f"ringlmp sweep: {campaign.name}: {n_runs} runs, {estimate['particle_steps']:.3g} particle-steps, "
            f"~{estimate['core_hours']:.3g} core-hours{spent} at {estimate['cost_per_particle_step_us']:.3g} us per "
            f"particle-step ({'; '.join(how)}; dilute layers alone: {estimate['dilute_core_hours']:.3g})")
