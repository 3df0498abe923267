"""Cost of a size distribution: CPU time per particle per contact step of a non-self-gravitating q = 3 patch at
R_max / R_min = 4 and 10 against identical particles, with LAMMPS's single bin grid (`neighbor bin`) and with
binning by size class (`neighbor multi` + `neigh_modify collection/interval`, what ringlmp's deck uses), and the
neighbor skin 0.5 R_max (the deck's) or 0.5 R_min.

Every case has about the same N (patch size chosen for it), tau_dyn = 1.4, and starts from its own fresh initial
state (ringlmp.model.initial_state, a dense layer 7 R_max thick, dispersion Omega R_max); `--warmup` steps settle it, then `--steps` are timed. The
cases run in turn (identical, 4, 10, identical, ...) `--repeat` times and the best is kept, so load from other
work on the shared machine hits all alike; reported is process CPU time (time descheduled removed), and LAMMPS's
own `Neigh` share and neighbor count. The same deck with `bin` and `multi` is also checked to give the same
contacts: positions after the timed steps agree to round-off (different summation order only).

Usage: python benchmarks/bench_sizes.py [--n 8000] [--warmup 1000] [--steps 2000] [--repeat 2] [--json out]
"""

from __future__ import annotations

import argparse
import json
import math
import platform
import re
import tempfile
import time
from pathlib import Path

import numpy as np

from ringlmp.engine import deck
from ringlmp.io import folder_layout  # noqa: E402
from ringlmp.config import from_dict
from ringlmp.model.initial_state import initial_particles
from ringlmp.engine.runtime import CORE_STYLES, new_lammps
from ringlmp.model.plan import make_plan


def config_for(ratio: float, n_target: int):
    """A no-gravity patch with about n_target particles: identical R = 1 m (ratio 1) or R in [2/ratio, 2] m."""
    particles = {"radius": 1.0} if ratio == 1 else {"radius_min": 2.0 / ratio, "radius_max": 2.0}
    patch = {"initial_thickness": 7.0, "velocity_dispersion": 1.0}  # a dense layer from the start
    probe = from_dict({"particles": particles, "gravity": {"enabled": False},
                       "patch": {"size_m": [100.0, 100.0], **patch}})
    side = 100.0 * math.sqrt(n_target / probe.physics.n_particles)
    return from_dict({"particles": particles, "gravity": {"enabled": False},
                      "patch": {"size_m": [side, side], **patch}, "run": {"orbits": 1.0}})


def run_case(config, neighbor: str, skin_radii: float, warmup: int, steps: int, workdir: Path):
    plan = make_plan(config)
    deck.write_data_file(workdir / folder_layout.DATA_NAME, plan, initial_particles(config))
    text = deck.render_deck(plan, standalone=False, directory=workdir)
    skin = skin_radii * (config.physics.particles.smallest_radius if neighbor.endswith("rmin") else config.physics.reference_radius)
    lines = []
    for line in text.splitlines():
        if line.startswith("neighbor ") or line.startswith("neigh_modify    collection"):
            continue
        lines.append(line)
        if line.startswith("read_data"):
            if neighbor.startswith("multi") and config.physics.particles.polydisperse:
                bounds = deck.size_collections(config)
                lines.append(f"neighbor {skin!r} multi")
                lines.append(f"neigh_modify collection/interval {len(bounds)} " + " ".join(map(repr, bounds)))
            else:
                lines.append(f"neighbor {skin!r} bin")
    lmp = new_lammps(["-log", str(workdir / "log.lammps"), "-screen", "none"],
                     required_styles=tuple(CORE_STYLES) + (("fix", "hill"), ("pair", "ring/contact")))
    lmp.commands_string("\n".join(lines))
    lmp.command(f"run {warmup}")
    start = time.process_time()
    lmp.command(f"run {steps} pre no post yes")
    cpu = time.process_time() - start
    x = np.array(lmp.numpy.extract_atom("x")[: config.physics.n_particles])
    ids = np.array(lmp.numpy.extract_atom("id")[: config.physics.n_particles])
    lmp.close()
    log = (workdir / "log.lammps").read_text()
    neigh = re.findall(r"^Neigh\s*\|[^|]*\|[^|]*\|[^|]*\|\s*([0-9.eE+-]+)", log, re.M)
    neighbors = re.findall(r"Total # of neighbors = (\d+)", log)
    return {"cpu_us_per_particle_step": 1e6 * cpu / (config.physics.n_particles * steps),
            "neigh_percent": float(neigh[-1]) if neigh else math.nan,
            "neighbors_per_particle": int(neighbors[-1]) / config.physics.n_particles if neighbors else math.nan,
            "positions": x[np.argsort(ids)]}


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=8000)
    parser.add_argument("--warmup", type=int, default=1000)
    parser.add_argument("--steps", type=int, default=2000)
    parser.add_argument("--repeat", type=int, default=2)
    parser.add_argument("--json", type=Path, default=None)
    args = parser.parse_args()
    cases = [(1, "bin"), (4, "bin"), (4, "multi"), (4, "multi_rmin"), (10, "bin"), (10, "multi"),
             (10, "multi_rmin")]
    best: dict[tuple, dict] = {}
    configs = {ratio: config_for(ratio, args.n) for ratio in (1, 4, 10)}
    for _ in range(args.repeat):
        for ratio, neighbor in cases:
            with tempfile.TemporaryDirectory() as tmp:
                result = run_case(configs[ratio], neighbor, 0.5, args.warmup, args.steps, Path(tmp))
            key = (ratio, neighbor)
            if key not in best or result["cpu_us_per_particle_step"] < best[key]["cpu_us_per_particle_step"]:
                best[key] = result
    reference = best[(1, "bin")]["cpu_us_per_particle_step"]
    rows = []
    print(f"machine {platform.processor() or platform.machine()}, load {open('/proc/loadavg').read().split()[:3]}")
    print("| R_max/R_min | N | neighbor | µs cpu / particle-step | ratio to identical | Neigh % | neighbors / "
          "particle | contact steps / orbit | cost per orbit vs identical |")
    print("|---|---|---|---|---|---|---|---|---|")
    base_orbit = reference * configs[1].contact_steps_per_orbit
    for ratio, neighbor in cases:
        config, result = configs[ratio], best[(ratio, neighbor)]
        cost = result["cpu_us_per_particle_step"]
        row = dict(ratio=ratio, n=config.physics.n_particles, neighbor=neighbor, cpu_us=cost, ratio_to_identical=cost / reference,
                   neigh_percent=result["neigh_percent"], neighbors_per_particle=result["neighbors_per_particle"],
                   steps_per_orbit=config.contact_steps_per_orbit,
                   orbit_cost_ratio=cost * config.contact_steps_per_orbit / base_orbit)
        rows.append(row)
        print(f"| {ratio} | {row['n']} | {neighbor} | {cost:.3f} | {row['ratio_to_identical']:.2f} | "
              f"{row['neigh_percent']:.1f} | {row['neighbors_per_particle']:.1f} | {row['steps_per_orbit']:.4g} | "
              f"{row['orbit_cost_ratio']:.1f} |")
    for ratio in (4, 10):
        diff = np.abs(best[(ratio, "bin")]["positions"] - best[(ratio, "multi")]["positions"]).max()
        print(f"ratio {ratio}: largest position difference bin vs multi after the timed steps {diff:.3g} m")
        rows.append({"ratio": ratio, "bin_vs_multi_max_position_difference_m": float(diff)})
    if args.json:
        args.json.write_text(json.dumps({"date": time.strftime("%Y-%m-%d %H:%M:%SZ", time.gmtime()),
                                         "rows": rows}, indent=1))


if __name__ == "__main__":
    main()
