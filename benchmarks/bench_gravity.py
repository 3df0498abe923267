"""Cost of self-gravity against the contacts on the default patch, split by part, with and without rRESPA.

Runs the decks `ringlmp render` writes, side by side (bench_performance's machinery), for the default patch
(ringlmp/presets/default.toml) and optionally larger ones:
  floor      contacts only: granular + cohesion, fix nve/sphere, LAMMPS's own rebuild check, no gravity (verlet)
  nograv     contacts + fix hill (verlet): the production deck without gravity
  verlet     contacts + fix hill + gravity on every contact step ([gravity] respa_inner = 1)
  respa      contacts + fix hill + gravity every M contact steps (M from ringlmp.model.gravity)
  respa_2M   the same with 2M: the parts that do not fall by 2 are paid per contact step, whatever M
Parts, in microseconds per particle per contact step on one core (CPU time):
  contacts          nograv: Pair + Neigh + Comm (contacts_floor: the same for the floor deck)
  Hill fix          nograv Modify - floor Modify (fix hill against fix nve/sphere)
  gravity pair      Pair of the gravity case - Pair of nograv (the coul/long loop, once per outer step)
  gravity lists     Neigh of the gravity case - Neigh of nograv (the coul/long list and its rebuilds)
  gravity ghosts    Comm of the gravity case - Comm of nograv (its ghost shell, sent on every contact step)
  gravity mesh      Kspace of the gravity case (PPPM: charge assignment, FFTs, forces)
  gravity setup     Modify of the gravity case - Modify of nograv (PPPM's Green's function for the new tilt,
                    which fix hill and fix deform recompute every outer step, and the background term)
The [Gravity] target is gravity (pair + lists + ghosts + mesh + setup) <= contacts / 2 with rRESPA.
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
from ringlmp.engine import deck as deck_module  # noqa: E402
from ringlmp.config import load  # noqa: E402
from ringlmp.model.plan import make_plan  # noqa: E402

DEFAULT_PRESET = Path(__file__).resolve().parent.parent / "ringlmp" / "presets" / "default.toml"
SECTIONS = ("Pair", "Neigh", "Comm")
GRAVITY_CASES = ("verlet", "respa", "respa_2M")
# the physics docs/gravity.md's tables are measured with, fixed apart from the default patch (rho = 700, softening 4)
MEASURED_PHYSICS = {"particles": {"density": 1000.0}, "contact": {"softening": 1.0}}


def _part(case: dict, names=SECTIONS) -> float:
    return sum(case["sections_us"].get(name, 0.0) for name in names)


def _section(case: dict, name: str) -> float:
    return case["sections_us"].get(name, 0.0)


def parts(measured: dict[str, dict]) -> dict[str, dict[str, float]]:
    """Cost parts (µs per particle per contact step) of the gravity cases."""
    floor, nograv = measured["floor"], measured["nograv"]
    contacts = _part(nograv)
    hill = _section(nograv, "Modify") - _section(floor, "Modify")
    out = {}
    for name in GRAVITY_CASES:
        case = measured[name]
        p = {"contacts": contacts, "contacts_floor": _part(floor), "hill_fix": hill,
             "gravity_pair": _section(case, "Pair") - _section(nograv, "Pair"),
             "gravity_lists": _section(case, "Neigh") - _section(nograv, "Neigh"),
             "gravity_ghosts": _section(case, "Comm") - _section(nograv, "Comm"),
             "gravity_mesh": _section(case, "Kspace"),
             "gravity_setup": _section(case, "Modify") - _section(nograv, "Modify"), "total": case["us_cpu"]}
        p["gravity"] = sum(p[part] for part in ("gravity_pair", "gravity_lists", "gravity_ghosts", "gravity_mesh",
                                                "gravity_setup"))
        p["gravity_over_contacts"] = p["gravity"] / contacts
        p["gravity_over_contacts_floor"] = p["gravity"] / p["contacts_floor"]
        out[name] = p
    return out


def bench_side(side: float, contact_steps: int, repeats: int, workdir: Path) -> dict:
    """floor / nograv / verlet / respa side by side on a side x side m default patch."""
    config = load(DEFAULT_PRESET).replace(patch={"size_m": [side, side]}, **MEASURED_PHYSICS)
    directory = workdir / f"side{side:g}"
    texts = bench.render_cases(config, directory)
    m = make_plan(config).respa_inner
    def deck_with_inner(inner: int) -> str:
        """The same patch's deck with `inner` contact steps per gravity step (history springs scaled to match)."""
        changed = config.replace(gravity={"respa_inner": inner})
        return deck_module.render_deck(make_plan(changed), standalone=True)
    verlet_text = deck_with_inner(1)
    outer = max(2, contact_steps // m)
    cases = {"floor": (bench.timed_deck(texts["floor"], outer * m), 1, 1),
             "nograv": (bench.timed_deck(texts["nograv"], outer * m), 1, 1),
             "verlet": (bench.timed_deck(verlet_text, max(2, contact_steps // 8)), 1, 1),
             "respa": (bench.timed_deck(texts["full"], outer), m, 1),
             "respa_2M": (bench.timed_deck(deck_with_inner(2 * m), max(2, outer // 2)), 2 * m, 1)}
    measured = bench.side_by_side(directory, cases, repeats)
    return {"side_m": side, "n_particles": config.physics.n_particles, "respa_inner": m, "cases": measured,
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
    columns = ("contacts", "contacts_floor", "hill_fix", "gravity_pair", "gravity_lists", "gravity_ghosts",
               "gravity_mesh", "gravity_setup", "gravity", "gravity_over_contacts", "gravity_over_contacts_floor", "total")
    print(f"{'side m':>7} {'N':>6} {'M':>4} {'case':<8} " + " ".join(f"{c:>12.12}" for c in columns))
    for side in args.sides:
        result = bench_side(side, args.contact_steps, args.repeats, workdir)
        results["sides"].append(result)
        for name, p in result["parts_us"].items():
            m = {"verlet": 1, "respa": result["respa_inner"], "respa_2M": 2 * result["respa_inner"]}[name]
            print(f"{side:7.0f} {result['n_particles']:6d} {m:4d} {name:<8} "
                  + " ".join(f"{p[c]:12.4f}" for c in columns), flush=True)
    (args.out / "gravity_results.json").write_text(json.dumps(results, indent=1))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
