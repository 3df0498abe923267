"""ringlmp: local shearing-sheet simulations of planetary rings, driven through LAMMPS.

Everything a user sees is in the paper's Hill frame (x radial outward, y orbital direction, z up) and SI units.
``ringlmp.load(path)`` reads and validates a config and its run plan (every setting error is raised there);
``ringlmp.Simulation(config, folder).run()`` runs it.
"""

from ringlmp._version import __version__
from ringlmp.config import Config, ConfigError
from ringlmp.config import from_dict as _config_from_dict
from ringlmp.config import load as _load_config
from ringlmp.model.initial_state import check_initial_state
from ringlmp.model.plan import make_plan


def load(path) -> Config:
    """Read a TOML config, build its run plan and check its patch.initial_state file: every ConfigError a fresh run
    of it can cause is raised here."""
    return _validated(_load_config(path))


def from_dict(data: dict, base_dir=None) -> Config:
    """Validate a nested mapping (as parsed from TOML) into a Config and build its run plan (ConfigError if bad)."""
    return _validated(_config_from_dict(data, base_dir=base_dir))


def _validated(config: Config) -> Config:
    """`config` once its run plan is built and its patch.initial_state file read (each raises ConfigError)."""
    make_plan(config)
    check_initial_state(config)
    return config


def __getattr__(name):
    # Simulation imports LAMMPS lazily, so `import ringlmp` stays cheap and needs no MPI.
    if name == "Simulation":
        from ringlmp.lifecycle.simulation import Simulation
        globals()["Simulation"] = Simulation  # resolved once (help() then sees it like any attribute)
        return Simulation
    raise AttributeError(f"module 'ringlmp' has no attribute {name!r}")


__all__ = ["Config", "ConfigError", "Simulation", "from_dict", "load", "make_plan", "__version__"]
