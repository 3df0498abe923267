"""Issue 18's dilute target: full physics against the strict floor, a bare LAMMPS `pair granular` run.

full            the default physics deck (fused contacts + bridge cohesion 1 Pa, PPPM gravity 1e-3 under rRESPA,
                fix hill, the viscosity measurement on: what `ringlmp run` does)
full_novisc     the same with `[run] viscosity = false`
granular_floor  the same particles with LAMMPS alone: `pair granular` (the paper's contact model, no cohesion), an
                orthogonal periodic box (no fix deform), `fix nve/sphere` (no Hill terms), no gravity, Verlet,
                LAMMPS's own rebuild check
All run side by side, interleaved, best of --repeats (CPU-corrected µs per particle per contact step, one core).
Not a test. Usage: python benchmarks/bench_floor.py [--n 2000 8000] [--contact-steps 20000] [--repeats 3]
"""
from __future__ import annotations

import argparse
import re
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
from bench_performance import default_physics, machine, side_by_side, timed_deck, without_hill  # noqa: E402

from ringlmp.engine import deck as deck_module  # noqa: E402
from ringlmp.model.plan import make_plan  # noqa: E402
from ringlmp.lifecycle.simulation import Simulation  # noqa: E402


def granular_floor_text(config) -> str:
    """The bare LAMMPS deck of `config`'s particles (see the module docstring)."""
    bare = config.replace(gravity={"enabled": False, "respa_inner": 1}, cohesion={"model": "none", "strength": 0.0},
                          run={"contact_kernel": "granular", "viscosity": False})
    text = without_hill(deck_module.render_deck(make_plan(bare), standalone=True))
    text = re.sub(r"^fix\s+shear\s+all\s+deform.*$", "", text, flags=re.M)
    return text.replace("read_data       initial.data", "read_data       initial.data\nchange_box      all ortho")


def bench(n_target: int, contact_steps: int, repeats: int, workdir: Path) -> dict:
    config = default_physics(n_target)
    directory = workdir / f"n{config.physics.n_particles}"
    full = Simulation(config, directory, progress=False).render().read_text()
    novisc = deck_module.render_deck(make_plan(config.replace(run={"viscosity": False})), standalone=True)
    m = make_plan(config).respa_inner
    outer = max(2, contact_steps // m)
    cases = {"full": (timed_deck(full, outer), m, 1), "full_novisc": (timed_deck(novisc, outer), m, 1),
             "granular_floor": (timed_deck(granular_floor_text(config), outer * m), 1, 1)}
    return {"n_particles": config.physics.n_particles, "respa_inner": m, "cases": side_by_side(directory, cases, repeats)}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, nargs="+", default=[2000, 8000])
    parser.add_argument("--contact-steps", type=int, default=20000)
    parser.add_argument("--repeats", type=int, default=3)
    args = parser.parse_args()
    info = machine()
    print(f"Machine: {info['cpu_model']}, {info['cores']} cores, load average at start "
          f"{', '.join(f'{x:.1f}' for x in info['load_average_at_start'])}; {info['date_utc']}; commit {info['commit']}\n")
    print("| N | M | case | µs cpu | Pair | Neigh | Comm | Modify | Kspace | full / granular floor (cpu) |")
    print("|---|---|---|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as tmp:
        for n in args.n:
            result = bench(n, args.contact_steps, args.repeats, Path(tmp))
            floor = result["cases"]["granular_floor"]["us_cpu"]
            for name, case in result["cases"].items():
                sections = case["sections_us"]
                print(f"| {result['n_particles']} | {result['respa_inner'] if name != 'granular_floor' else 1} | "
                      f"{name} | {case['us_cpu']:.3f} | "
                      + " | ".join(f"{sections.get(key, 0.0):.3f}" for key in ("Pair", "Neigh", "Comm", "Modify",
                                                                              "Kspace"))
                      + f" | {case['us_cpu'] / floor:.2f} |", flush=True)


if __name__ == "__main__":
    main()
