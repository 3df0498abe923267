"""Make the lammps wheel importable in-process and create LAMMPS instances with ringlmp's plugin loaded.

The wheel's liblammps needs the mpich wheel's libmpi.so.12, which is not on the loader path of a plain Python
process: preload it globally before `import lammps`. Then `plugin load` our plugin and check every style we need.
"""

from __future__ import annotations

import ctypes
import functools
import importlib.metadata
import os
from pathlib import Path

from ringlmp.engine.plugin import PLUGIN_VARIABLE, built_for, plugin_file, version_text, wheel_lammps_version

PLUGIN_STYLES = (("fix", "hill"), ("pair", "cohesion/bridge"), ("pair", "ring/contact"))
CORE_STYLES = (("pair", "granular"), ("fix", "deform"))


class LammpsUnavailable(RuntimeError):
    """LAMMPS, MPI or the ringlmp plugin cannot be loaded."""


@functools.cache
def mpi_library() -> Path:
    """Path of the mpich wheel's libmpi.so.12."""
    try:
        files = importlib.metadata.files("mpich") or []
    except importlib.metadata.PackageNotFoundError:
        raise LammpsUnavailable("the 'mpich' wheel is not installed (pip install 'lammps[mpi]==2025.7.22.4.0')") from None
    for entry in files:
        if entry.name == "libmpi.so.12":
            return Path(entry.locate()).resolve()
    raise LammpsUnavailable("the mpich wheel has no libmpi.so.12")


@functools.cache
def lammps_module():
    """The `lammps` Python module, importable after MPI is preloaded."""
    try:
        ctypes.CDLL(str(mpi_library()), mode=ctypes.RTLD_GLOBAL)
    except OSError as err:
        raise LammpsUnavailable(f"cannot preload MPI from {mpi_library()}: {err}") from None
    import lammps
    return lammps


def mpi_finalize() -> None:
    """MPI_Finalize, once, at the end of an MPI worker's successful run (collective).

    A rank of mpich's mpiexec (hydra) that exits without it counts as aborted: hydra SIGKILLs the ranks still
    running and may still exit 0. lmp.close() does not finalize. Without it rank 1 exits first and hydra kills
    rank 0 while it draws snapshot.png, which is left empty (docs/design.md, "MPI")."""
    library = ctypes.CDLL(str(mpi_library()), mode=ctypes.RTLD_GLOBAL)
    initialized, finalized = ctypes.c_int(0), ctypes.c_int(0)
    library.MPI_Initialized(ctypes.byref(initialized))
    library.MPI_Finalized(ctypes.byref(finalized))
    if initialized.value and not finalized.value:
        library.MPI_Finalize()


def mpiexec() -> Path:
    """The mpich wheel's launcher."""
    launcher = mpi_library().parent.parent / "bin" / "mpiexec"
    if not launcher.is_file():
        raise LammpsUnavailable(f"mpiexec of the mpich wheel not found at {launcher}")
    return launcher


def lmp_executable() -> Path:
    """The wheel's own `lmp` binary (not the Python wrapper script)."""
    return Path(lammps_module().__file__).parent / "lmp"


def check_plugin_version(path: Path, lammps_version: int | None) -> None:
    """Refuse a plugin compiled for another LAMMPS than `lammps_version` (YYYYMMDD): LAMMPS itself only warns, and
    a plugin compiled with another version's headers misreads its classes (a site's $RINGLMP_PLUGIN)."""
    built = built_for(path)
    if built is not None and lammps_version is not None and built != lammps_version:
        raise LammpsUnavailable(f"the plugin {path} was built for LAMMPS {version_text(built)}, this LAMMPS is "
                                f"{version_text(lammps_version)}: unset {PLUGIN_VARIABLE} for the plugin pip built, "
                                "or run the plugin with the LAMMPS it was built for (docs/guide/install.md)")


def subprocess_environment() -> dict[str, str]:
    """Environment for running the wheel's lmp binary directly: MPI on the loader path, our plugin autoloaded."""
    check_plugin_version(plugin_file(), wheel_lammps_version())
    env = dict(os.environ)
    lib_dirs = [str(mpi_library().parent), str(Path(lammps_module().__file__).parent)]
    if env.get("LD_LIBRARY_PATH"):
        lib_dirs.append(env["LD_LIBRARY_PATH"])
    env["LD_LIBRARY_PATH"] = ":".join(lib_dirs)
    env["LAMMPS_PLUGIN_PATH"] = str(plugin_file().parent)
    env.setdefault("OMP_NUM_THREADS", "1")
    return env


def required_styles(plan) -> tuple[tuple[str, str], ...]:
    """The (kind, style) pairs the deck of `plan` uses, which new_lammps checks the loaded LAMMPS has."""
    from ringlmp.model.contacts import contact_commands
    contact = contact_commands(plan.config, plan.respa_inner, plan.contact)
    styles = list(CORE_STYLES) + [("fix", "hill")] + [("pair", style) for style in contact.styles]
    if plan.config.physics.gravity.enabled:
        styles += [("pair", "coul/long"), ("kspace", "pppm")]
    return tuple(styles)


def new_lammps(cmdargs: list[str] | None = None, required_styles=CORE_STYLES + PLUGIN_STYLES[:1], comm=None):
    """A LAMMPS instance with ringlmp's plugin loaded and `required_styles` ((kind, name) pairs) checked."""
    lammps = lammps_module()
    args = ["-nocite"] + list(cmdargs or [])
    lmp = lammps.lammps(cmdargs=args, comm=comm) if comm is not None else lammps.lammps(cmdargs=args)
    path = plugin_file()
    if not all(lmp.has_style(kind, name) for kind, name in PLUGIN_STYLES):
        try:
            check_plugin_version(path, lmp.version())
        except LammpsUnavailable:
            lmp.close()
            raise
        lmp.command(f"plugin load {path}")
    missing = [f"{kind} {name}" for kind, name in required_styles if not lmp.has_style(kind, name)]
    if missing:
        lmp.close()
        raise LammpsUnavailable(f"LAMMPS lacks the styles {', '.join(missing)} after loading {path}; "
                                "rebuild ringlmp against lammps==2025.7.22.4.0 (pip install --force-reinstall .)")
    return lmp


def restart_problem(path: Path) -> str | None:
    """Why LAMMPS cannot read the restart file `path` (its ERROR line), or None if it reads; checked by the wheel's
    serial lmp in a process of its own, so a broken file cannot take this process (or its MPI) down with it."""
    import subprocess
    result = subprocess.run([str(lmp_executable()), "-nocite", "-log", "none"], input=f'read_restart "{path}"\n',
                            capture_output=True, text=True, env=subprocess_environment(), timeout=600)
    if result.returncode == 0:
        return None
    errors = [line.strip() for line in (result.stdout + result.stderr).splitlines() if "ERROR" in line]
    return errors[0] if errors else f"lmp exited with code {result.returncode}"
