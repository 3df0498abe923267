"""ringlmp performance suite: cost of the default patch physics against the bare-contact floor, N scaling, MPI and rRESPA.

Not a test (never collected by pytest). Every case renders a real ringlmp deck (ringlmp.lifecycle.simulation.Simulation.render)
and runs it with the wheel's own ``lmp`` binary, timed by LAMMPS (``run N post yes``: Pair, Kspace, Neigh, Comm,
Modify, ...). Cases that are compared are run side by side, interleaved, ``--repeats`` times; the minimum loop time is
kept (the machine is shared). Costs are microseconds per particle per *contact* step (under rRESPA one LAMMPS step is
M contact steps) on one core, as wall time and as CPU time (wall x LAMMPS's "% CPU use", which removes time the
process spent descheduled on a loaded machine).

Cases
-----
full     the default physics: tau_dyn 1.4, R 1 m, rho 1000, paper contacts, bridge cohesion c = 1 Pa, PPPM gravity at
         accuracy 1e-3, fix hill, rRESPA with M from ringlmp.model.gravity (the deck ``ringlmp render`` writes)
nograv   contacts + cohesion + fix hill, verlet, no gravity (same particles and box)
floor    contacts + cohesion, ``fix nve/sphere`` instead of fix hill, same fix deform box, verlet, no gravity
respa M  full physics with ``[gravity] respa_inner = M``: cost, and accuracy over a fixed physical time against M = 1
         (kinetic energy per unit mass, velocity dispersion) plus the outer-level splitting error of the gravity
         impulse (gravity forces recomputed on every contact step of an M = 1 trajectory with ``rerun``)

Usage: python benchmarks/bench_performance.py [--quick] [--tune] [--out benchmarks]
Writes RESULTS.json and RESULTS.md into --out (default: this directory).
"""

from __future__ import annotations

import argparse
import datetime
import json
import math
import os
import re
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the source checkout, not a stale installed copy

from ringlmp.engine import deck as deck_module  # noqa: E402
from ringlmp.model import gravity  # noqa: E402
from ringlmp.config import Config, from_dict  # noqa: E402
from ringlmp.physics.constants import SHEAR_RATE  # noqa: E402
from ringlmp.engine.runtime import lmp_executable, mpiexec, subprocess_environment  # noqa: E402
from ringlmp.lifecycle.simulation import Simulation  # noqa: E402
from ringlmp.model.plan import make_plan  # noqa: E402

TIMER_SECTIONS = ("Pair", "Bond", "Kspace", "Neigh", "Comm", "Output", "Modify", "Other")
HERE = Path(__file__).resolve().parent
TAU_DYN = 1.4


# ---- configs and decks -----------------------------------------------------------------------------------------
def side_for(n_particles: int, tau_dyn: float = TAU_DYN, radius: float = 1.0) -> float:
    """Square patch side (m) that holds n_particles at tau_dyn: N = tau S / (pi R^2)."""
    return math.sqrt(n_particles * math.pi * radius**2 / tau_dyn)


def default_physics(n_particles: int, **sections) -> Config:
    """The default patch physics (cohesion bridge 1 Pa, gravity 1e-3) on a square patch of about n_particles."""
    side = side_for(n_particles)
    data = {"patch": {"tau_dyn": TAU_DYN, "size_m": [side, side], "seed": 1},
            "cohesion": {"model": "bridge", "strength": 1.0},
            "gravity": {"enabled": True, "accuracy": 1e-3},
            "run": {"orbits": 0.01}}
    for name, values in sections.items():
        data.setdefault(name, {}).update(values)
    return from_dict(data)


def _strip_run_control(text: str) -> list[str]:
    """Deck lines without output, checkpoints and the run command."""
    drop = ("dump", "dump_modify", "restart", "write_dump", "run ", "thermo ")
    return [line for line in text.splitlines() if not line.startswith(drop)]


def timed_deck(text: str, steps: int, extra: tuple[str, ...] = (), tail: tuple[str, ...] = ()) -> str:
    """A rendered deck turned into one timed run of `steps` LAMMPS steps (`extra` before the run, `tail` after)."""
    lines = _strip_run_control(text)
    return "\n".join(lines + list(extra) + [f"thermo {steps}", f"run {steps} post yes"] + list(tail)) + "\n"


def render_cases(config: Config, directory: Path) -> dict[str, str]:
    """Deck texts of the full, nograv and floor cases for `config`; initial.data (with gravity's box) in directory."""
    full_text = Simulation(config, directory, progress=False).render().read_text()
    contact_only = config.replace(gravity={"enabled": False, "respa_inner": 1})
    nograv_text = deck_module.render_deck(make_plan(contact_only), standalone=True)
    return {"full": full_text, "nograv": nograv_text, "floor": without_hill(nograv_text)}


def without_hill(text: str) -> str:
    """A deck with `fix nve/sphere` instead of fix hill, and LAMMPS's own rebuild check (without fix hill nothing
    else decides the rebuilds)."""
    text = re.sub(r"^fix\s+hill\s+all\s+hill.*$", "fix             nve all nve/sphere", text, flags=re.M)
    return text.replace("neigh_modify    once yes", "neigh_modify    delay 0 every 1 check yes")


# ---- running and parsing ---------------------------------------------------------------------------------------
def parse_log(log_text: str) -> dict:
    """Loop time, steps, atoms, procs, % CPU, neighbor builds and the timer breakdown (avg s) of the last run."""
    loops = re.findall(r"Loop time of ([\d.eE+-]+) on (\d+) procs for (\d+) steps with (\d+) atoms", log_text)
    if not loops:
        raise RuntimeError("no 'Loop time' in LAMMPS log")
    loop, procs, steps, atoms = loops[-1]
    cpu = re.findall(r"([\d.]+)% CPU use with", log_text)
    sections = {}
    block = log_text[log_text.rfind("MPI task timing breakdown"):]
    for name in TIMER_SECTIONS:
        match = re.search(rf"^{name}\s*\|\s*([\d.eE+-]*)\s*\|\s*([\d.eE+-]+)\s*\|", block, flags=re.M)
        if match:
            sections[name] = float(match.group(2))  # the avg column (Other has only avg)
    builds = re.findall(r"Neighbor list builds = (\d+)", log_text)
    return {"loop_s": float(loop), "procs": int(procs), "steps": int(steps), "atoms": int(atoms),
            "cpu_fraction": float(cpu[-1]) / 100.0 if cpu else 1.0, "sections_s": sections,
            "neighbor_builds": int(builds[-1]) if builds else None}


def run_deck(directory: Path, deck_text: str, name: str, ranks: int = 1, prefix: tuple[str, ...] = (),
             plugin_dir: Path | None = None) -> dict:
    """Run deck_text as directory/<name>.lmp with the wheel's lmp (under mpiexec if ranks > 1, after `prefix`, e.g. a
    profiler's command line), autoloading the plugin of `plugin_dir` (default: ringlmp's); parse its log."""
    deck_path = directory / f"{name}.lmp"
    log_path = directory / f"{name}.log"
    deck_path.write_text(deck_text)
    command = [str(lmp_executable()), "-in", deck_path.name, "-log", log_path.name, "-screen", "none"]
    if ranks > 1:
        command = [str(mpiexec()), "-n", str(ranks)] + command
    command = list(prefix) + command
    env = subprocess_environment()
    if plugin_dir is not None:
        env["LAMMPS_PLUGIN_PATH"] = str(plugin_dir)
    started = time.time()
    subprocess.run(command, cwd=directory, env=env, check=True,
                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    result = parse_log(log_path.read_text())
    result["wall_s"] = time.time() - started
    return result


def cost(result: dict, contact_steps_per_step: int) -> dict:
    """Microseconds per particle per contact step, per core: wall, CPU-corrected, per timer section (CPU-corrected,
    i.e. wall x LAMMPS's % CPU, and as wall time)."""
    particle_steps = result["atoms"] * result["steps"] * contact_steps_per_step
    per_core = 1e6 * result["procs"] / particle_steps
    return {"us_wall": result["loop_s"] * per_core,
            "us_cpu": result["loop_s"] * result["cpu_fraction"] * per_core,
            "sections_us": {k: v * result["cpu_fraction"] * per_core for k, v in result["sections_s"].items()},
            "sections_us_wall": {k: v * per_core for k, v in result["sections_s"].items()},
            "neighbor_builds_per_1000_contact_steps":
                None if result["neighbor_builds"] is None
                else 1000.0 * result["neighbor_builds"] / (result["steps"] * contact_steps_per_step),
            "cpu_fraction": result["cpu_fraction"], "loop_s": result["loop_s"], "procs": result["procs"],
            "atoms": result["atoms"], "lammps_steps": result["steps"], "contact_steps_per_step": contact_steps_per_step}


def best_of(results: list[dict]) -> dict:
    """The repeat with the smallest CPU-corrected cost, with the spread of all repeats."""
    best = min(results, key=lambda r: r["us_cpu"])
    return {**best, "repeats_us_cpu": [r["us_cpu"] for r in results], "repeats_us_wall": [r["us_wall"] for r in results]}


def side_by_side(directory: Path, cases: dict[str, tuple[str, int, int]], repeats: int) -> dict[str, dict]:
    """Run each case {name: (deck, contact steps per LAMMPS step, ranks[, plugin directory])} `repeats` times,
    interleaved."""
    samples: dict[str, list] = {name: [] for name in cases}
    for repeat in range(repeats):
        order = list(cases) if repeat % 2 == 0 else list(reversed(cases))
        for name in order:
            text, per_step, ranks, plugin_dir = (*cases[name], None)[:4]
            samples[name].append(cost(run_deck(directory, text, name, ranks, plugin_dir=plugin_dir), per_step))
    return {name: best_of(values) for name, values in samples.items()}


# ---- benchmarks ------------------------------------------------------------------------------------------------
def bench_size(n_target: int, contact_steps: int, repeats: int, workdir: Path, ranks=(1,), extra=()) -> dict:
    """full / nograv / floor at one N, side by side (1 rank; with 2 in `ranks` also full and floor on 2 ranks)."""
    config = default_physics(n_target)
    directory = workdir / f"n{config.physics.n_particles}"
    texts = render_cases(config, directory)
    m = make_plan(config).respa_inner
    outer = max(2, contact_steps // m)
    cases = {"full": (timed_deck(texts["full"], outer, extra), m, 1),
             "nograv": (timed_deck(texts["nograv"], outer * m, extra), 1, 1),
             "floor": (timed_deck(texts["floor"], outer * m, extra), 1, 1)}
    for n_ranks in ranks:
        if n_ranks > 1:
            for name in [name for name in cases if name.startswith(("full", "floor"))]:
                cases[f"{name}_{n_ranks}ranks"] = (cases[name][0], cases[name][1], n_ranks)
    measured = side_by_side(directory, cases, repeats)
    steps_per_orbit = config.contact_steps_per_orbit  # contact steps
    plan = make_plan(config)
    return {"n_particles": config.physics.n_particles, "patch_side_m": config.physics.patch_size[0], "respa_inner": m,
            "timestep_s": config.contact_timestep, "contact_steps_per_orbit": steps_per_orbit,
            "pppm": {"mesh": plan.gravity.mesh, "order": plan.gravity.order, "cutoff_m": plan.gravity.cutoff,
                     "g_ewald": plan.gravity.g_ewald, "estimated_us": plan.gravity.estimated_cost},
            "cases": measured,
            "skin_m": deck_module.neighbor_skin(config),
            "full_over_floor_cpu": measured["full"]["us_cpu"] / measured["floor"]["us_cpu"],
            "full_over_floor_wall": measured["full"]["us_wall"] / measured["floor"]["us_wall"],
            "core_seconds_per_orbit": measured["full"]["us_cpu"] * 1e-6 * config.physics.n_particles * steps_per_orbit}


def _read_dump(path: Path) -> dict[str, np.ndarray]:
    """A single-frame LAMMPS custom dump as columns (sorted by id), with the box header."""
    lines = path.read_text().splitlines()
    header_at = next(i for i, line in enumerate(lines) if line.startswith("ITEM: ATOMS"))
    names = lines[header_at].split()[2:]
    table = np.loadtxt(lines[header_at + 1:])
    table = table[np.argsort(table[:, names.index("id")])]
    return {name: table[:, i] for i, name in enumerate(names)}


def _read_dump_frames(path: Path) -> list[dict[str, np.ndarray]]:
    frames, current = [], []
    for line in path.read_text().splitlines():
        if line.startswith("ITEM: TIMESTEP") and current:
            frames.append(current)
            current = []
        current.append(line)
    frames.append(current)
    out = []
    for frame in frames:
        header_at = next(i for i, line in enumerate(frame) if line.startswith("ITEM: ATOMS"))
        names = frame[header_at].split()[2:]
        table = np.loadtxt(frame[header_at + 1:])
        table = table[np.argsort(table[:, names.index("id")])]
        out.append({name: table[:, i] for i, name in enumerate(names)})
    return out


def peculiar_statistics(columns: dict[str, np.ndarray], omega: float) -> dict[str, float]:
    """Kinetic energy per unit mass (translational + rotational, peculiar velocities) and velocity dispersions.

    LAMMPS axes: shear flow V_X = 1.5 Omega Y. I = 2/5 m R^2 for uniform spheres.
    """
    mass, radius = columns["mass"], columns["radius"]
    v = np.column_stack([columns["vx"] - SHEAR_RATE * omega * columns["y"], columns["vy"], columns["vz"]])
    w = np.column_stack([columns["omegax"], columns["omegay"], columns["omegaz"]])
    total_mass = mass.sum()
    translational = 0.5 * np.sum(mass[:, None] * v**2) / total_mass
    rotational = 0.5 * np.sum(0.4 * mass * radius**2 * np.sum(w**2, axis=1)) / total_mass
    sigma = np.sqrt(np.mean(v**2, axis=0))
    return {"ke_per_mass": translational + rotational, "ke_translational_per_mass": translational,
            "sigma_hill_xyz": [float(sigma[1]), float(sigma[0]), float(sigma[2])]}


def bench_respa(n_target: int, inner_values: tuple[int, ...], physical_steps: int, repeats: int,
                workdir: Path) -> dict:
    """Cost and accuracy of rRESPA inner-step counts M over `physical_steps` contact steps from one initial state."""
    config = default_physics(n_target)
    directory = workdir / f"respa_n{config.physics.n_particles}"
    Simulation(config, directory, progress=False).render()
    omega = config.physics.omega_orbit
    dump_columns = "id x y z vx vy vz omegax omegay omegaz radius mass"
    cases = {}
    for m in inner_values:
        variant = config.replace(gravity={"respa_inner": m})
        text = deck_module.render_deck(make_plan(variant), standalone=True)
        outer = max(1, physical_steps // m)
        tail = (f"write_dump all custom final_M{m}.dump {dump_columns} modify sort id format float %.17g",)
        cases[f"M{m}"] = (timed_deck(text, outer, tail=tail), m, 1)
    measured = side_by_side(directory, cases, repeats)
    initial_lines = _strip_run_control(cases[f"M{inner_values[0]}"][0]) + [
        "run 0", f"write_dump all custom initial.dump {dump_columns} modify sort id format float %.17g"]
    run_deck(directory, "\n".join(initial_lines) + "\n", "initial")
    start = peculiar_statistics(_read_dump(directory / "initial.dump"), omega)
    reference = peculiar_statistics(_read_dump(directory / f"final_M{inner_values[0]}.dump"), omega)
    rows = {}
    for m in inner_values:
        stats = peculiar_statistics(_read_dump(directory / f"final_M{m}.dump"), omega)
        rows[f"M{m}"] = {**measured[f"M{m}"], **stats,
                         "ke_relative_diff_vs_M1": stats["ke_per_mass"] / reference["ke_per_mass"] - 1.0,
                         "sigma_relative_diff_vs_M1": [s / r - 1.0 for s, r in
                                                       zip(stats["sigma_hill_xyz"], reference["sigma_hill_xyz"])]}
    splitting = splitting_error(config, directory, inner_values)
    for m in inner_values:
        rows[f"M{m}"]["gravity_splitting_error"] = splitting.get(m)
    return {"n_particles": config.physics.n_particles, "contact_steps": physical_steps, "physical_time_s":
            physical_steps * config.contact_timestep, "initial": start, "auto_inner": gravity.respa_inner_steps(config),
            "gravity_accuracy": config.physics.gravity.accuracy, "cases": rows}


def splitting_error(config: Config, directory: Path, inner_values: tuple[int, ...]) -> dict[int, float]:
    """Relative rms error of rRESPA's outer gravity impulse, per M, from a window of 2 max(M) contact steps.

    An M = 1 run dumps positions every contact step for max_inner steps; gravity alone (coul/long + PPPM, the same
    settings) is re-evaluated on every frame with ``rerun``. rRESPA applies M dt (F(t0) + F(t0 + M dt)) / 2 per outer
    step where the integral is dt * trapezoid(F(t0 + k dt)); the rms difference of the mean forces over particles and
    outer steps, divided by F_ref = 2 pi G sigma m (the unit of [gravity] accuracy), is returned for every M in
    inner_values (the fix hill background term is smooth and left out).
    """
    max_inner = 2 * max(inner_values)
    verlet = config.replace(gravity={"respa_inner": 1})
    text = deck_module.render_deck(make_plan(verlet), standalone=True)
    lines = _strip_run_control(text) + ["dump traj all custom 1 traj.dump id x y z",
                                        "dump_modify traj sort id format float %.17g",
                                        f"run {max_inner}"]
    run_deck(directory, "\n".join(lines) + "\n", "splitting_traj")
    plan = make_plan(config)
    rerun = ["units si", "atom_style hybrid sphere charge", "atom_modify map array", "boundary p p p",
             "read_data initial.data", f"neighbor {deck_module.neighbor_skin(config)!r} bin",
             f"pair_style {deck_module.gravity_pair_substyle(plan.gravity)}", "pair_coeff * *",
             *deck_module.gravity_commands(plan.gravity),
             "dump forces all custom 1 forces.dump id fx fy fz", "dump_modify forces sort id format float %.17g",
             "rerun traj.dump dump x y z box yes"]
    run_deck(directory, "\n".join(rerun) + "\n", "splitting_rerun")
    frames = _read_dump_frames(directory / "forces.dump")
    forces = np.stack([np.column_stack([f["fx"], f["fy"], f["fz"]]) for f in frames])  # (steps + 1, N, 3)
    reference = gravity.reference_force(config)
    errors = {}
    for m in inner_values:
        diffs = []
        for start in range(0, forces.shape[0] - m, m):
            window = forces[start:start + m + 1]
            exact = (0.5 * (window[0] + window[-1]) + window[1:-1].sum(axis=0)) / m
            diffs.append(exact - 0.5 * (window[0] + window[-1]))
        if diffs:
            errors[m] = float(np.sqrt(np.mean(np.sum(np.concatenate(diffs) ** 2, axis=1))) / reference)
    return errors


def bench_tune(n_target: int, contact_steps: int, repeats: int, workdir: Path, skins=(0.5, 1.0, 1.5, 2.0)) -> dict:
    """The neighbor skin (in particle radii) of the full-physics deck, side by side."""
    results = {}
    config = default_physics(n_target)
    m = make_plan(config).respa_inner
    outer = max(2, contact_steps // m)
    directory = workdir / f"tune_n{config.physics.n_particles}"
    base = render_cases(config, directory)["full"]
    variants = {f"skin_{skin:g}R": re.sub(r"^neighbor\s+\S+\s+bin",
                                          f"neighbor        {skin * config.physics.particles.radius!r} bin", base, flags=re.M)
                for skin in skins}
    cases = {name: (timed_deck(text, outer), m, 1) for name, text in variants.items()}
    measured = side_by_side(directory, cases, repeats)
    baseline = f"skin_{deck_module.neighbor_skin(config) / config.physics.particles.radius:g}R"
    for name, value in measured.items():
        results[name] = {**value, "relative_to_baseline": value["us_cpu"] / measured[baseline]["us_cpu"]}
    return {"n_particles": config.physics.n_particles, "respa_inner": m, "baseline": baseline, "cases": results}


def with_pppm(text: str, settings) -> str:
    """A rendered deck with other PPPM settings (ringlmp.model.gravity.PPPMSettings): coul/long cutoff, g_ewald, mesh, order."""
    text = re.sub(r"coul/long [0-9.eE+-]+$", deck_module.gravity_pair_substyle(settings), text, flags=re.M)
    return re.sub(r"^kspace_modify gewald.*$", deck_module.gravity_commands(settings)[1], text, flags=re.M)


def bench_pppm_cutoffs(n_target: int, contact_steps: int, repeats: int, workdir: Path,
                       cutoffs=(9.0, 12.0, None)) -> dict:
    """Full physics with gravity.py's cheapest PPPM at fixed real-space cutoffs (None = gravity.py's own choice).

    Each variant meets the same estimated accuracy; the cost model's estimate per gravity evaluation is reported
    beside the measured cost."""
    config = default_physics(n_target)
    m = make_plan(config).respa_inner
    outer = max(2, contact_steps // m)
    directory = workdir / f"pppm_n{config.physics.n_particles}"
    base = render_cases(config, directory)["full"]
    cases, chosen = {}, {}
    for cutoff in cutoffs:
        settings = gravity.choose_pppm(config) if cutoff is None else gravity.choose_pppm(config, cutoffs=[cutoff])
        name = "gravity_py_choice" if cutoff is None else f"rc_{cutoff:g}"
        chosen[name] = {"cutoff_m": settings.cutoff, "mesh": settings.mesh, "order": settings.order,
                        "g_ewald": settings.g_ewald, "estimated_error": settings.error_total,
                        "model_us_per_evaluation": settings.estimated_cost}
        cases[name] = (timed_deck(with_pppm(base, settings), outer), m, 1)
    measured = side_by_side(directory, cases, repeats)
    return {"n_particles": config.physics.n_particles, "respa_inner": m,
            "cases": {name: {**measured[name], **chosen[name]} for name in cases}}


# ---- report ----------------------------------------------------------------------------------------------------
def machine() -> dict:
    model = next((line.split(":", 1)[1].strip() for line in subprocess.run(
        ["lscpu"], capture_output=True, text=True).stdout.splitlines() if line.startswith("Model name")), "unknown")
    commit = subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True,
                            cwd=HERE.parent).stdout.strip()
    return {"cpu_model": model, "cores": os.cpu_count(), "load_average_at_start": os.getloadavg(),
            "date_utc": datetime.datetime.now(datetime.timezone.utc).strftime("%Y-%m-%d %H:%M:%SZ"),
            "commit": commit}


def scaling_exponent(sizes: list[dict], case: str) -> float | None:
    """d ln(core seconds per orbit) / d ln N of `case` between the smallest and largest N."""
    if len(sizes) < 2:
        return None
    a, b = sizes[0], sizes[-1]
    per_orbit = [s["cases"][case]["us_cpu"] * s["n_particles"] * s["contact_steps_per_orbit"] for s in (a, b)]
    return math.log(per_orbit[1] / per_orbit[0]) / math.log(b["n_particles"] / a["n_particles"])


def write_markdown(results: dict, path: Path) -> None:
    meta = results["machine"]
    lines = ["# ringlmp performance results", "",
             f"Machine: {meta['cpu_model']}, {meta['cores']} cores; load average at start "
             f"{', '.join(f'{x:.1f}' for x in meta['load_average_at_start'])} (shared machine). "
             f"Date {meta['date_utc']}; commit {meta['commit']}; mode {results['mode']}.", "",
             "Costs: µs per particle per contact step per core; `cpu` = wall × LAMMPS % CPU (time descheduled removed). "
             "Minimum of the repeats. Regenerate: `python benchmarks/bench_performance.py` (`--quick`, `--tune`).", "",
             "## Full physics vs the bare-contact floor", "",
             "| N | M | case | µs wall | µs cpu | Pair | Kspace | Neigh | Comm | Modify | Other | builds/1000 steps |",
             "|---|---|---|---|---|---|---|---|---|---|---|---|"]
    for size in results["sizes"]:
        for name, case in size["cases"].items():
            s = case["sections_us"]
            lines.append(f"| {size['n_particles']} | {case['contact_steps_per_step']} | {name} | {case['us_wall']:.3f} | "
                         f"{case['us_cpu']:.3f} | " + " | ".join(f"{s.get(k, 0):.3f}" for k in
                                                             ("Pair", "Kspace", "Neigh", "Comm", "Modify", "Other"))
                         + f" | {case['neighbor_builds_per_1000_contact_steps']:.1f} |")
    lines += ["", "| N | patch side m | M | skin m | full / floor (cpu) | full / floor (wall) | core-s per orbit | "
              "2-rank speed-up full (wall, cpu) | 2-rank speed-up floor (wall, cpu) |",
              "|---|---|---|---|---|---|---|---|---|"]
    for size in results["sizes"]:
        per_orbit = size["cases"]["full"]["us_cpu"] * 1e-6 * size["n_particles"] * size["contact_steps_per_orbit"]
        speedups = [_speedup(size, name) for name in ("full", "floor")]
        lines.append(f"| {size['n_particles']} | {size['patch_side_m']:.1f} | {size['respa_inner']} | "
                     f"{size['skin_m']:.2f} | {size['full_over_floor_cpu']:.1f} | {size['full_over_floor_wall']:.1f} | "
                     f"{per_orbit:.3g} | "
                     + " | ".join(f"{x[0]:.2f}, {x[1]:.2f}" if x else "–" for x in speedups) + " |")
    lines += ["", "## Targets", "", "| target | measured | met |", "|---|---|---|"]
    for row in results["targets"]:
        lines.append(f"| {row['target']} | {row['measured']} | {'yes' if row['met'] else 'no'} |")
    if results.get("respa"):
        r = results["respa"]
        lines += ["", f"## rRESPA inner-step sweep (N = {r['n_particles']}, {r['contact_steps']} contact steps = "
                      f"{r['physical_time_s']:.0f} s from the same state; gravity.py picks M = {r['auto_inner']})", "",
                  "| M | µs cpu | Kspace | Pair | Neigh | KE/m vs M=1 | σ_x,σ_y,σ_z vs M=1 | gravity splitting error / F_ref |",
                  "|---|---|---|---|---|---|---|---|"]
        for name, case in r["cases"].items():
            s = case["sections_us"]
            err = case["gravity_splitting_error"]
            lines.append(f"| {name[1:]} | {case['us_cpu']:.3f} | {s.get('Kspace', 0):.3f} | {s.get('Pair', 0):.3f} | "
                         f"{s.get('Neigh', 0):.3f} | {case['ke_relative_diff_vs_M1']:+.2e} | "
                         + ", ".join(f"{x:+.1e}" for x in case["sigma_relative_diff_vs_M1"])
                         + f" | {'–' if err is None else f'{err:.2e}'} |")
    for key in ("tune", "pppm_cutoffs"):
        if not results.get(key):
            continue
        t = results[key]
        pppm = key == "pppm_cutoffs"
        title = ("PPPM candidates from gravity.py at fixed real-space cutoffs" if pppm
                 else "Neighbor skin (full physics)")
        lines += ["", f"## {title}, N = {t['n_particles']}, M = {t['respa_inner']}", "",
                  "| variant | µs cpu | relative | Pair | Kspace | Neigh | Modify | builds/1000 steps |"
                  + (" rc m | mesh | order | model µs/eval |" if pppm else ""),
                  "|---|---|---|---|---|---|---|---|" + ("---|---|---|---|" if pppm else "")]
        reference = t["cases"][t.get("baseline", "gravity_py_choice")]["us_cpu"]
        for name, case in t["cases"].items():
            sec = case["sections_us"]
            row = (f"| {name} | {case['us_cpu']:.3f} | {case['us_cpu'] / reference:.2f} | {sec.get('Pair', 0):.3f} | "
                   f"{sec.get('Kspace', 0):.3f} | {sec.get('Neigh', 0):.3f} | {sec.get('Modify', 0):.3f} | "
                   f"{case['neighbor_builds_per_1000_contact_steps']:.1f} |")
            if pppm:
                row += (f" {case['cutoff_m']:.1f} | {'×'.join(map(str, case['mesh']))} | {case['order']} | "
                        f"{case['model_us_per_evaluation']:.2f} |")
            lines.append(row)
    if results.get("stiffness"):
        study = {k: v for k, v in results["stiffness"].items() if isinstance(v, dict) and "windows" in v}
        lines += ["", "## Stiffness study (`[contact] softening` s; docs/performance.md)", "",
                  results["stiffness"].get("note", ""), "",
                  "| s | M | window (orbits) | σ_x/ΩR | σ_z/ΩR | τ_phys | KE/m (J/kg) | Z | clump a (m) | collapse onset (orbit) | wall s |",
                  "|---|---|---|---|---|---|---|---|---|---|---|"]
        pm = lambda q, f=".2f": f"{q[0]:{f}} ± {q[1]:{f}}"  # noqa: E731
        for name, run in study.items():
            wall = "–" if run["wall_s"] is None else f"{run['wall_s']:.0f}"
            for window in run["windows"]:
                onset = window["collapse_onset_orbits"]
                lines.append(f"| {run['softening']:g} | {run['respa_inner']} | {window['window_orbits'][0]:g}–"
                             f"{window['window_orbits'][1]:g} | {pm(window['sigma_over_omega_r'][0])} | "
                             f"{pm(window['sigma_over_omega_r'][2])} | {pm(window['tau_phys'])} | "
                             f"{pm(window['ke_per_mass'], '.2e')} | {pm(window['coordination'])} | "
                             f"{pm(window['clump_semi_major_m'], '.1f')} | {'–' if onset is None else f'{onset:.2f}'} | "
                             f"{wall} |")
        check = results["stiffness"].get("seed2_check")
        if check:
            lines += ["", f"Seed 2 ({check['orbits']} orbits): collapse onset s = 1 at "
                      f"{check['collapse_onset_orbits']['s1']:.2f}, s = 4 at {check['collapse_onset_orbits']['s4']:.2f} orbit."]
    path.write_text("\n".join(lines) + "\n")


def _speedup(size: dict, name: str) -> tuple[float, float] | None:
    """(wall, CPU-time) speed-up of case `name` on 2 ranks over 1 rank."""
    one, two = size["cases"].get(name), size["cases"].get(f"{name}_2ranks")
    if not one or not two:
        return None
    return (one["loop_s"] / two["loop_s"],
            one["loop_s"] * one["cpu_fraction"] / (two["loop_s"] * two["cpu_fraction"]))


def targets(results: dict) -> list[dict]:
    """The [Performance] targets, measured."""
    sizes = results["sizes"]
    rows = [{"target": "full ≤ 2× floor per particle-step",
             "measured": ", ".join(f"{s['full_over_floor_cpu']:.1f}× (N={s['n_particles']})" for s in sizes),
             "met": max(s["full_over_floor_cpu"] for s in sizes) <= 2.0}]
    value = results["cost_per_particle_step_us"]
    rows.append({"target": "≤ 0.25 µs per particle-step per core",
                 "measured": f"{value:.3f} µs CPU ({results['default_n']} particles)", "met": value <= 0.25})
    exponent = results.get("orbit_cost_exponent")
    if exponent is not None:
        span = f"{sizes[0]['n_particles']}→{sizes[-1]['n_particles']}"
        rows.append({"target": "cost per orbit ∝ N^≤1.1", "measured": f"N^{exponent:.2f} ({span})",
                     "met": exponent <= 1.1})
    for size in sizes:
        speedup = _speedup(size, "full")
        if speedup:
            rows.append({"target": "2 ranks ≥ 1.8× at N ≥ 16k",
                         "measured": f"{speedup[0]:.2f}× wall, {speedup[1]:.2f}× CPU-time (N={size['n_particles']})",
                         "met": speedup[0] >= 1.8})
    return rows


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="N = 2k, 8k only, one repeat, short runs (~8 min)")
    parser.add_argument("--tune", action="store_true", help="also the neighbor skin and PPPM cutoffs at N = 8k")
    parser.add_argument("--out", type=Path, default=HERE, help="where RESULTS.json and RESULTS.md go")
    parser.add_argument("--workdir", type=Path, default=None, help="scratch directory (default: a temp dir)")
    parser.add_argument("--report-only", action="store_true", help="rewrite RESULTS.md from --out/RESULTS.json")
    parser.add_argument("--stiffness", action="store_true",
                        help="only the stiffness study (s = 1, 2, 4, 8, 2 orbits each, ~40 min); adds it to RESULTS.json")
    args = parser.parse_args(argv)
    if args.stiffness:
        workdir = args.workdir or Path(tempfile.mkdtemp(prefix="ringlmp-stiffness-"))
        path = args.out / "RESULTS.json"
        results = json.loads(path.read_text()) if path.is_file() else {}
        from bench_stiffness import stiffness_study
        results["stiffness"] = stiffness_study(workdir)
        path.write_text(json.dumps(results, indent=1))
        print(json.dumps(results["stiffness"], indent=1))
        return 0
    if args.report_only:
        results = json.loads((args.out / "RESULTS.json").read_text())
        results["targets"] = targets(results)
        (args.out / "RESULTS.json").write_text(json.dumps(results, indent=1))
        write_markdown(results, args.out / "RESULTS.md")
        return 0
    workdir = args.workdir or Path(tempfile.mkdtemp(prefix="ringlmp-bench-"))
    workdir.mkdir(parents=True, exist_ok=True)
    results = {"machine": machine(), "mode": "quick" if args.quick else "full", "workdir": str(workdir)}
    if args.quick:
        plan = [(2000, 8350, 1, (1,)), (8000, 8350, 1, (1, 2))]
        respa = (2000, (1, 32, 64, 128, 167), 21376, 1)
    else:
        plan = [(2000, 16700, 2, (1,)), (8000, 16700, 2, (1,)), (32000, 8350, 2, (1, 2))]
        respa = (2000, (1, 32, 64, 128, 167, 256), 42752, 1)
    results["sizes"] = []  # noqa
    for n_target, steps, repeats, ranks in plan:
        print(f"size N ~ {n_target} ...", flush=True)
        results["sizes"].append(bench_size(n_target, steps, repeats, workdir, ranks=ranks))
    print("respa sweep ...", flush=True)
    results["respa"] = bench_respa(*respa[:3], repeats=respa[3], workdir=workdir)
    if args.tune:
        print("deck settings ...", flush=True)
        results["tune"] = bench_tune(8000, 8350, 2 if not args.quick else 1, workdir)
        results["pppm_cutoffs"] = bench_pppm_cutoffs(8000, 8350, 2 if not args.quick else 1, workdir)
    default_size = min(results["sizes"], key=lambda s: abs(s["n_particles"] - 8000))
    results["default_n"] = default_size["n_particles"]
    results["cost_per_particle_step_us"] = default_size["cases"]["full"]["us_cpu"]
    results["cost_per_particle_step_note"] = (
        f"full physics, deck as rendered (default settings), 1 rank, N = {default_size['n_particles']}: CPU time per "
        "particle per contact step per core, µs (wall-clock on the shared machine in sizes[].cases.full.us_wall)")
    results["cost_per_particle_step_us_by_n"] = {str(s["n_particles"]): s["cases"]["full"]["us_cpu"]
                                                 for s in results["sizes"]}  # grows with the patch side, see docs
    results["orbit_cost_exponent"] = scaling_exponent(results["sizes"], "full")
    results["targets"] = targets(results)
    args.out.mkdir(parents=True, exist_ok=True)
    (args.out / "RESULTS.json").write_text(json.dumps(results, indent=1))
    write_markdown(results, args.out / "RESULTS.md")
    print((args.out / "RESULTS.md").read_text())
    return 0


if __name__ == "__main__":
    sys.exit(main())
