"""A first run and its analysis: a small self-gravitating patch, then every diagnostic of ringlmp analyze.

    python examples/01_first_run.py [OUT_DIR]            # ~4 minutes on one core: the built-in default patch
    RINGLMP_EXAMPLE_SCALE=tiny python examples/01_first_run.py   # seconds: a tiny patch (what the tests run)

Everything is in the Hill frame (x radial, y orbital, z up) and SI units.
"""
import json
from pathlib import Path

import ringlmp
from ringlmp.analysis import Trajectory, analyze
from ringlmp.config import DEFAULT_CONFIG_PATH

from _scale import out_dir, tiny

# The built-in default patch of `ringlmp run` (ringlmp/presets/default.toml): self-gravity wakes in ~2 orbits.
config = ringlmp.load(DEFAULT_CONFIG_PATH)
if tiny():
    # A 30 m patch without gravity for 0.005 orbits: only to show the calls.
    config = config.replace(patch={"size_m": [30.0, 30.0]}, gravity={"enabled": False},
                            run={"orbits": 0.005, "output_interval": "0.001 orbits",
                                 "checkpoint_interval": "0.005 orbits"})
print(f"{config.physics.n_particles} particles, patch {config.physics.patch_size[0]:.0f} m x {config.physics.patch_size[1]:.0f} m, "
      f"lambda_c = {config.physics.toomre_wavelength:.1f} m, {config.run.orbits:g} orbits")

run_dir = Path(out_dir("example-first-run"))
# force=True replaces an earlier run of this example; the context manager closes LAMMPS and frees the folder.
with ringlmp.Simulation(config, run_dir, force=True) as sim:
    sim.run()
print(f"wrote {run_dir}/trajectory.h5 and {run_dir}/snapshot.png")

# The trajectory as frames (numpy arrays in the Hill frame, SI) ...
trajectory = Trajectory(run_dir / "trajectory.h5")
last = trajectory[len(trajectory) - 1]
print(f"{trajectory.n_frames} frames; last at t = {last.time:.0f} s; patch rows (m):\n{last.box_edges_hill}")

# ... and every diagnostic (what `ringlmp analyze RUN_DIR` does): analysis.json plus figures in the run folder.
analysis = analyze(run_dir, n_rays=20_000 if tiny() else 200_000)
print(json.dumps({"figures": analysis["figures"], "velocity_dispersion (m/s)":
                  analysis["velocity_dispersion"]["sigma"]["value"][-1]}, indent=1))
