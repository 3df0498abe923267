"""`ringlmp run`, `ringlmp render` and `ringlmp info`."""

from __future__ import annotations

import argparse
import os
import signal
import sys
from pathlib import Path

from ringlmp.cli import subcommand
from ringlmp.config import DEFAULT_CONFIG_PATH

DEFAULT_OUT = "ringlmp-run"


def parse_set(text: str) -> tuple[str, str, object]:
    """--set's SECTION.FIELD=VALUE: the section, the field and the value read as a TOML value (a bare word that is
    not one is a string)."""
    import tomllib
    key, sep, raw = text.partition("=")
    section, dot, field = key.strip().partition(".")
    if not sep or not dot or not section or not field or "." in field:
        raise argparse.ArgumentTypeError(f"{text!r}: must be SECTION.FIELD=VALUE, e.g. cohesion.strength=7 or "
                                         "run.output_interval='\"0.05 orbits\"'")
    try:
        value = tomllib.loads(f"value = {raw.strip()}")["value"]
    except tomllib.TOMLDecodeError:
        value = raw.strip()
    return section, field, value


def _overrides(args) -> dict[str, dict]:
    """The config fields the command line sets, by section: --set SECTION.FIELD=VALUE, then the shorthands
    --orbits (run.orbits, the run's total length), --ranks (run.ranks), --launcher (run.launcher),
    --stop-after-equilibrium."""
    sections: dict[str, dict] = {}
    for section, field, value in getattr(args, "set", None) or ():
        sections.setdefault(section, {})[field] = value
    run = sections.setdefault("run", {})
    for name in ("orbits", "ranks", "launcher", "stop_after_equilibrium"):
        if getattr(args, name, None) is not None:
            run[name] = getattr(args, name)
    return {section: fields for section, fields in sections.items() if fields}


def _config(path: str | None, overrides: dict):
    import ringlmp
    config = ringlmp.load(path if path else DEFAULT_CONFIG_PATH)
    return config.replace(**overrides) if overrides else config


def _expected(config) -> str:
    """", ~X expected on R cores" from this machine's cached cost measurement and the cost model ("" without one)."""
    from ringlmp.campaign.presets import cached_cost_per_particle_step, expected_wall_hours
    from ringlmp.lifecycle.progress import duration_text
    measured = cached_cost_per_particle_step()
    if measured is None:
        return ""
    text = duration_text(expected_wall_hours(config, measured))
    return f", ~{text} expected on {config.run.ranks} free core{'s' if config.run.ranks > 1 else ''} (cost model)"


def _orbits_or_false(text: str) -> float | bool:
    """--stop-after-equilibrium's value: a number of orbits or "false" (no early stop)."""
    if text.strip().lower() in ("false", "no", "off"):
        return False
    try:
        return float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r}: must be a number of orbits or false") from None


def _cmd_run(args) -> int:
    from ringlmp.config import ConfigError
    from ringlmp.config import load as load_config
    from ringlmp.config import load_record
    from ringlmp.model.initial_state import particle_count
    from ringlmp.lifecycle.run_folder import RunFolder
    from ringlmp.lifecycle.simulation import Simulation
    if args.resume:
        if args.config and args.out is None and not Path(args.config).is_dir():
            raise ConfigError("--resume needs the run directory: ringlmp run --resume DIR (or CONFIG --resume "
                              "--out DIR to resume with CONFIG's run control)")
        given = args.config if args.out is not None else None  # ringlmp run CONFIG --resume --out DIR
        out = Path(args.out or args.config or DEFAULT_OUT)
        requested, overrides = None, _overrides(args)
        # a resume starts from its checkpoint, so patch.initial_state is not read (config.load, not ringlmp.load);
        # the given config's physics must be the run's (resumed_config refuses a change), its run control is used
        if given is not None:
            requested = load_config(given).replace(**overrides)
        elif overrides and RunFolder(out).config_file.is_file():
            requested = load_record(RunFolder(out).config_file).replace(**overrides)
        simulation = Simulation(requested, out, resume=True)
    else:
        if args.more_orbits is not None:
            raise ConfigError("--more-orbits extends a resumed run (ringlmp run --resume DIR --more-orbits N); a "
                              "new run's length is --orbits (run.orbits)")
        config = _config(args.config, _overrides(args))
        out = Path(args.out or DEFAULT_OUT)
        simulation = Simulation(config, out, force=args.force)
        steps = simulation.plan.schedule
        start = f" from {config.physics.patch.initial_state}" if config.physics.patch.initial_state else ""
        print(f"ringlmp: {particle_count(config)} particles{start}, patch {config.physics.patch_size[0]:.1f} m x "
              f"{config.physics.patch_size[1]:.1f} m, contact dt = {steps.contact_dt:.4g} s, {config.n_contact_steps} "
              f"contact steps ({config.run.orbits:g} orbits){_expected(config)} -> {out.resolve()}", file=sys.stderr)
    # SIGTERM (a scheduler, kill): a flag the run checks after each chunk. Raising from the handler could land in
    # a finaliser or a library callback, where Python drops the exception and the run went on to the end.
    previous = signal.signal(signal.SIGTERM,
                             lambda signum, _frame: simulation.request_stop(f"terminated by signal {signum}"))
    try:
        with simulation:
            step_before = simulation.lammps_step if args.resume else -1
            simulation.run(more_orbits=args.more_orbits)
            advanced = simulation.lammps_step != step_before
    finally:
        signal.signal(signal.SIGTERM, previous)
    if advanced:
        print(f"ringlmp: wrote {simulation.out_dir}/ (trajectory.h5, snapshot.png, log.lammps, config.toml, in.lmp)")
    return 0


def _cmd_render(args) -> int:
    from ringlmp.model.plan import make_plan
    from ringlmp.lifecycle.run_folder import RunFolder
    config = _config(args.config, _overrides(args))
    folder = RunFolder(args.out)
    folder.lock.acquire()  # never into a folder a run is writing, --force or not
    try:
        if args.force:
            folder.clear()  # the folder becomes the new deck's, as with run --force
        else:
            folder.refuse_overwrite(config.to_toml())
        deck_path = folder.write_inputs(make_plan(config))
    finally:
        folder.lock.release()
    print(f"ringlmp: wrote {deck_path} and its data file; run it there with: lmp -in {deck_path.name}")
    return 0


def _cmd_info(args) -> int:
    from ringlmp import __version__
    from ringlmp.engine.runtime import CORE_STYLES, PLUGIN_STYLES, mpi_library, new_lammps
    from ringlmp.engine.plugin import PLUGIN_VARIABLE, built_for, plugin_file, version_text
    lmp = new_lammps(["-log", "none", "-screen", "none"], required_styles=())
    print(f"ringlmp {__version__}")
    print(f"LAMMPS {lmp.version()} (Python module {lmp.__class__.__module__})")
    print(f"MPI library: {mpi_library()}  (MPI support in LAMMPS: {lmp.has_mpi_support})")
    plugin, built = plugin_file(), built_for(plugin_file())
    print(f"plugin: {plugin} (built for LAMMPS {version_text(built) if built else 'unrecorded'}"
          + (f"; from {PLUGIN_VARIABLE})" if os.environ.get(PLUGIN_VARIABLE) else ")"))
    for kind, name in CORE_STYLES + PLUGIN_STYLES + (("pair", "coul/long"), ("kspace", "pppm")):
        print(f"  {kind:7s} {name:18s} {'yes' if lmp.has_style(kind, name) else 'MISSING'}")
    lmp.close()
    return 0


def add_set_option(parser) -> None:
    parser.add_argument("--set", type=parse_set, action="append", metavar="SECTION.FIELD=VALUE",
                        help="set one config field (repeatable; the value is TOML: --set cohesion.strength=7 "
                        "--set patch.size_lambda=[2,2])")


@subcommand("run", help="simulate a patch (the built-in default patch without CONFIG)")
def _configure_run(parser) -> None:
    parser.add_argument("config", nargs="?", help="TOML config (default: the built-in small patch); with --resume: "
                        "the run directory")
    parser.add_argument("--out", "-o", help=f"run directory (default: ./{DEFAULT_OUT})")
    parser.add_argument("--orbits", type=float, help="the run's total length, run.orbits (with --resume: extend "
                        "the run to this many orbits in all)")
    parser.add_argument("--more-orbits", type=float, metavar="N",
                        help="with --resume: run N orbits more than the run has done")
    parser.add_argument("--ranks", type=int, help="MPI ranks of the run, run.ranks")
    parser.add_argument("--launcher", metavar="LAUNCHER", help="what starts the ranks, run.launcher: mpiexec (the "
                        "mpich wheel's, this machine), srun (Slurm's, the job's nodes) or a site's command")
    add_set_option(parser)
    parser.add_argument("--stop-after-equilibrium", type=_orbits_or_false, metavar="ORBITS",
                        help="override run.stop_after_equilibrium: end the run this many orbits after its kinetic "
                        "energy's equilibrium start (false: run to run.orbits)")
    parser.add_argument("--resume", action="store_true", help="continue a killed run from its last checkpoint")
    parser.add_argument("--force", action="store_true", help="replace a run already in the directory")
    parser.set_defaults(func=_cmd_run)


@subcommand("render", help="write in.lmp and its data file for a standalone `lmp -in in.lmp`")
def _configure_render(parser) -> None:
    parser.add_argument("config")
    parser.add_argument("-o", "--out", required=True, help="directory to write")
    parser.add_argument("--ranks", type=int, help="MPI ranks the deck is for, run.ranks")
    add_set_option(parser)
    parser.add_argument("--force", action="store_true", help="replace a run already in the directory (its results "
                        "and checkpoints are removed, as by run --force)")
    parser.set_defaults(func=_cmd_render)


@subcommand("info", help="versions, plugin path, styles, MPI")
def _configure_info(parser) -> None:
    parser.set_defaults(func=_cmd_info)
