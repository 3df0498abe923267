"""A job of one's own in the run loop: an operation that watches the layer as it runs and stops it when it has
cooled, without changing the trajectory.

    python examples/07_own_operation.py [OUT_DIR]     # ~1 minute: a 60 m patch without self-gravity
    RINGLMP_EXAMPLE_SCALE=tiny python examples/07_own_operation.py

An operation (ringlmp.lifecycle.operations.Operation) has a trigger — AtFrames(every=k): every k-th frame step —
and an `act(sim, moment)` that sees the LAMMPS step, time, orbits, the particles (moment.state, Hill frame, SI)
and the frame's observables; raising stops the run there with that reason, its frames and checkpoints kept.
"""
import numpy as np

import ringlmp
from ringlmp.lifecycle.operations import AtFrames, Operation
from ringlmp.lifecycle.simulation import SimulationError
from ringlmp.physics.hill import peculiar_velocities

from _scale import out_dir, tiny

size, orbits = (30.0, 0.01) if tiny() else (60.0, 0.2)
config = ringlmp.from_dict({
    "patch": {"size_m": [size, size], "tau_dyn": 0.5, "velocity_dispersion": 5.0},  # a hot, dilute layer
    "gravity": {"enabled": False},  # contacts only: fast
    "contact": {"softening": 4.0},
    "run": {"orbits": orbits, "output_interval": "0.001 orbits" if tiny() else "0.01 orbits"},
})


class CoolingWatch(Operation):
    """Records the radial velocity dispersion (m/s) every second frame; stops the run once it fell below `floor`."""

    trigger = AtFrames(every=2)

    def __init__(self, floor: float):
        self.floor, self.history = floor, []

    def act(self, sim, moment):
        v_pec = peculiar_velocities(moment.state.positions, moment.state.velocities, sim.config.physics.omega_orbit)
        sigma_x = float(np.sqrt(np.mean(v_pec[:, 0] ** 2)))
        self.history.append((moment.orbits, sigma_x))
        if sigma_x < self.floor:
            raise SimulationError(f"cooled to sigma_x = {1e3 * sigma_x:.2f} mm/s at {moment.orbits:.3f} orbits")


watch = CoolingWatch(floor=0.5 * 5.0 * config.physics.omega_orbit * config.physics.reference_radius)
with ringlmp.Simulation(config, out_dir("example-operation"), force=True, progress=False) as sim:
    sim.add_operation(watch)
    try:
        sim.run()
    except SimulationError as stop:
        print(f"stopped: {stop}")
for orbit, sigma_x in watch.history:
    print(f"  {orbit:.3f} orbits: sigma_x = {1e3 * sigma_x:.3f} mm/s")
