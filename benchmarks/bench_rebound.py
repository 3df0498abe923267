"""CPU seconds per orbit, ringlmp against REBOUND, side by side in one process from the same settled wake state.

The patch of the performance target (benchmarks/RESULTS.md, "CPU seconds per orbit against REBOUND"): tau_dyn 1.4,
rho 500 kg m^-3, 2 x 2 Toomre wavelengths (7,493 particles of R = 1 m), no cohesion, constant normal restitution
0.5, no friction, self-gravity on. The state is settled once with ringlmp
(softening 4, `--settle-orbits`, kept in `--state-dir` and reused) and handed to REBOUND through ringlmp.io.rebound.

ringlmp: its defaults for that physics (fused contact kernel, PPPM gravity at 1e-3 under rRESPA with gravity.py's
M), at softening 1 (paper stiffness) and at the presets' softening 4; the default run control has the viscosity
measurement on (`[run] viscosity`), so each softening runs with it off (the work REBOUND does too) and on.
REBOUND: configured as its shearing-sheet example (examples/shearing_sheet/problem.c): SEI, shear boundary, tree
gravity with opening_angle2 = 0.5 (theta = 0.71), gravitational softening 0.1 m, two ghost boxes in x and y, tree
collision search, hard-sphere resolve, minimum collision velocity 1e-3 Omega R, dt = 1e-3 orbit; the coefficient of
restitution is a constant 0.5 (a C function compiled here, so no Python runs per collision; a Python callback if no
C compiler is found).

Each case advances its own simulation by `--orbits` per timed run, alternately, `--repeat` times, on one core
(OMP_NUM_THREADS = 1). Cost = process CPU time (time.process_time) of the advance, so time spent descheduled on a
shared machine is not counted; best of the repeats and the spread are reported. For ringlmp each run also gives
LAMMPS's timer breakdown (Pair, Neigh, Comm, Modify, Kspace: wall x LAMMPS's %CPU, per orbit). Collisions: REBOUND's
collision counter; for ringlmp a separate untimed pass on plain Verlet (gravity every step) samples the touching
pairs every few contact steps (a contact lasts ~30 steps) and counts pairs that were not touching before.
Velocity dispersions of every case at the end (and of the start) check that the codes do the same physics.

Usage: python benchmarks/bench_rebound.py [--orbits 0.04] [--repeat 5] [--json out.json] (~6 CPU minutes, 73 s of them the settling)
Needs the optional extra: pip install ".[rebound]". Not a test.
"""

from __future__ import annotations

import argparse
import ctypes
import json
import math
import os
import shutil
import subprocess
import sys
import tempfile
import time
import warnings
from pathlib import Path

os.environ.setdefault("OMP_NUM_THREADS", "1")  # one core for both codes

import numpy as np  # noqa: E402

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the source checkout

from bench_performance import machine, parse_log  # noqa: E402
import ringlmp  # noqa: E402
from ringlmp.analysis import Trajectory  # noqa: E402
from ringlmp.analysis.wakes import dominant_wave  # noqa: E402
from ringlmp.config import Config  # noqa: E402
from ringlmp.io import rebound as ringlmp_rebound  # noqa: E402
from ringlmp.physics.hill import peculiar_velocities  # noqa: E402
from ringlmp.physics.lattice import ShearLattice  # noqa: E402
from ringlmp.physics.overlaps import contact_pairs  # noqa: E402
from ringlmp.io.folder_layout import LOG_NAME  # noqa: E402
from ringlmp.lifecycle.simulation import Simulation  # noqa: E402

RESTITUTION = 0.5
PRESET_SOFTENING = 4.0  # ringlmp/presets/default.toml and the mini campaign preset
REBOUND_STEPS_PER_ORBIT = 1000  # dt = 1e-3 orbit, as REBOUND's shearing-sheet example
REBOUND_OPENING_ANGLE2 = 0.5  # theta^2, as the example
REBOUND_SOFTENING = 0.1  # m, as the example
REBOUND_GHOSTS = 2  # ghost boxes in x and y, as the example
SECTIONS = ("Pair", "Kspace", "Neigh", "Comm", "Modify", "Other")


# ---- the patch -------------------------------------------------------------------------------------------------
def patch_config(softening: float, viscosity: bool, initial_state: Path | None = None, orbits: float = 1.0,
                 self_gravity: bool = True) -> Config:
    """Issue 18's patch with ringlmp's defaults otherwise (fused kernel, PPPM 1e-3, rRESPA M from gravity.py)."""
    patch = {"tau_dyn": 1.4, "size_lambda": [2, 2], "seed": 1}
    if initial_state is not None:
        patch["initial_state"] = str(initial_state)
    return ringlmp.from_dict({
        "particles": {"density": 500.0},
        "patch": patch,
        "contact": {"restitution_n": RESTITUTION, "mu_s": 0.0, "mu_r": 0.0, "mu_t": 0.0, "softening": softening},
        "cohesion": {"model": "none"},
        "gravity": {"enabled": self_gravity},
        "run": {"orbits": orbits, "output_interval": f"{orbits / 10:g} orbits",
                "checkpoint_interval": f"{orbits:g} orbits", "viscosity": viscosity},
    })


def settled_state(state_dir: Path, orbits: float) -> Path:
    """trajectory.h5 of a ringlmp run of the patch (softening 4) over `orbits` from its lattice start; run once."""
    trajectory = state_dir / "trajectory.h5"
    done = state_dir / "settled.json"
    if done.is_file() and json.loads(done.read_text()).get("orbits") == orbits and trajectory.is_file():
        return trajectory
    config = patch_config(PRESET_SOFTENING, viscosity=False, orbits=orbits)
    started = time.process_time()
    print(f"settling {config.physics.n_particles} particles for {orbits:g} orbits at softening {PRESET_SOFTENING:g} "
          f"in {state_dir} ...", flush=True)
    with Simulation(config, state_dir, force=True, progress=False) as sim:
        sim.run()
    done.write_text(json.dumps({"orbits": orbits, "cpu_s": time.process_time() - started}))
    return trajectory


def layer(positions, velocities, omega: float, radius: float) -> dict:
    """rms peculiar velocities sigma_x, sigma_y, sigma_z in Omega R, and rms height in R."""
    v_pec = peculiar_velocities(positions, velocities, omega)
    sigma = np.sqrt(np.mean((v_pec - v_pec.mean(axis=0))**2, axis=0)) / (omega * radius)
    height = float(np.sqrt(np.mean((positions[:, 2] - positions[:, 2].mean())**2))) / radius
    return {"sigma_x": float(sigma[0]), "sigma_y": float(sigma[1]), "sigma_z": float(sigma[2]), "height": height}


# ---- ringlmp ---------------------------------------------------------------------------------------------------
class RinglmpCase:
    """One ringlmp Simulation of the patch, started (LAMMPS set up) and advanced by timed `run N post yes`."""

    def __init__(self, config: Config, directory: Path):
        self.config = config
        self.sim = Simulation(config, directory, force=True, progress=False)
        self.sim.state()  # starts LAMMPS from the initial state
        self.log_path = directory / LOG_NAME
        self.schedule = self.sim.plan.schedule
        self.respa_inner = self.sim.plan.respa_inner

    def advance(self, orbits: float) -> dict:
        """Run >= `orbits`; CPU s, orbits done, LAMMPS's loop time, %CPU and breakdown (s) of that run."""
        steps = max(1, math.ceil(orbits * self.schedule.lammps_steps_per_orbit))
        started = time.process_time()
        self.sim.lmp.command(f"run {steps} post yes")
        cpu = time.process_time() - started
        log = parse_log(self.log_path.read_text())
        if log["steps"] != steps:
            raise RuntimeError(f"{self.log_path}: last run has {log['steps']} steps, expected {steps}")
        return {"cpu_s": cpu, "orbits": steps / self.schedule.lammps_steps_per_orbit, "loop_s": log["loop_s"],
                "cpu_fraction": log["cpu_fraction"], "sections_s": log["sections_s"],
                "neighbor_builds": log["neighbor_builds"]}

    def layer(self) -> dict:
        state = self.sim.state()
        return layer(state.positions, state.velocities, self.config.physics.omega_orbit, self.config.physics.reference_radius)

    def close(self) -> None:
        self.sim.close()


def count_contacts(config: Config, directory: Path, contact_steps: int, every: int) -> dict:
    """New contacts (collisions) per particle per orbit and touching pairs per particle, from a plain-Verlet pass
    of `contact_steps` (gravity on every step, otherwise `config`) sampled every `every` contact steps."""
    config = config.replace(gravity={"respa_inner": 1}, run={"viscosity": False})
    with Simulation(config, directory, force=True, progress=False) as sim:
        state = sim.state()
        n = len(state.radii)
        start, stop = sim.lammps_step, sim.lammps_step + contact_steps
        touching = {tuple(pair) for pair in contact_pairs(state.positions, state.radii,
                                                          ShearLattice.from_edges(state.box_edges))[0]}
        new, sampled_pairs, samples = 0, 0, 0
        for _ in range(contact_steps // every):
            sim.lmp.command(f"run {every} start {start} stop {stop} pre no post no")
            state = sim.state()
            now = {tuple(pair) for pair in contact_pairs(state.positions, state.radii,
                                                         ShearLattice.from_edges(state.box_edges))[0]}
            new += len(now - touching)
            sampled_pairs += len(now)
            samples += 1
            touching = now
        orbits = samples * every / config.contact_steps_per_orbit
    return {"contact_steps": samples * every, "sample_every": every, "new_contacts": new,
            "collisions_per_particle_per_orbit": new / n / orbits,
            "touching_per_particle": 2.0 * sampled_pairs / samples / n}


# ---- REBOUND ---------------------------------------------------------------------------------------------------
_RESTITUTION_C = """double ringlmp_bench_restitution(const void* sim, double speed) {
    (void)sim; (void)speed; return %r; }
""" % RESTITUTION


def constant_restitution(workdir: Path):
    """A C function pointer returning RESTITUTION for REBOUND's coefficient_of_restitution (None without cc)."""
    import rebound.simulation as rs
    compiler = shutil.which("cc") or shutil.which("gcc")
    if compiler is None:
        return None
    source, library = workdir / "restitution.c", workdir / "librestitution.so"
    source.write_text(_RESTITUTION_C)
    subprocess.run([compiler, "-O2", "-shared", "-fPIC", str(source), "-o", str(library)], check=True)
    prototype = dict(rs.Simulation._fields_)["_coefficient_of_restitution"]
    lib = ctypes.CDLL(str(library))
    return prototype(("ringlmp_bench_restitution", lib)), lib


class ReboundCase:
    """REBOUND's shearing-sheet setup on a ringlmp frame (see the module docstring), advanced by timed sim.steps."""

    def __init__(self, frame, radii, masses, omega: float, restitution_pointer):
        sim = ringlmp_rebound.to_simulation(frame.positions_hill, frame.velocities_hill, radii, masses,
                                            frame.box_edges_hill, frame.time, omega, self_gravity=True)
        radius = float(np.mean(radii))
        sim.N_ghost_x = sim.N_ghost_y = REBOUND_GHOSTS
        sim.opening_angle2 = REBOUND_OPENING_ANGLE2
        sim.softening = REBOUND_SOFTENING
        sim.collision = "tree"
        sim.collision_resolve = "hardsphere"
        sim.minimum_collision_velocity = 1e-3 * omega * radius
        self.restitution = restitution_pointer
        self._set_restitution(sim)
        sim.dt = 2.0 * math.pi / omega / REBOUND_STEPS_PER_ORBIT
        self.sim, self.omega, self.radius = sim, omega, radius

    def _set_restitution(self, sim) -> None:
        if self.restitution is None:
            sim.coefficient_of_restitution = lambda _sim, _speed: RESTITUTION
        else:
            sim._coefficient_of_restitution = self.restitution[0]

    def advance(self, orbits: float) -> dict:
        steps = max(1, math.ceil(orbits * REBOUND_STEPS_PER_ORBIT))
        collisions = self.sim.collisions_log_n
        started = time.process_time()
        self.sim.steps(steps)
        cpu = time.process_time() - started
        return {"cpu_s": cpu, "orbits": steps / REBOUND_STEPS_PER_ORBIT,
                "collisions": self.sim.collisions_log_n - collisions}

    def split(self, orbits: float) -> dict:
        """CPU s per orbit of gravity alone (collisions off) and collisions alone (gravity off), on copies."""
        out = {}
        for name, change in (("gravity_only", {"collision": "none"}), ("collisions_only", {"gravity": "none"})):
            with warnings.catch_warnings():  # a copy goes through REBOUND's binary format, which resets function
                warnings.simplefilter("ignore", RuntimeWarning)  # pointers (and warns so): set them again
                copy = self.sim.copy()
            copy.collision_resolve = "hardsphere"
            self._set_restitution(copy)
            for key, value in change.items():
                setattr(copy, key, value)
            steps = max(1, math.ceil(orbits * REBOUND_STEPS_PER_ORBIT))
            started = time.process_time()
            copy.steps(steps)
            out[name] = (time.process_time() - started) * REBOUND_STEPS_PER_ORBIT / steps
        return out

    def layer(self) -> dict:
        frame = ringlmp_rebound.frame_from_simulation(self.sim)
        return layer(frame.positions, frame.velocities, self.omega, self.radius)


# ---- the benchmark ---------------------------------------------------------------------------------------------
def summarise(runs: list[dict]) -> dict:
    """Best-of and spread of CPU s per orbit over the timed runs; per-orbit breakdown of the best run."""
    per_orbit = [r["cpu_s"] / r["orbits"] for r in runs]
    best = runs[int(np.argmin(per_orbit))]
    out = {"cpu_s_per_orbit_best": min(per_orbit), "cpu_s_per_orbit_median": float(np.median(per_orbit)),
           "cpu_s_per_orbit_max": max(per_orbit), "cpu_s_per_orbit_all": per_orbit,
           "orbits_per_run": best["orbits"], "runs": len(runs)}
    if "sections_s" in best:
        scale = best["cpu_fraction"] / best["orbits"]
        out["sections_cpu_s_per_orbit"] = {k: best["sections_s"].get(k, 0.0) * scale for k in SECTIONS}
        out["loop_cpu_s_per_orbit"] = best["loop_s"] * scale
        out["neighbor_builds_per_orbit"] = (best["neighbor_builds"] or 0) / best["orbits"]
    if "collisions" in best:
        out["collisions_per_run"] = [r["collisions"] for r in runs]
    return out


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--orbits", type=float, default=0.04, help="orbits per timed run (>= 0.02)")
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--warmup", type=float, default=0.005, help="untimed orbits per case before timing")
    parser.add_argument("--settle-orbits", type=float, default=1.0)
    parser.add_argument("--state-dir", type=Path, default=Path(tempfile.gettempdir()) / "ringlmp-bench-rebound-state",
                        help="run folder of the settled state (made once, reused)")
    parser.add_argument("--count-steps", type=int, default=1200, help="contact steps of the collision count pass")
    parser.add_argument("--count-every", type=int, default=4, help="contact steps between contact samples")
    parser.add_argument("--json", type=Path, help="write the results here")
    args = parser.parse_args(argv)
    host = machine()
    state_path = settled_state(args.state_dir.resolve(), args.settle_orbits)
    trajectory = Trajectory(state_path)
    if not trajectory.has_mass:
        raise SystemExit(f"{state_path}: no particle masses")
    frame = trajectory[len(trajectory) - 1]
    base = patch_config(1.0, viscosity=False, initial_state=state_path)
    omega, radius = base.physics.omega_orbit, base.physics.reference_radius
    start_layer = layer(frame.positions_hill, frame.velocities_hill, omega, radius)
    start_layer["wave_m"], start_layer["pitch_deg"] = dominant_wave(frame.positions_hill, trajectory.mass,
                                                                    frame.lattice)
    results = {"machine": host, "n_particles": base.physics.n_particles, "settled_orbits": args.settle_orbits,
               "start_layer": start_layer, "orbits_per_run": args.orbits, "repeat": args.repeat, "cases": {}}
    with tempfile.TemporaryDirectory() as tmp:
        workdir = Path(tmp)
        restitution = constant_restitution(workdir)
        results["rebound"] = {"version": __import__("rebound").__version__,
                              "restitution": "C function" if restitution else "Python callback",
                              "opening_angle2": REBOUND_OPENING_ANGLE2, "ghost_boxes": REBOUND_GHOSTS,
                              "steps_per_orbit": REBOUND_STEPS_PER_ORBIT, "softening_m": REBOUND_SOFTENING}
        cases = {"rebound": ReboundCase(frame, trajectory.radius, trajectory.mass, omega, restitution)}
        for softening in (1.0, PRESET_SOFTENING):
            # the default run control (viscosity on), without it, and without gravity (the contact stepping alone)
            for suffix, options in (("", {}), ("_viscosity", {"viscosity": True}),
                                    ("_nogravity", {"self_gravity": False})):
                name = f"ringlmp_s{softening:g}{suffix}"
                config = patch_config(softening, initial_state=state_path, **{"viscosity": False, **options})
                cases[name] = RinglmpCase(config, workdir / name)
        samples = {name: [] for name in cases}
        for case in cases.values():
            case.advance(args.warmup)
        for repeat in range(args.repeat):
            order = list(cases) if repeat % 2 == 0 else list(reversed(cases))
            for name in order:
                samples[name].append(cases[name].advance(args.orbits))
                print(f"  {name:22s} {samples[name][-1]['cpu_s'] / samples[name][-1]['orbits']:8.1f} CPU s/orbit",
                      flush=True)
        results["rebound"]["split_cpu_s_per_orbit"] = cases["rebound"].split(args.orbits)
        for name, case in cases.items():
            entry = summarise(samples[name])
            entry["layer_end"] = case.layer()
            entry["orbits_simulated"] = args.warmup + sum(r["orbits"] for r in samples[name])
            if isinstance(case, RinglmpCase):
                cfg = case.config
                entry.update(softening=cfg.physics.contact.softening, viscosity=cfg.run.viscosity,
                             respa_inner=case.respa_inner, contact_dt_s=cfg.contact_timestep,
                             contact_steps_per_orbit=cfg.contact_steps_per_orbit,
                             gravity_evaluations_per_orbit=case.schedule.lammps_steps_per_orbit
                             if cfg.physics.gravity.enabled else 0.0)
                entry["loop_us_per_particle_step"] = (1e6 * entry["loop_cpu_s_per_orbit"]
                                                      / (cfg.physics.n_particles * cfg.contact_steps_per_orbit))
                case.close()
            else:
                collisions = sum(r["collisions"] for r in samples[name])
                orbits = sum(r["orbits"] for r in samples[name])
                entry.update(steps_per_orbit=REBOUND_STEPS_PER_ORBIT,
                             gravity_evaluations_per_orbit=REBOUND_STEPS_PER_ORBIT,
                             collisions_per_particle_per_orbit=collisions / base.physics.n_particles / orbits)
            results["cases"][name] = entry
        for softening in (1.0, PRESET_SOFTENING):
            name = f"ringlmp_s{softening:g}"
            config = patch_config(softening, viscosity=False, initial_state=state_path)
            counted = count_contacts(config, workdir / f"count_{name}", args.count_steps, args.count_every)
            results["cases"][name]["contacts"] = counted
    rebound_cost = results["cases"]["rebound"]["cpu_s_per_orbit_best"]
    for name, entry in results["cases"].items():
        entry["over_rebound"] = entry["cpu_s_per_orbit_best"] / rebound_cost
    if args.json:
        args.json.write_text(json.dumps(results, indent=1))
    print(markdown(results))
    return 0


def markdown(results: dict) -> str:
    """The tables of benchmarks/RESULTS.md's REBOUND section."""
    host, cases = results["machine"], results["cases"]
    lines = [f"Machine: {host['cpu_model']}, {host['cores']} cores, load average at start "
             f"{', '.join(f'{x:.1f}' for x in host['load_average_at_start'])}; {host['date_utc']}, commit "
             f"{host['commit']}; {results['n_particles']} particles, {results['repeat']} timed runs of "
             f"{results['orbits_per_run']:g} orbit per case (REBOUND {results['rebound']['version']}, restitution "
             f"{results['rebound']['restitution']}).", "",
             "| case | CPU s / orbit (best) | median, max | / REBOUND | steps / orbit | gravity evals / orbit | "
             "collisions / particle / orbit | σ_x, σ_y, σ_z (ΩR) at end |", "|" + "---|" * 8]
    for name, e in cases.items():
        steps = e.get("contact_steps_per_orbit", e.get("steps_per_orbit"))
        collisions = e.get("collisions_per_particle_per_orbit", e.get("contacts", {}).get(
            "collisions_per_particle_per_orbit"))
        layer_end = e["layer_end"]
        lines.append(f"| {name} | {e['cpu_s_per_orbit_best']:.1f} | {e['cpu_s_per_orbit_median']:.1f}, "
                     f"{e['cpu_s_per_orbit_max']:.1f} | {e['over_rebound']:.2f} | {steps:.4g} | "
                     f"{e['gravity_evaluations_per_orbit']:.4g} | "
                     + (f"{collisions:.1f}" if collisions is not None else "–")
                     + f" | {layer_end['sigma_x']:.2f}, {layer_end['sigma_y']:.2f}, {layer_end['sigma_z']:.2f} |")
    start = results["start_layer"]
    lines += ["", f"Start state: σ_x, σ_y, σ_z = {start['sigma_x']:.2f}, {start['sigma_y']:.2f}, "
              f"{start['sigma_z']:.2f} ΩR, rms height {start['height']:.2f} R, strongest surface-density wave "
              f"{start['wave_m']:.0f} m at {start['pitch_deg']:.0f}° pitch.", "",
              "| ringlmp case | loop | " + " | ".join(SECTIONS) + " | builds / orbit | loop µs / particle-step |",
              "|" + "---|" * 10]
    for name, e in cases.items():
        if "sections_cpu_s_per_orbit" in e:
            s = e["sections_cpu_s_per_orbit"]
            lines.append(f"| {name} | {e['loop_cpu_s_per_orbit']:.1f} | "
                         + " | ".join(f"{s[k]:.1f}" for k in SECTIONS) + f" | {e['neighbor_builds_per_orbit']:.0f} | "
                         f"{e['loop_us_per_particle_step']:.3f} |")
    split = results["rebound"]["split_cpu_s_per_orbit"]
    lines += ["", f"REBOUND alone: gravity only {split['gravity_only']:.1f}, collisions only "
              f"{split['collisions_only']:.1f} CPU s per orbit."]
    for name, e in cases.items():
        if "contacts" in e:
            c = e["contacts"]
            lines.append(f"{name}: {c['new_contacts']} new contacts in {c['contact_steps']} contact steps "
                         f"(sampled every {c['sample_every']}), touching pairs per particle "
                         f"{c['touching_per_particle']:.3f}.")
    return "\n".join(lines) + "\n"


if __name__ == "__main__":
    raise SystemExit(main())
