"""Cost of the contact kernel: `hybrid/overlay granular cohesion/bridge` (run.contact_kernel "granular") vs the
fused plugin style `ring/contact` (same ContactParameters), side by side in one process on one rank, on

  dilute  -- a hot gas of unit spheres on a loose simple-cubic lattice (spacing 2.2 m, v ~ v_max), few contacts;
  clumpy  -- the compressed, sheared, cohesive (c = 7 Pa) fcc packing of tests/contacts/test_fused_contact.py
             (nearest neighbours 1.98 m apart), ~9 contacts per particle, ~10% of them sliding.

The two styles run alternately (granular, fused, granular, ...) from the same warmed-up restart file so that load
from other work on the machine hits both alike. Reported per particle-step: the Pair time of LAMMPS's timing
breakdown (its CPU time: wall x %CPU of `timer full`) and the process CPU time of the whole run; the ratio granular / fused of each (best of
--repeat).

Usage: python benchmarks/bench_contact_kernel.py [--cells 10] [--steps 300] [--repeat 5]
"""

from __future__ import annotations

import argparse
import re
import sys
import tempfile
import time
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "contacts"))

import numpy as np  # noqa: E402

from ringlmp.config import from_dict  # noqa: E402
from ringlmp.engine.deck import contact_commands, fused_contact_commands  # noqa: E402
from test_fused_contact import packing_lammps, write_packing  # noqa: E402  (the tests' clumpy state)


def write_gas(path: Path, cells: int, spacing: float = 2.2, speed: float = 0.01, seed: int = 3) -> int:
    rng = np.random.default_rng(seed)
    grid = np.arange(cells) * spacing
    points = np.array(np.meshgrid(grid, grid, grid, indexing="ij")).reshape(3, -1).T
    n = len(points)
    motion = np.hstack([rng.normal(0, speed, (n, 3)), rng.normal(0, speed, (n, 3))])
    side = cells * spacing
    atoms = "\n".join(f"{k + 1} 1 2.0 1000 {x:.17g} {y:.17g} {z:.17g}" for k, (x, y, z) in enumerate(points))
    velocities = "\n".join(f"{k + 1} " + " ".join(f"{u:.17g}" for u in row) for k, row in enumerate(motion))
    path.write_text(f"gas\n\n{n} atoms\n1 atom types\n\n0 {side!r} xlo xhi\n0 {side!r} ylo yhi\n"
                    f"0 {side!r} zlo zhi\n0 0 0 xy xz yz\n\nAtoms # sphere\n\n{atoms}\n\nVelocities\n\n{velocities}\n")
    return n


def instance(commands, source: str, timestep: float, log: Path | None = None):
    """The tests' sheared packing instance (test_fused_contact.packing_lammps), with atom sorting as in production
    decks and LAMMPS's full timer."""
    lmp = packing_lammps(commands, source, timestep)
    lmp.commands_string("atom_modify sort 100 0.0\nthermo 0\ntimer full")
    if log is not None:
        lmp.command(f"log {log}")
    return lmp


def timed(commands, restart: Path, timestep: float, steps: int, log: Path) -> tuple[float, float]:
    """(Pair CPU seconds, process CPU seconds) of `steps` steps from `restart`."""
    lmp = instance(commands, f"read_restart {restart}", timestep, log)
    lmp.command("run 10")    # setup and warm caches outside the timed run
    start = time.process_time()
    lmp.command(f"run {steps}")
    cpu = time.process_time() - start
    lmp.close()
    # timer full: Section | min time | avg time | max time | %varavg | %CPU | %total; the machine is shared, so
    # take the CPU time of the Pair section (wall time x %CPU), not its wall time
    row = re.findall(r"^Pair\s+\|(.*)$", log.read_text(), re.M)[-1].split("|")
    pair = float(row[1]) * float(row[4]) / 100.0
    return pair, cpu


def contacts_per_particle(commands, restart: Path, timestep: float, n: int) -> tuple[float, float]:
    import lammps
    lmp = instance(commands, f"read_restart {restart}", timestep)
    lmp.command("compute counts all pair ring/contact")
    lmp.command("thermo_style custom step pe c_counts[1] c_counts[2]")
    lmp.command("run 0 post no")
    counts = np.array(lmp.numpy.extract_compute("counts", lammps.LMP_STYLE_GLOBAL, lammps.LMP_TYPE_VECTOR))
    lmp.close()
    return 2.0 * counts[0] / n, counts[1] / max(counts[0], 1.0)


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--cells", type=int, default=10, help="fcc cells per side of the clumpy state (4 atoms each)")
    parser.add_argument("--steps", type=int, default=300)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()

    cohesive = from_dict({"cohesion": {"model": "bridge", "strength": 7.0}, "gravity": {"enabled": False}})
    styles = {"granular+bridge": contact_commands(cohesive), "ring/contact": fused_contact_commands(cohesive)}
    dt = cohesive.contact_timestep
    work = Path(tempfile.mkdtemp(prefix="bench_contact_kernel_"))
    states = {}
    gas_cells = int(round(args.cells * 2 ** (2 / 3) * 1.98 * np.sqrt(2) / 2.2))    # about as many particles
    for name, writer in (("dilute", lambda p: write_gas(p, gas_cells)),
                         ("clumpy", lambda p: write_packing(p, cells=args.cells))):
        data = work / f"{name}.data"
        n = writer(data)
        lmp = instance(styles["granular+bridge"], f"read_data {data}", dt)
        lmp.command("run 400")    # load the springs (clumpy) / let the gas collide
        lmp.command(f"write_restart {work / f'{name}.restart'}")
        lmp.close()
        states[name] = n

    print(f"{'state':8} {'N':>6} {'contacts/particle':>17} {'sliding':>8} {'style':16} "
          f"{'Pair us/p-step':>15} {'CPU us/p-step':>14}")
    summary = {}
    for name, n in states.items():
        restart = work / f"{name}.restart"
        per_contact, sliding = contacts_per_particle(styles["ring/contact"], restart, dt, n)
        best = {style: [np.inf, np.inf] for style in styles}
        for _ in range(args.repeat):
            for style, commands in styles.items():
                pair, cpu = timed(commands, restart, dt, args.steps, work / "log.lammps")
                best[style][0] = min(best[style][0], pair)
                best[style][1] = min(best[style][1], cpu)
        for style in styles:
            pair_us, cpu_us = (1e6 * t / (n * args.steps) for t in best[style])
            print(f"{name:8} {n:6d} {per_contact:17.2f} {sliding:8.2f} {style:16} {pair_us:15.4f} {cpu_us:14.4f}")
        ratio_pair = best["granular+bridge"][0] / best["ring/contact"][0]
        ratio_cpu = best["granular+bridge"][1] / best["ring/contact"][1]
        summary[name] = (ratio_pair, ratio_cpu)
    for name, (ratio_pair, ratio_cpu) in summary.items():
        print(f"{name}: granular+bridge / ring/contact = {ratio_pair:.2f}x (Pair), {ratio_cpu:.2f}x (whole run CPU)")


if __name__ == "__main__":
    main()
