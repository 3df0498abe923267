"""Where the compiled LAMMPS plugin of ringlmp lives (imported by the lammps wheel through its entry point).

A site that builds the plugin against its own LAMMPS (docs/guide/install.md, "Sites: your own LAMMPS") names the
file in the environment variable RINGLMP_PLUGIN; otherwise it is the one pip built into the package."""

from __future__ import annotations

import functools
import importlib.metadata
import os
import re
from pathlib import Path

PLUGIN_FILENAME = "ringlmpplugin.so"
PLUGIN_VARIABLE = "RINGLMP_PLUGIN"
# plugins/ringlmpplugin.cpp writes the LAMMPS version it is compiled for after this marker
_VERSION_MARKER = re.compile(rb"ringlmp-plugin-built-for-LAMMPS: ([0-9]{1,2}) ([A-Z][a-z]{2}) ([0-9]{4})\0")
_MONTHS = ("Jan", "Feb", "Mar", "Apr", "May", "Jun", "Jul", "Aug", "Sep", "Oct", "Nov", "Dec")


def plugin_file() -> Path:
    """Path of ringlmpplugin.so: $RINGLMP_PLUGIN if set, else at the top of the ringlmp package, else among the
    files of the installed distribution."""
    chosen = os.environ.get(PLUGIN_VARIABLE)
    if chosen:
        path = Path(chosen).expanduser().resolve()
        if not path.is_file():
            raise FileNotFoundError(f"{PLUGIN_VARIABLE}={chosen} names no file: set it to the ringlmpplugin.so "
                                    "built for your LAMMPS, or unset it for the one pip built")
        return path
    beside = Path(__file__).resolve().parent.parent / PLUGIN_FILENAME
    if beside.is_file():
        return beside
    try:
        files = importlib.metadata.files("ringlmp") or []
    except importlib.metadata.PackageNotFoundError:
        files = []
    for entry in files:
        if entry.name == PLUGIN_FILENAME:
            located = Path(entry.locate()).resolve()
            if located.is_file():
                return located
    raise FileNotFoundError(f"{PLUGIN_FILENAME} not found beside {beside.parent} nor in the installed ringlmp "
                            "distribution: install ringlmp with 'pip install .' so the plugin is compiled")


def built_for(path: Path) -> int | None:
    """The LAMMPS version (YYYYMMDD, as LAMMPS's own version()) the plugin file was compiled for; None for a
    plugin file without the version marker (one built before ringlmpplugin.cpp wrote it: ringlmp.compatibility)."""
    path = Path(path)
    stat = path.stat()
    return _built_for(path, stat.st_mtime_ns, stat.st_size)


@functools.lru_cache(maxsize=8)
def _built_for(path: Path, mtime_ns: int, size: int) -> int | None:
    found = _VERSION_MARKER.search(path.read_bytes())
    if found is None:
        return None
    day, month, year = found.groups()
    return int(year) * 10000 + (_MONTHS.index(month.decode()) + 1) * 100 + int(day)


def version_text(version: int) -> str:
    """20240829 -> "29 Aug 2024", LAMMPS's way of writing its version."""
    return f"{version % 100} {_MONTHS[version // 100 % 100 - 1]} {version // 10000}"


def wheel_lammps_version() -> int | None:
    """The LAMMPS version (YYYYMMDD) of the installed lammps wheel (2025.7.22.4.0 -> 20250722), None without it."""
    try:
        year, month, day = importlib.metadata.version("lammps").split(".")[:3]
    except (importlib.metadata.PackageNotFoundError, ValueError):
        return None
    return int(year) * 10000 + int(month) * 100 + int(day)


def plugin_directory() -> str:
    """Directory to put on LAMMPS_PLUGIN_PATH (the lammps wheel autoloads *plugin.so files there); empty when the
    plugin was built for another LAMMPS than the wheel's (a site's $RINGLMP_PLUGIN), which must not be loaded."""
    try:
        path = plugin_file()
        built, wheel = built_for(path), wheel_lammps_version()
    except OSError:
        return ""
    if built is not None and wheel is not None and built != wheel:
        return ""
    return str(path.parent)
