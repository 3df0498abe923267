"""The `ringlmp` command: one entry point; each subcommand module registers itself with @subcommand.

Subcommand modules import their heavy dependencies (LAMMPS, MDAnalysis, matplotlib) inside their handlers, so
`ringlmp sweep status` or `ringlmp run --help` load none of them. Every error is one line on stderr and a non-zero
exit (2 for a bad setting, 1 for a failed action); RINGLMP_DEBUG=1 shows the traceback instead.
"""

from __future__ import annotations

import argparse
import importlib
import os
import sys

COMMAND_MODULES = ("ringlmp.cli.run", "ringlmp.cli.analysis", "ringlmp.cli.sweep")
_REGISTRY: dict[str, tuple[str, object]] = {}


def subcommand(name: str, help: str):
    """Decorator: `configure(parser)` adds the arguments of subcommand `name` and sets its handler (func)."""
    def register(configure):
        _REGISTRY[name] = (help, configure)
        return configure
    return register


def add_renamed(parser, old: str, new: str) -> None:
    """Refuse the retired option spelling `old` with a usage error naming `new` (one output option, one meaning of
    orbits across the CLI; listed in ringlmp.compatibility)."""
    class Renamed(argparse.Action):
        def __call__(self, parser, namespace, values, option_string=None):
            parser.error(f"{old} is now {new}")

    parser.add_argument(old, nargs="?", action=Renamed, help=argparse.SUPPRESS)


class _Parser(argparse.ArgumentParser):
    """An argument parser whose usage errors are one line, like every other ringlmp error."""

    def error(self, message):
        print(f"ringlmp: error: {message} (see {self.prog} --help)", file=sys.stderr)
        sys.exit(2)


def build_parser() -> argparse.ArgumentParser:
    for module in COMMAND_MODULES:
        importlib.import_module(module)
    from ringlmp._version import __version__
    parser = _Parser(prog="ringlmp", description="Shearing-sheet ring-patch simulations with LAMMPS "
                     "(Hill frame: x radial, y orbital, z up; SI units).")
    parser.add_argument("--version", action="version", version=f"ringlmp {__version__}")
    sub = parser.add_subparsers(dest="command", required=True, parser_class=_Parser)
    for name, (help_text, configure) in _REGISTRY.items():
        configure(sub.add_parser(name, help=help_text))
    return parser


def _is_setting_error(err: Exception) -> bool:
    from ringlmp.config import ConfigError
    return isinstance(err, ConfigError)


def main(argv: list[str] | None = None) -> int:
    args = build_parser().parse_args(argv)
    try:
        return args.func(args)
    except KeyboardInterrupt:
        print("ringlmp: interrupted", file=sys.stderr)
        return 130
    except Exception as err:  # noqa: BLE001 - every failure is reported as one line
        if os.environ.get("RINGLMP_DEBUG") == "1":
            raise
        message = " ".join(str(err).split()) or type(err).__name__
        if not _is_setting_error(err) and type(err).__module__.split(".")[0] not in ("ringlmp",):
            message = f"{type(err).__name__}: {message}"
        print(f"ringlmp: error: {message}", file=sys.stderr)
        return 2 if _is_setting_error(err) else 1
