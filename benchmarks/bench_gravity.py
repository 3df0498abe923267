"""Cost of self-gravity against the contacts on the default patch, split by part, with and without rRESPA.

Runs the decks `ringlmp render` writes, side by side (bench_performance's machinery), for the default patch
(ringlmp/presets/default.toml) and optionally larger ones:
  floor      contacts only: granular + cohesion, fix nve/sphere, same sheared box, no gravity (verlet)
  nograv     contacts + fix hill (verlet)
  verlet     contacts + fix hill + gravity on every contact step ([gravity] respa_inner = 1)
  respa      contacts + fix hill + gravity every M contact steps (M from ringlmp.gravity)
Parts, in microseconds per particle per contact step on one core (CPU time):
  contacts          floor: Pair + Neigh + Comm
  Hill fix          nograv Modify - floor Modify (fix hill against fix nve/sphere)
  gravity real      Pair + Neigh + Comm of the gravity case minus those of nograv (coul/long, its list, its ghosts)
  gravity mesh      Kspace of the gravity case (PPPM: charge assignment, FFTs, Green's function, forces)
The [Gravity] target is gravity real + mesh <= contacts / 2 with rRESPA.
Not a test. Usage: python benchmarks/bench_gravity.py [--sides 50 134] [--contact-steps 16700] [--repeats 2]
Writes gravity_results.json beside this file (or --out).
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

import bench_performance as bench  # noqa: E402
from ringlmp import deck as deck_module  # noqa: E402
from ringlmp.config import load  # noqa: E402

DEFAULT_PRESET = Path(__file__).resolve().parent.parent / "ringlmp" / "presets" / "default.toml"
SECTIONS = ("Pair", "Neigh", "Comm")


def _part(case: dict, names=SECTIONS) -> float:
    return sum(case["sections_us"].get(name, 0.0) for name in names)


def parts(measured: dict[str, dict]) -> dict[str, dict[str, float]]:
    """Cost parts (µs per particle per contact step) of the verlet and respa gravity cases."""
    floor, nograv = measured["floor"], measured["nograv"]
    contacts = _part(floor)
    hill = nograv["sections_us"].get("Modify", 0.0) - floor["sections_us"].get("Modify", 0.0)
    out = {}
    for name in ("verlet", "respa"):
        case = measured[name]
        real = _part(case) - _part(nograv)
        mesh = case["sections_us"].get("Kspace", 0.0)
        out[name] = {"contacts": contacts, "hill_fix": hill, "gravity_real": real, "gravity_mesh": mesh,
                     "gravity_over_contacts": (real + mesh) / contacts, "total": case["us_cpu"]}
    return out


def bench_side(side: float, contact_steps: int, repeats: int, workdir: Path) -> dict:
    """floor / nograv / verlet / respa side by side on a side x side m default patch."""
    config = load(DEFAULT_PRESET).replace(patch={"size_m": [side, side]})
    directory = workdir / f"side{side:g}"
    texts = bench.render_cases(config, directory)
    m = deck_module.interactions(config).respa_inner
    verlet_config = config.replace(gravity={"respa_inner": 1})
    verlet_text = deck_module.render_deck(verlet_config, deck_module.interactions(verlet_config), standalone=True)
    outer = max(2, contact_steps // m)
    cases = {"floor": (bench.timed_deck(texts["floor"], outer * m), 1, 1),
             "nograv": (bench.timed_deck(texts["nograv"], outer * m), 1, 1),
             "verlet": (bench.timed_deck(verlet_text, max(2, contact_steps // 8)), 1, 1),
             "respa": (bench.timed_deck(texts["full"], outer), m, 1)}
    measured = bench.side_by_side(directory, cases, repeats)
    return {"side_m": side, "n_particles": config.n_particles, "respa_inner": m, "cases": measured,
            "parts_us": parts(measured)}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sides", type=float, nargs="+", default=[50.0, 134.0], help="patch sides, m (50: default)")
    parser.add_argument("--contact-steps", type=int, default=16700)
    parser.add_argument("--repeats", type=int, default=2)
    parser.add_argument("--out", type=Path, default=Path(__file__).resolve().parent)
    args = parser.parse_args(argv)
    workdir = Path(tempfile.mkdtemp(prefix="ringlmp-gravity-bench-"))
    results = {"machine": bench.machine(), "sides": []}
    print("µs per particle per contact step, 1 rank, CPU time")
    print(f"{'side m':>7} {'N':>6} {'M':>4} {'case':<7} {'contacts':>9} {'Hill fix':>9} {'grav real':>10} "
          f"{'grav mesh':>10} {'grav/contacts':>14} {'total':>7}")
    for side in args.sides:
        result = bench_side(side, args.contact_steps, args.repeats, workdir)
        results["sides"].append(result)
        for name, p in result["parts_us"].items():
            print(f"{side:7.0f} {result['n_particles']:6d} {result['respa_inner'] if name == 'respa' else 1:4d} "
                  f"{name:<7} {p['contacts']:9.3f} {p['hill_fix']:9.3f} {p['gravity_real']:10.3f} "
                  f"{p['gravity_mesh']:10.3f} {p['gravity_over_contacts']:14.2f} {p['total']:7.3f}", flush=True)
    (args.out / "gravity_results.json").write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
