"""Cost of full physics from states of real runs (dense wakes, cohesive clumps): the production deck of each run
folder restarted from its checkpoint, in variants that switch pieces of the step off, side by side (interleaved,
best of --repeat).

A state is a folder with the run's config.toml and a checkpoint.*.restart (a run folder of `ringlmp run` or a copy
of its two files: see benchmarks/RESULTS.md for the states measured and how to regenerate them).

Cases (--cases, comma-separated):
  fused           the production deck (run.contact_kernel "auto": ring/contact; run.neighbor_skin "auto": under
                  rRESPA the skin fix hill advises for the state's fastest particles), as the run itself ran
  turn1           the turn-1 code on the same state: the granular law through LAMMPS's pair granular +
                  cohesion/bridge (contact.law "granular", run.contact_kernel "granular")
  granular_law    the granular law through ring/contact (contact.law "granular")
  granular        the same with `granular + cohesion/bridge` (run.contact_kernel = "granular")
  granular_nocoh  `granular` without cohesion/bridge: its Pair time minus granular's is the cost of cohesion/bridge
  novisc          fused without fix ring/stress (run.viscosity = false): the cost of the viscosity measurement
  unbalanced      fused without fix balance: equal-volume subdomains (what fix balance gains); with --ranks 2
  mesh_gravity    fused with gravity's real-space cutoff cut to 0.1 m (k-space as chosen): no real-space pairs,
                  no gravity list, a ghost shell of the contact cutoff only. Its forces are wrong; its cost is the
                  ceiling of any change to gravity's real-space part, its list and its ghosts
  skin_1m         fused with run.neighbor_skin = 1.0 m fixed (what the 7 Pa softening-1 run took to 4.8 orbits)
With --ranks 1 2 every case also runs on 2 ranks ("<case>_2ranks"). With --old-plugin SO every case also runs with
that build of ringlmpplugin.so ("<case>_old": the code before a change, side by side with the current build).

Reports µs per particle per contact step (CPU time: wall × LAMMPS's %CPU, so time descheduled by other work is
removed), LAMMPS's breakdown (Pair, Kspace, Neigh, Comm, Modify), neighbor builds and the contacts per particle of
the state (touching neighbours per particle, LAMMPS's compute contact/atom at the start of the timed run). With
--profile DIR each case runs once more under `perf record` (Debian's linux-perf) and the top symbols are reported.
Not a test.

Usage: python benchmarks/bench_states.py STATE [STATE ...] [--contact-steps 3340] [--repeat 3] [--cases fused,granular]
       [--ranks 1 2] [--old-plugin SO] [--profile DIR] [--json FILE]
"""

from __future__ import annotations

import argparse
import json
import re
import shutil
import subprocess
import sys
import tempfile
from pathlib import Path

sys.path.insert(0, str(Path(__file__).resolve().parent))
sys.path.insert(0, str(Path(__file__).resolve().parent.parent))  # the source checkout

from bench_performance import machine, run_deck, side_by_side, timed_deck  # noqa: E402
from ringlmp import load  # noqa: E402
from ringlmp.engine import deck  # noqa: E402
from ringlmp.model.plan import make_plan  # noqa: E402
from ringlmp.io.folder_layout import checkpoint_step  # noqa: E402
from ringlmp.lifecycle.run_folder import RunFolder  # noqa: E402

# config overrides of each case (applied to the state's own config)
CASES = {"fused": {},
         "turn1": {"contact": {"law": "granular"}, "run": {"contact_kernel": "granular"}},
         "granular_law": {"contact": {"law": "granular"}},
         "granular": {"run": {"contact_kernel": "granular"}},
         "granular_nocoh": {"run": {"contact_kernel": "granular"}, "cohesion": {"model": "none", "strength": 0.0}},
         "novisc": {"run": {"viscosity": False}},
         "unbalanced": {},
         "mesh_gravity": {},
         "skin_1m": {"run": {"neighbor_skin": 1.0}}}
# deck edits of each case after rendering
DECK_EDITS = {"unbalanced": lambda text: re.sub(r" f_balance\[3\] f_balance$", "",
                                                re.sub(r"^fix\s+balance\s.*$", "", text, flags=re.M), flags=re.M),
              "mesh_gravity": lambda text: re.sub(r"^(pair_style\s.*coul/long) \S+", r"\1 0.1", text, flags=re.M)}
SECTIONS = ("Pair", "Kspace", "Neigh", "Comm", "Modify", "Other")
# touching neighbours per particle (r < R_i + R_j) at the start of the timed run, by a `run 0` before it
CONTACT_PROBE = ("compute         probe_contacts all contact/atom",
                 "compute         probe_mean all reduce ave c_probe_contacts",
                 "thermo_style    custom step c_probe_mean",
                 "run             0 post no",
                 "thermo_style    custom step time atoms ke pe press",
                 "thermo_modify   lost error norm no flush yes",
                 "uncompute       probe_mean",
                 "uncompute       probe_contacts")


def contacts_from_log(directory: Path, name: str) -> float:
    """Mean contacts per particle printed by CONTACT_PROBE's run 0 in <name>.log."""
    match = re.search(r"^\s*Step\s+c_probe_mean\s*\n\s*\d+\s+([\d.eE+-]+)", (directory / f"{name}.log").read_text(),
                      flags=re.M)
    if match is None:
        raise RuntimeError(f"{name}.log: no contact count")
    return float(match.group(1))


def profile_case(directory: Path, deck_text: str, name: str, ranks: int, profile_dir: Path, top: int = 25) -> list:
    """Run the deck once under `perf record` (cpu-clock sampling, 2 kHz) and return its top symbols as
    [(percent of samples, shared object, symbol)]; the full report is left in profile_dir/<name>.txt."""
    profile_dir.mkdir(parents=True, exist_ok=True)
    data = profile_dir / f"{name}.perf.data"
    run_deck(directory, deck_text, f"{name}_profiled", ranks,
             prefix=("perf", "record", "-q", "-e", "cpu-clock", "-F", "2000", "-o", str(data), "--"))
    report = subprocess.run(["perf", "report", "-i", str(data), "--stdio", "--no-children", "--sort", "dso,sym",
                             "--percent-limit", "0.3"], capture_output=True, text=True, check=True).stdout
    (profile_dir / f"{name}.txt").write_text(report)
    rows = []
    for line in report.splitlines():
        match = re.match(r"^\s*([\d.]+)%\s+(\S+)\s+\[[.k]\]\s+(.*)$", line)
        if match:
            rows.append((float(match.group(1)), match.group(2), match.group(3).strip()))
    return rows[:top]


def state_name(state: Path) -> str:
    """The state's folder name, or its parent's for a run folder named `run`."""
    return state.parent.name if state.name == "run" else state.name


def state_label(state: Path, config) -> str:
    return f"{state_name(state)} (c {config.physics.cohesion.strength:g} Pa, s {config.physics.contact.softening:g})"


def bench_state(state: Path, case_names: list[str], ranks: list[int], contact_steps: int, repeats: int,
                workdir: Path, profile_dir: Path | None, old_plugin: Path | None = None) -> dict:
    """The cases from the state's newest checkpoint, ~`contact_steps` contact steps each (a whole number of LAMMPS
    steps, at least 2), interleaved; with old_plugin, each also with that build ("<case>_old")."""
    checkpoint = RunFolder(state).newest_checkpoint()
    if checkpoint is None:
        raise SystemExit(f"{state}: no checkpoint to start from")
    directory = workdir / state_name(state)
    directory.mkdir(parents=True)
    shutil.copy(checkpoint, directory / checkpoint.name)
    config = load(state / "config.toml")
    plan = make_plan(config)
    lammps_steps = max(2, round(contact_steps / plan.respa_inner))
    if config.physics.cohesion.strength == 0.0:
        case_names = [name for name in case_names if name != "granular_nocoh"]
    cases, texts = {}, {}
    for name in case_names:
        case_plan = make_plan(config.replace(**CASES[name]))
        text = DECK_EDITS.get(name, str)(deck.render_deck(case_plan, standalone=False, restart_file=checkpoint.name))
        # under rRESPA a chunk starts with the skin fix hill advises, as the driver's do
        skin = (deck.CHUNK_SKIN_COMMAND,) if case_plan.respa_inner > 1 else ()
        texts[name] = timed_deck(text, lammps_steps, extra=skin + CONTACT_PROBE)
        for n_ranks in ranks:
            label = name if n_ranks == 1 else f"{name}_{n_ranks}ranks"
            cases[label] = (texts[name], case_plan.respa_inner, n_ranks)
            if old_plugin is not None:
                cases[f"{label}_old"] = (texts[name], case_plan.respa_inner, n_ranks, old_plugin.parent)
    measured = side_by_side(directory, cases, repeats)
    contacts = contacts_from_log(directory, next(iter(cases)))
    profiles = {}
    if profile_dir is not None:
        for name in case_names:
            profiles[name] = profile_case(directory, texts[name], f"{state_name(state)}_{name}", 1, profile_dir)
    steps_per_orbit = config.contact_steps_per_orbit
    for case in measured.values():
        case["core_seconds_per_orbit"] = case["us_cpu"] * 1e-6 * config.physics.n_particles * steps_per_orbit
    return {"state": str(state), "label": state_label(state, config), "checkpoint": checkpoint.name,
            "orbits": plan.schedule.orbits(checkpoint_step(checkpoint)),
            "n_particles": config.physics.n_particles, "cohesion_pa": config.physics.cohesion.strength,
            "softening": config.physics.contact.softening, "respa_inner": plan.respa_inner,
            "contact_steps_per_orbit": steps_per_orbit, "contacts_per_particle": contacts,
            "lammps_steps": lammps_steps, "cases": measured, "profiles": profiles}


def _ratio(cases: dict, a: str, b: str, key=lambda c: c["us_cpu"]) -> float | None:
    return key(cases[a]) / key(cases[b]) if a in cases and b in cases else None


def markdown(results: list[dict], host: dict) -> str:
    lines = [f"Machine: {host['cpu_model']}, {host['cores']} cores, load average at start "
             f"{', '.join(f'{x:.1f}' for x in host['load_average_at_start'])}; {host['date_utc']}, commit "
             f"{host['commit']}.", "",
             "| state | N | orbits | M | contacts/particle | case | µs cpu | µs wall | " + " | ".join(SECTIONS)
             + " | builds/1000 steps | core-s/orbit |", "|" + "---|" * (10 + len(SECTIONS))]
    for r in results:
        for name, case in r["cases"].items():
            s = case["sections_us"]
            builds = case["neighbor_builds_per_1000_contact_steps"]
            lines.append(f"| {r['label']} | {r['n_particles']} | {r['orbits']:.2f} | {r['respa_inner']} | "
                         f"{r['contacts_per_particle']:.2f} | {name} | {case['us_cpu']:.3f} | {case['us_wall']:.3f} | "
                         + " | ".join(f"{s.get(k, 0.0):.3f}" for k in SECTIONS)
                         + f" | {builds:.1f} | {case['core_seconds_per_orbit']:.3g} |")
    lines += ["", "| state | turn-1 code / fused (all, Pair) | granular / fused (all, Pair) | cohesion/bridge in Pair (granular − granular_nocoh) "
              "| viscosity (fused / novisc) | 2 ranks vs 1 (wall, cpu) | unbalanced / fused, 2 ranks (wall) |",
              "|---|---|---|---|---|---|---|"]
    for r in results:
        c = r["cases"]
        t1 = (f"{_ratio(c, 'turn1', 'fused'):.2f}, {_ratio(c, 'turn1', 'fused', lambda x: x['sections_us']['Pair']):.2f}"
              if "turn1" in c and "fused" in c else "–")
        g = (f"{_ratio(c, 'granular', 'fused'):.2f}, {_ratio(c, 'granular', 'fused', lambda x: x['sections_us']['Pair']):.2f}"
             if "granular" in c and "fused" in c else "–")
        coh = (f"{c['granular']['sections_us']['Pair'] - c['granular_nocoh']['sections_us']['Pair']:.3f} µs"
               if "granular_nocoh" in c and "granular" in c else "–")
        visc = f"{_ratio(c, 'fused', 'novisc'):.2f}" if "novisc" in c and "fused" in c else "–"
        two = (f"{_ratio(c, 'fused', 'fused_2ranks', lambda x: x['us_wall'] / x['procs']):.2f}, "
               f"{_ratio(c, 'fused', 'fused_2ranks', lambda x: x['us_cpu'] / x['procs']):.2f}"
               if "fused_2ranks" in c and "fused" in c else "–")
        balance = (f"{_ratio(c, 'unbalanced_2ranks', 'fused_2ranks', lambda x: x['us_wall']):.2f}"
                   if "unbalanced_2ranks" in c and "fused_2ranks" in c else "–")
        lines.append(f"| {r['label']} | {t1} | {g} | {coh} | {visc} | {two} | {balance} |")
    olds = [(r, name) for r in results for name in r["cases"] if name.endswith("_old")]
    if olds:
        lines += ["", "| state | case | old / new (CPU) | Pair | Neigh | Comm | Modify | Kspace |", "|---|---|---|---|---|---|---|---|"]
        for r, name in olds:
            new_case, old_case = r["cases"][name[:-4]], r["cases"][name]
            parts = [f"{old_case['sections_us'].get(k, 0.0) / new_case['sections_us'][k]:.2f}"
                     if new_case["sections_us"].get(k) else "–" for k in ("Pair", "Neigh", "Comm", "Modify", "Kspace")]
            lines.append(f"| {r['label']} | {name[:-4]} | {old_case['us_cpu'] / new_case['us_cpu']:.3f} | "
                         + " | ".join(parts) + " |")
    for r in results:
        for name, rows in r["profiles"].items():
            lines += ["", f"perf, {r['label']}, {name}: top symbols (% of samples)", ""]
            lines += [f"- {pct:.1f} % {dso} {symbol}" for pct, dso, symbol in rows[:15]]
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("states", nargs="+", type=Path, help="folders with a config.toml and a checkpoint")
    parser.add_argument("--contact-steps", type=int, default=3340,
                        help="contact steps per timed run (rounded to whole LAMMPS steps of M contact steps)")
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--cases", default="fused,granular", help=f"comma-separated, of {', '.join(CASES)}")
    parser.add_argument("--ranks", type=int, nargs="+", default=[1], help="rank counts of every case")
    parser.add_argument("--old-plugin", type=Path, help="a second build of ringlmpplugin.so: every case also runs "
                        "with it (<case>_old)")
    parser.add_argument("--profile", type=Path, help="also profile each case with perf; reports go here")
    parser.add_argument("--json", type=Path, help="write the results here too")
    args = parser.parse_args(argv)
    case_names = args.cases.split(",")
    unknown = [name for name in case_names if name not in CASES]
    if unknown:
        parser.error(f"--cases {','.join(unknown)}: unknown; cases are {', '.join(CASES)}")
    host = machine()
    with tempfile.TemporaryDirectory() as tmp:
        results = [bench_state(state.resolve(), case_names, args.ranks, args.contact_steps, args.repeat, Path(tmp),
                               args.profile, args.old_plugin.resolve() if args.old_plugin else None)
                   for state in args.states]
    if args.json:
        args.json.write_text(json.dumps({"machine": host, "results": results}, indent=1))
    print(markdown(results, host))
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
