"""Extend a run in the same LAMMPS instance and read its particles with sim.state().

    python examples/02_extend_and_state.py [OUT_DIR]     # ~1 minute: a 60 m patch without self-gravity
    RINGLMP_EXAMPLE_SCALE=tiny python examples/02_extend_and_state.py

sim.run(more_orbits=x) advances by x more orbits (frames and checkpoints are written as it goes); sim.state() returns
the particles now: positions, velocities (Keplerian shear included), spins, radii, masses, box rows, time.
A killed run resumes with ringlmp.Simulation(None, OUT_DIR, resume=True) or `ringlmp run --resume OUT_DIR`.
"""
import numpy as np

import ringlmp
from ringlmp.physics.hill import peculiar_velocities

from _scale import out_dir, tiny

size, step = (30.0, 0.002) if tiny() else (60.0, 0.05)
config = ringlmp.from_dict({
    "patch": {"size_m": [size, size], "tau_dyn": 0.5, "velocity_dispersion": 5.0},  # a hot, dilute layer
    "gravity": {"enabled": False},  # contacts only: fast
    "contact": {"softening": 4.0},  # k_n / 16: 4x larger time step, same escape speed (docs/performance.md)
    "run": {"orbits": step, "output_interval": "0.001 orbits" if tiny() else "0.01 orbits"},
})


def describe(state, omega):
    """Velocity dispersion per Hill axis (m/s) and rms height (m): the layer cools and flattens by collisions."""
    v_pec = peculiar_velocities(state.positions, state.velocities, omega)
    sigma = np.sqrt(np.mean(v_pec**2, axis=0))
    print(f"  {state.orbits:.3f} orbits (t = {state.time:.0f} s, step {state.step}): sigma = "
          f"{np.array2string(1e3 * sigma, precision=3)} mm/s, rms z = {np.sqrt(np.mean(state.positions[:, 2]**2)):.2f} m")


with ringlmp.Simulation(config, out_dir("example-extend"), force=True, progress=False) as sim:
    sim.run()  # to run.orbits
    describe(sim.state(), config.physics.omega_orbit)
    for _ in range(3):
        sim.run(more_orbits=step)  # step more orbits each time, no restart of LAMMPS
        describe(sim.state(), config.physics.omega_orbit)
    print(f"{sim.orbits_done:.3f} orbits done; trajectory: {sim.trajectory_path}")
