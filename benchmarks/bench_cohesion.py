"""Cost of the paper's constant-force cohesion: plugin pair cohesion/bridge vs pair lepton/sphere, each on top of
plain pair granular, for a dense random gas of equal spheres (units si, one rank).

Usage: python benchmarks/bench_cohesion.py [--cells 16] [--steps 400] [--repeat 3]
Prints microseconds per particle-step for each variant and the overhead of each cohesion style over granular.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "contacts"))

import numpy as np  # noqa: E402

from lammps_two_body import new_lammps  # noqa: E402  (plugin loading shared with the tests)
from ringlmp.config import from_dict  # noqa: E402
from ringlmp.engine.deck import contact_commands  # noqa: E402


def lepton_expression(strength: float, beta: float) -> str:
    """E(r) = -F_C (radi + radj - r) while overlapping, F_C = c 4 (beta radi radj / (radi + radj))^2."""
    return (f"-step(radi+radj-r)*{strength!r}*4*({beta!r}*radi*radj/(radi+radj))^2*(radi+radj-r)")


def run_variant(variant: str, cells: int, steps: int) -> float:
    config = from_dict({"cohesion": {"model": "bridge", "strength": 2.0}, "gravity": {"enabled": False}})
    granular = contact_commands(from_dict({"gravity": {"enabled": False}}))
    bridge = contact_commands(config)
    lmp = new_lammps()
    lmp.commands_string(f"""
units si
atom_style sphere
boundary p p p
lattice sc 2.05
region box block 0 {cells} 0 {cells} 0 {cells}
create_box 1 box
create_atoms 1 box
set type 1 diameter 2.0 density 1000
comm_modify vel yes
neighbor 0.3 bin
neigh_modify delay 0 every 1 check yes
""")
    n = lmp.get_natoms()
    # random velocities of order v_max = 0.01 m/s so that contacts are frequent
    velocities = lmp.numpy.extract_atom("v")
    velocities[:n] = np.random.default_rng(7).normal(0.0, 0.01, size=(n, 3))
    if variant == "granular":
        lines = granular.lines()[:-1]
    elif variant == "bridge":
        lines = bridge.lines()[:-1]
    else:
        lines = ["pair_style hybrid/overlay granular lepton/sphere 2.0",
                 f"pair_coeff {bridge.pair_coeffs[0]}",
                 f"pair_coeff * * lepton/sphere \"{lepton_expression(2.0, 0.5)}\""]
    for line in lines:
        lmp.command(line)
    lmp.command("fix integrate all nve/sphere")
    lmp.command(f"timestep {config.contact_timestep!r}")
    lmp.command("run 50")  # warm up, build neighbor lists
    start = time.perf_counter()
    lmp.command(f"run {steps}")
    elapsed = time.perf_counter() - start
    lmp.close()
    return elapsed / (steps * n) * 1e6


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cells", type=int, default=16, help="lattice cells per side (N = cells^3)")
    parser.add_argument("--steps", type=int, default=400)
    parser.add_argument("--repeat", type=int, default=3)
    args = parser.parse_args()
    results = {}
    for variant in ("granular", "bridge", "lepton"):
        results[variant] = min(run_variant(variant, args.cells, args.steps) for _ in range(args.repeat))
    base = results["granular"]
    print(f"N = {args.cells**3}, {args.steps} steps, best of {args.repeat}")
    for variant, cost in results.items():
        extra = "" if variant == "granular" else f"  overhead {100 * (cost / base - 1):+.1f}%"
        print(f"{variant:>9}: {cost:.4f} us per particle-step{extra}")


if __name__ == "__main__":
    main()
