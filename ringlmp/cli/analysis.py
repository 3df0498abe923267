"""`ringlmp analyze`, `ringlmp movie` and `ringlmp convert` (MDAnalysis, matplotlib and REBOUND are imported only
when they run)."""
from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

from ringlmp.cli import add_renamed, subcommand


def parse_frames(text: str | None):
    """'start:stop[:step]' -> slice, '0,5,9' -> list of ints, None -> None."""
    if text is None:
        return None
    if ":" in text:
        parts = [int(p) if p.strip() else None for p in text.split(":")]
        if len(parts) > 3:
            raise argparse.ArgumentTypeError(f"--frames {text!r}: use start:stop[:step] or i,j,k")
        return slice(*parts)
    try:
        return [int(p) for p in text.split(",")]
    except ValueError as err:
        raise argparse.ArgumentTypeError(f"--frames {text!r}: use start:stop[:step] or i,j,k") from err


def _positive(kind, name: str):
    """argparse type: a finite number of `kind` above zero, or an error naming the option and the range."""
    def parse(text: str):
        try:
            value = kind(text)
        except ValueError:
            value = None
        if value is None or not math.isfinite(value) or value <= 0:
            raise argparse.ArgumentTypeError(f"{name} = {text!r}: must be a{'n integer' if kind is int else ' number'}"
                                             " > 0")
        return value
    return parse


def _config_values(config_path):
    """(omega_orbit [s-1], LAMMPS timestep [s], extra /parameters attrs) from a ringlmp config TOML.

    The dump counts LAMMPS steps, each rRESPA's M contact steps: its timestep is the plan's lammps_dt. The
    config's patch.initial_state is not read, nor its Sigma used: the converted file's Sigma and lambda_c are its
    particles' own (a run from a start file has the file's particles, not the config's tau_dyn)."""
    from ringlmp.config import load
    from ringlmp.model.plan import make_plan

    config = load(config_path)
    return config.physics.omega_orbit, make_plan(config).schedule.lammps_dt, {"config_toml": Path(config_path).read_text()}


def run_analyze(args) -> int:
    from ringlmp.analysis.pipeline import analyze
    analysis = analyze(args.path, frames=args.frames, out_dir=args.out, omega_orbit=args.omega,
                       n_rays=args.rays)
    print(json.dumps({key: analysis[key] for key in ["source", "frames", "figures"]}, indent=2))
    return 0


def run_movie(args) -> int:
    from ringlmp.analysis.movie import write_movie
    print(write_movie(args.path, args.out, frames=args.frames, fps=args.fps, dpi=args.dpi))
    return 0


def _convert_rebound(args) -> int:
    """A REBOUND .bin (every snapshot of an archive) -> H5MD, or an H5MD trajectory (its --frames) -> a REBOUND
    Simulationarchive .bin with its spins in the side file beside it."""
    from ringlmp.io import rebound
    from ringlmp.io.h5md.reader import Trajectory
    from ringlmp.io.h5md.writer import H5MDWriter
    from ringlmp.physics.observables import frame_observables
    from ringlmp.physics.ring import particles_surface_density, toomre_wavelength
    if rebound.is_rebound_file(args.dump):
        frames = rebound.read_archive(args.dump)
        first = frames[0]
        sigma = particles_surface_density(first.masses, first.box_edges[0, 0] * first.box_edges[1, 1])
        parameters = {"omega_orbit": first.omega_orbit, "G": first.gravitational_constant,
                      "n_particles": len(first.radii), "source": f"REBOUND {args.dump}"}
        if args.config is not None:
            parameters.update(_config_values(args.config)[2])
        parameters.update(surface_density=sigma, toomre_wavelength=toomre_wavelength(
            sigma, first.omega_orbit, first.gravitational_constant))
        with H5MDWriter(args.out, frames[0].radii, frames[0].masses, parameters) as writer:
            for step, frame in enumerate(frames):
                observables = frame_observables(frame.positions, frame.velocities, frame.spins, first.masses,
                                                first.radii, first.omega_orbit)
                writer.append(step, frame.time, frame.positions, frame.velocities, frame.spins, frame.box_edges,
                              observables=observables)
        print(args.out)
        return 0
    trajectory = Trajectory(args.dump, frames=args.frames, omega_orbit=args.omega)
    print(rebound.write_archive(args.out, trajectory))
    print(rebound.spins_path(args.out))
    return 0


def run_convert(args) -> int:
    from ringlmp.io.rebound import is_rebound_file
    if is_rebound_file(args.dump) or is_rebound_file(args.out):
        return _convert_rebound(args)
    omega, timestep, parameters = (None, None, {})
    if args.config is not None:
        omega, timestep, parameters = _config_values(args.config)
    omega = args.omega if args.omega is not None else omega
    timestep = args.timestep if args.timestep is not None else timestep
    if omega is None or timestep is None:
        from ringlmp.config import ConfigError
        raise ConfigError("ringlmp convert: need --config, or both --omega [s-1] and --timestep [s]")
    from ringlmp.io.dump import convert_dump
    print(convert_dump(args.dump, args.out, omega, timestep, parameters))
    return 0


@subcommand("analyze", help="diagnostics of a run directory or H5MD file")
def _configure_analyze(analyze_parser) -> None:
    analyze_parser.add_argument("path", help="RUN_DIR (with trajectory.h5) or an H5MD file")
    analyze_parser.add_argument("--frames", type=parse_frames, help="start:stop[:step] or i,j,k (file frame indices)")
    analyze_parser.add_argument("-o", "--out", help="where to write analysis.json and figures (default: run dir)")
    add_renamed(analyze_parser, "--out-dir", "-o/--out")
    analyze_parser.add_argument("--omega", type=_positive(float, "--omega"),
                                help="orbital frequency [s-1] if the file lacks it")
    analyze_parser.add_argument("--rays", type=_positive(int, "--rays"), default=1_000_000,
                                help="Monte-Carlo rays per frame")
    analyze_parser.set_defaults(func=run_analyze)


@subcommand("movie", help="render a run's frames as a movie (.mp4 via ffmpeg, .gif via Pillow)")
def _configure_movie(movie_parser) -> None:
    movie_parser.add_argument("path", help="RUN_DIR (with trajectory.h5) or an H5MD file")
    movie_parser.add_argument("-o", "--out", default="run.mp4", help="movie file: .mp4 or .gif (default run.mp4)")
    add_renamed(movie_parser, "--output", "-o/--out")
    movie_parser.add_argument("--frames", type=parse_frames, help="start:stop[:step] or i,j,k (file frame indices)")
    movie_parser.add_argument("--fps", type=_positive(float, "--fps"), default=10.0,
                              help="frames per second (default 10)")
    movie_parser.add_argument("--dpi", type=_positive(int, "--dpi"), default=80,
                              help="pixels per inch of the 11-inch-wide figure")
    movie_parser.set_defaults(func=run_movie)


@subcommand("convert", help="LAMMPS dump custom -> Hill-frame H5MD; REBOUND .bin <-> H5MD")
def _configure_convert(convert_parser) -> None:
    convert_parser.add_argument("dump", help="dump file with columns id x y z vx vy vz omegax omegay omegaz "
                                             "radius mass; or a REBOUND shearing-sheet .bin (-> H5MD); or an H5MD "
                                             "file when -o ends in .bin (its --frames -> a REBOUND Simulationarchive, "
                                             "spins in OUT's .spins.npz beside it)")
    convert_parser.add_argument("-o", "--out", default="trajectory.h5", help="output H5MD file")
    add_renamed(convert_parser, "--output", "-o/--out")
    convert_parser.add_argument("--config", help="ringlmp config TOML (gives Omega and the LAMMPS timestep)")
    convert_parser.add_argument("--omega", type=_positive(float, "--omega"),
                                help="orbital frequency [s-1] (overrides the config)")
    convert_parser.add_argument("--timestep", type=_positive(float, "--timestep"),
                                help="LAMMPS timestep [s] (overrides the config; under rRESPA one LAMMPS step is M "
                                "contact steps)")
    convert_parser.add_argument("--frames", type=parse_frames,
                                help="H5MD -> REBOUND: start:stop[:step] or i,j,k (file frame indices; default all)")
    add_renamed(convert_parser, "--frame", "--frames")
    convert_parser.set_defaults(func=run_convert)
