"""Cost of pair ring/contact's two contact laws on a clumped state: the granular law (pair granular's arithmetic,
`[contact] law = "granular"`), the pkdgrav law (pkdgrav's DoDEM, `law = "pkdgrav"`) and, optionally, the granular
law of an older build of the plugin (--old-plugin, e.g. the kernel before the pkdgrav law), side by side.

The state is a run's frame: by default benchmarks/states/clump7_s1.toml (7 Pa bridge cohesion, softening 1, 7,493
particles in clumps, its frame clump7_s1.h5 read by the config's patch.initial_state). Each case is the production
deck of that config with gravity off (ring/contact + fix hill + fix deform + fix ring/stress, Verlet, one contact
step per LAMMPS step, one rank): contacts only, as benchmarks/bench_contact_kernel.py times them.

Every repetition is a fresh Python process that loads one plugin build only: two builds define the same classes,
and loaded side by side the styles would come from one and the out-of-line methods from the other. (`import
lammps` puts ringlmp's plugin directory on LAMMPS_PLUGIN_PATH, which every new instance autoloads: the process
clears it first and checks which ringlmpplugin.so files are mapped.) It reads the frame, runs --warmup steps
untimed (the frame has no contact history: the springs load within a contact), then --steps timed steps. Cases
alternate (a, b, c, c, b, a, ...) so that load from other work on the shared cores hits all alike.

Reported per particle per contact step, in CPU time: the process CPU time of the timed run (time.process_time),
and each LAMMPS timer section's CPU time (`timer full`: avg x %CPU); wall time for reference. Min and median over
the repetitions; the ratios pkdgrav / granular, pkdgrav / granular_old and granular / granular_old (of the minima,
and the median of the per-round ratios); contacts per particle (compute contact/atom) and the fractions of
contacts at the sliding, rolling and twisting limits (compute pair ring/contact) at the start of the timed run.

Building an old plugin (same flags as a dev build; only plugins/ of that commit):
    git archive REV plugins | tar -x -C /tmp/oldplugin/src, then for each plugins/*.cpp:
    g++ -std=c++17 -O3 -Wall -fPIC -DLAMMPS_SMALLBIG -Iplugins -I<lammps include> -I<mpi include> -c ... and
    g++ -shared -Wl,--allow-shlib-undefined -o /tmp/oldplugin/ringlmpplugin.so *.o
    (the include directories: python plugins/locate_lammps.py)

Usage: python benchmarks/bench_contact_laws.py [--state TOML] [--steps 4000] [--warmup 300] [--repeat 5]
       [--plugin SO] [--old-plugin SO] [--profile DIR] [--json FILE]
Not a test.
"""

from __future__ import annotations

import argparse
import hashlib
import json
import os
import re
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
sys.path.insert(0, str(HERE))
sys.path.insert(0, str(HERE.parent))  # the source checkout

from bench_performance import machine  # noqa: E402
from ringlmp import load  # noqa: E402
from ringlmp.engine import deck  # noqa: E402
from ringlmp.io import folder_layout  # noqa: E402
from ringlmp.model.initial_state import initial_particles  # noqa: E402
from ringlmp.model.plan import make_plan  # noqa: E402
from ringlmp.engine.plugin import PLUGIN_FILENAME as PLUGIN_NAME, plugin_file  # noqa: E402

DEFAULT_STATE = HERE / "states" / "clump7_s1.toml"
SECTIONS = ("Pair", "Neigh", "Comm", "Modify", "Output", "Other")
# touching neighbours per particle and ring/contact's counts (contacts, at the sliding, rolling, twisting limits);
# afterwards the deck's own thermo lines again, so the timed run prints what the production deck prints
PROBE = ("compute probe_touch all contact/atom",
         "compute probe_mean all reduce ave c_probe_touch",
         "compute probe_counts all pair ring/contact",
         "thermo_style custom step c_probe_mean c_probe_counts[1] c_probe_counts[2] c_probe_counts[3] "
         "c_probe_counts[4]",
         "run 0 post no")
UNPROBE = ("uncompute probe_counts", "uncompute probe_mean", "uncompute probe_touch")


# ---- the cases --------------------------------------------------------------------------------------------------
def write_cases(state: Path, directory: Path, plugin: Path, old_plugin: Path | None
                ) -> tuple[dict[str, tuple[Path, Path]], dict]:
    """Decks of each case in `directory` and the frame they read (initial.data): {case: (deck, plugin)} and the
    state's description."""
    config = load(state).replace(gravity={"enabled": False})
    plans = {law: make_plan(config.replace(contact={"law": law})) for law in ("granular", "pkdgrav")}
    deck.write_data_file(directory / folder_layout.DATA_NAME, plans["granular"], initial_particles(config))
    decks = {}
    for law, plan in plans.items():
        text = deck.render_deck(plan, standalone=False, directory=directory)
        # no checkpoints while timing; everything else as the production deck
        decks[law] = directory / f"{law}.lmp"
        decks[law].write_text("\n".join(line for line in text.splitlines() if not line.startswith("restart")) + "\n")
    cases = {"granular": (decks["granular"], plugin), "pkdgrav": (decks["pkdgrav"], plugin)}
    if old_plugin is not None:
        cases["granular_old"] = (decks["granular"], old_plugin)
    described = {"state": str(state), "n_particles": config.physics.n_particles, "cohesion_pa": config.physics.cohesion.strength,
                 "softening": config.physics.contact.softening, "contact_dt_s": plans["granular"].schedule.contact_dt,
                 "pair_styles": {law: next(line for line in path.read_text().splitlines()
                                           if line.startswith("pair_style")) for law, path in decks.items()}}
    return cases, described


# ---- one repetition, in its own process ---------------------------------------------------------------------------
def timer_sections(log_text: str) -> dict[str, dict[str, float]]:
    """{section: {"wall": avg s, "cpu": avg s x %CPU}} of the last `timer full` breakdown in a LAMMPS log."""
    block = log_text[log_text.rfind("MPI task timing breakdown"):]
    sections = {}
    for name in SECTIONS:
        match = re.search(rf"^{name}\s*\|(.*)$", block, flags=re.M)
        if match is None:
            continue
        columns = [column.strip() for column in match.group(1).split("|")]
        # min | avg | max | %varavg | %CPU | %total (Other: avg and %total only)
        wall = float(columns[1])
        cpu_percent = float(columns[4]) if len(columns) > 4 and columns[4] else 100.0
        sections[name] = {"wall": wall, "cpu": wall * cpu_percent / 100.0}
    return sections


def probe(lmp, thermo_lines: list[str]) -> dict[str, float]:
    """Contacts per particle and the fractions of contacts at the limits, now (a `run 0`); then `thermo_lines`."""
    import lammps
    for line in PROBE:
        lmp.command(line)
    touching = float(lmp.numpy.extract_compute("probe_mean", lammps.LMP_STYLE_GLOBAL, lammps.LMP_TYPE_SCALAR))
    # a copy: the array is LAMMPS's own memory, freed by uncompute
    counts = [float(value) for value in lmp.numpy.extract_compute("probe_counts", lammps.LMP_STYLE_GLOBAL,
                                                                    lammps.LMP_TYPE_VECTOR)]
    contacts = max(counts[0], 1.0)
    for line in (*thermo_lines, *UNPROBE):
        lmp.command(line)
    return {"contacts_per_particle": touching, "sliding": counts[1] / contacts, "rolling": counts[2] / contacts,
            "twisting": counts[3] / contacts}


def loaded_plugins() -> list[str]:
    """Files named ringlmpplugin.so mapped into this process."""
    with open("/proc/self/maps") as maps:
        return sorted({line.split()[-1] for line in maps if line.rstrip().endswith(PLUGIN_NAME)})


def repetition(deck_path: Path, plugin: Path, log: Path, warmup: int, steps: int) -> dict:
    """Run the deck with `plugin`, `warmup` steps untimed and `steps` timed; CPU and wall seconds of the timed run,
    its timer sections, the state at its start and the total kinetic and potential energy at its end (J; the
    deck's thermo is not normalised)."""
    from ringlmp.engine.runtime import lammps_module
    lammps = lammps_module()
    # importing lammps put ringlmp's plugin directory (its entry point) on LAMMPS_PLUGIN_PATH, which a new
    # instance autoloads: with a second build loaded beside it, the styles would come from one and the classes'
    # out-of-line methods from the other
    os.environ["LAMMPS_PLUGIN_PATH"] = ""
    lmp = lammps.lammps(cmdargs=["-nocite", "-log", str(log), "-screen", "none"])
    lmp.command(f'plugin load "{plugin}"')
    loaded = loaded_plugins()
    if loaded != [str(plugin.resolve())] or not lmp.has_style("pair", "ring/contact"):
        raise RuntimeError(f"{plugin}: loaded plugin files {loaded}, pair ring/contact "
                           f"{'present' if lmp.has_style('pair', 'ring/contact') else 'missing'}")
    lmp.file(str(deck_path))
    lmp.command("timer full")
    lmp.command(f"run {warmup}")
    thermo_lines = [line for line in deck_path.read_text().splitlines() if line.startswith(("thermo_style",
                                                                                          "thermo_modify"))]
    start = probe(lmp, thermo_lines)
    cpu_start, wall_start = time.process_time(), time.perf_counter()
    lmp.command(f"run {steps}")
    cpu, wall = time.process_time() - cpu_start, time.perf_counter() - wall_start
    energies = {"ke_j": lmp.get_thermo("ke"), "pe_j": lmp.get_thermo("pe")}
    n = int(lmp.get_natoms())
    lmp.close()
    return {"cpu_s": cpu, "wall_s": wall, "n_particles": n, "steps": steps, "plugin": loaded[0],
            "sections_s": timer_sections(log.read_text()), "start": start, "end": energies}


def run_repetition(case: str, deck_path: Path, plugin: Path, directory: Path, warmup: int, steps: int,
                   prefix: tuple[str, ...] = ()) -> dict:
    """One repetition in a fresh process (after `prefix`, e.g. perf record)."""
    log = directory / f"{case}.log"
    command = [*prefix, sys.executable, __file__, "--repetition", str(deck_path), str(plugin), str(log),
               str(warmup), str(steps)]
    # one thread: numpy's and scipy's OpenBLAS pools would otherwise spin beside LAMMPS and count in process time
    environment = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
    result = subprocess.run(command, capture_output=True, text=True, cwd=directory, env=environment)
    if result.returncode != 0:
        raise RuntimeError(f"{case}: repetition failed:\n{result.stderr[-3000:]}")
    return json.loads(result.stdout.strip().splitlines()[-1])


# ---- the measurement --------------------------------------------------------------------------------------------
def per_particle_step(sample: dict) -> dict[str, float]:
    """µs per particle per contact step: process CPU, wall and each section's CPU time."""
    scale = 1e6 / (sample["n_particles"] * sample["steps"])
    costs = {"cpu": sample["cpu_s"] * scale, "wall": sample["wall_s"] * scale}
    costs.update({name: times["cpu"] * scale for name, times in sample["sections_s"].items()})
    return costs


def summarise(samples: list[dict]) -> dict:
    """Min and median of each cost over the repetitions, every repetition's costs, start states and end energies."""
    costs = [per_particle_step(sample) for sample in samples]
    keys = costs[0].keys()
    return {"us_min": {key: min(c[key] for c in costs) for key in keys},
            "us_median": {key: statistics.median(c[key] for c in costs) for key in keys},
            "us_repeats": costs, "start": [s["start"] for s in samples], "end": [s["end"] for s in samples]}


def ratios(results: dict, numerator: str, denominator: str) -> dict | None:
    """numerator / denominator of the whole-step CPU and of Pair: of the minima, and the median of the per-round
    ratios (the rounds are side by side, so this one cancels slow drifts of the load)."""
    if numerator not in results or denominator not in results:
        return None
    top, bottom = results[numerator], results[denominator]
    out = {}
    for key in ("cpu", "Pair"):
        rounds = [x[key] / y[key] for x, y in zip(top["us_repeats"], bottom["us_repeats"])]
        out[key] = {"of_minima": top["us_min"][key] / bottom["us_min"][key],
                    "median_of_rounds": statistics.median(rounds), "rounds": rounds}
    return out


def profile(cases: dict, directory: Path, profile_dir: Path, warmup: int, steps: int, top: int = 25) -> dict:
    """Each case once under `perf record` (cpu-clock, 2 kHz); its top symbols [(% of samples, object, symbol)] and
    the full report in profile_dir/<case>.txt."""
    profile_dir.mkdir(parents=True, exist_ok=True)
    tops = {}
    for case, (deck_path, plugin) in cases.items():
        data = profile_dir / f"{case}.perf.data"
        run_repetition(case, deck_path, plugin, directory, warmup, steps,
                       prefix=("perf", "record", "-q", "-e", "cpu-clock", "-F", "2000", "-o", str(data), "--"))
        report = subprocess.run(["perf", "report", "-i", str(data), "--stdio", "--no-children", "--sort", "dso,sym",
                                 "--percent-limit", "0.3"], capture_output=True, text=True, check=True).stdout
        (profile_dir / f"{case}.txt").write_text(report)
        rows = [(float(m.group(1)), m.group(2), m.group(3).strip()) for m in
                (re.match(r"^\s*([\d.]+)%\s+(\S+)\s+\[[.k]\]\s+(.*)$", line) for line in report.splitlines()) if m]
        tops[case] = rows[:top]
    return tops


def markdown(result: dict) -> str:
    host, state, cases = result["machine"], result["state"], result["cases"]
    lines = [f"Machine: {host['cpu_model']}, {host['cores']} cores, load average at start "
             f"{', '.join(f'{x:.1f}' for x in host['load_average_at_start'])}; {host['date_utc']}, commit "
             f"{host['commit']}. {state['n_particles']} particles, {result['steps']} timed steps after "
             f"{result['warmup']}, {result['repeat']} rounds.", "",
             "| case | contacts/particle | sliding, rolling, twisting | CPU min | CPU median | "
             + " | ".join(f"{s} min" for s in SECTIONS) + " | Pair median | wall min |",
             "|" + "---|" * (7 + len(SECTIONS))]
    for name, case in cases.items():
        start = case["start"][0]
        low, mid = case["us_min"], case["us_median"]
        lines.append(f"| {name} | {start['contacts_per_particle']:.2f} | {start['sliding']:.3f}, "
                     f"{start['rolling']:.3f}, {start['twisting']:.3f} | {low['cpu']:.4f} | {mid['cpu']:.4f} | "
                     + " | ".join(f"{low.get(s, 0.0):.4f}" for s in SECTIONS)
                     + f" | {mid['Pair']:.4f} | {low['wall']:.4f} |")
    lines.append("")
    for label, ratio in result["ratios"].items():
        if ratio is not None:
            lines.append(f"- {label}: whole step {ratio['cpu']['of_minima']:.3f} (minima), "
                         f"{ratio['cpu']['median_of_rounds']:.3f} (median of rounds); Pair "
                         f"{ratio['Pair']['of_minima']:.3f}, {ratio['Pair']['median_of_rounds']:.3f}")
    for case, rows in result.get("profiles", {}).items():
        lines += ["", f"perf, {case}: top symbols (% of samples)", ""]
        lines += [f"- {pct:.1f} % {dso} {symbol}" for pct, dso, symbol in rows[:15]]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--state", type=Path, default=DEFAULT_STATE, help="a config whose patch.initial_state is the "
                        "frame to start from")
    parser.add_argument("--steps", type=int, default=4000, help="timed contact steps per repetition")
    parser.add_argument("--warmup", type=int, default=300, help="untimed contact steps before them")
    parser.add_argument("--repeat", type=int, default=5, help="rounds (each case once per round)")
    parser.add_argument("--plugin", type=Path, help="the build of ringlmpplugin.so for the cases granular and "
                        "pkdgrav (default: the checkout's, ringlmp.engine.plugin.plugin_file())")
    parser.add_argument("--old-plugin", type=Path, help="another build of ringlmpplugin.so: its granular law is the "
                        "case granular_old")
    parser.add_argument("--profile", type=Path, help="also profile each case once with perf; reports go here")
    parser.add_argument("--json", type=Path, help="write the results here too")
    parser.add_argument("--repetition", nargs=5, metavar=("DECK", "PLUGIN", "LOG", "WARMUP", "STEPS"),
                        help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.repetition:
        deck_path, plugin, log, warmup, steps = args.repetition
        print(json.dumps(repetition(Path(deck_path), Path(plugin), Path(log), int(warmup), int(steps))))
        return 0
    plugin = args.plugin or plugin_file()
    for option, path in (("--plugin", plugin), ("--old-plugin", args.old_plugin)):
        if path is not None and not path.is_file():
            parser.error(f"{option} {path}: no such file")
    host = machine()
    with tempfile.TemporaryDirectory(prefix="bench_contact_laws_") as tmp:
        directory = Path(tmp)
        cases, state = write_cases(args.state.resolve(), directory, plugin.resolve(),
                                    args.old_plugin.resolve() if args.old_plugin else None)
        samples: dict[str, list] = {name: [] for name in cases}
        for round_index in range(args.repeat):
            order = list(cases) if round_index % 2 == 0 else list(reversed(cases))
            for name in order:
                deck_path, case_plugin = cases[name]
                samples[name].append(run_repetition(name, deck_path, case_plugin, directory, args.warmup,
                                                    args.steps))
                print(f"round {round_index + 1} {name}: {per_particle_step(samples[name][-1])['cpu']:.4f} µs cpu",
                      file=sys.stderr, flush=True)
        measured = {name: summarise(values) for name, values in samples.items()}
        result = {"machine": host, "state": state, "steps": args.steps, "warmup": args.warmup,
                  "repeat": args.repeat,
                  "plugins": {name: {"path": str(path), "sha1": hashlib.sha1(path.read_bytes()).hexdigest()}
                              for name, (_, path) in cases.items()},
                  "cases": measured,
                  "ratios": {"pkdgrav / granular": ratios(measured, "pkdgrav", "granular"),
                             "pkdgrav / granular_old": ratios(measured, "pkdgrav", "granular_old"),
                             "granular / granular_old": ratios(measured, "granular", "granular_old")}}
        if args.profile is not None:
            result["profiles"] = profile(cases, directory, args.profile, args.warmup, args.steps)
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))
    print(markdown(result))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
