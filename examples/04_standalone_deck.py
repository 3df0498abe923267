"""A standalone LAMMPS run: `ringlmp render` writes the deck, the wheel's own `lmp` runs it, `ringlmp convert` turns
its dump into Hill-frame H5MD (the same trajectory the Python driver writes: tests/simulation/test_driver.py).

    python examples/04_standalone_deck.py [OUT_DIR]
    RINGLMP_EXAMPLE_SCALE=tiny python examples/04_standalone_deck.py

By hand, the same steps are:
    ringlmp render my.toml -o deck/
    cd deck && lmp -in in.lmp            # the wheel's lmp autoloads ringlmp's plugin (fix hill, ring/contact)
    ringlmp convert deck/dump.lammpstrj -o deck/trajectory.h5 --config deck/config.toml
`ringlmp.engine.runtime.lmp_executable()` and `subprocess_environment()` find that binary and put the wheel's MPI
library and the plugin on its paths, as done below; on a cluster, `mpiexec -n 4 lmp -in in.lmp` runs it in parallel.
"""
import subprocess
import sys
from pathlib import Path

import ringlmp
from ringlmp.analysis import Trajectory
from ringlmp.engine.runtime import lmp_executable, subprocess_environment

from _scale import out_dir, tiny

deck = Path(out_dir("example-deck")).resolve()
config = ringlmp.from_dict({
    "patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.9, "velocity_dispersion": 10.0},
    "gravity": {"enabled": False},
    "run": {"orbits": 0.004 if tiny() else 0.05, "output_interval": "0.001 orbits"},
})
deck.mkdir(parents=True, exist_ok=True)
config_path = deck.parent / f"{deck.name}.toml"
config_path.write_text(config.to_toml())


def ringlmp_cli(*args):
    """The `ringlmp` command of this Python (python -m ringlmp.cli ...)."""
    subprocess.run([sys.executable, "-m", "ringlmp.cli", *map(str, args)], check=True)


ringlmp_cli("render", config_path, "-o", deck, "--force")
subprocess.run([str(lmp_executable()), "-in", "in.lmp", "-log", "log.lammps", "-screen", "none"], cwd=deck,
               env=subprocess_environment(), check=True)
ringlmp_cli("convert", deck / "dump.lammpstrj", "-o", deck / "trajectory.h5", "--config", config_path)

trajectory = Trajectory(deck / "trajectory.h5")
print(f"{deck}/trajectory.h5: {trajectory.n_frames} frames of {trajectory.n_particles} particles, "
      f"last at {trajectory.times[-1]:.0f} s")
