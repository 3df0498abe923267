"""Cross-validation against REBOUND: the same non-self-gravitating patch, from the same particles, in ringlmp
(soft spheres, LAMMPS) and in REBOUND (hard spheres, SEI integrator, shear-periodic box), compared after a fraction
of an orbit by velocity dispersion and vertical scale height.

    pip install "ringlmp[rebound]"
    python examples/05_rebound_crossvalidation.py [OUT_DIR]     # ~1-2 minutes
    RINGLMP_EXAMPLE_SCALE=tiny python examples/05_rebound_crossvalidation.py

What is matched: frictionless spheres (mu_s = mu_r = mu_t = 0; REBOUND's hard spheres do not spin), a constant
normal coefficient of restitution 0.5 on both sides, no gravity between particles, the same Omega and patch. What
differs: ringlmp's contacts last ~30 time steps of a spring-dashpot, REBOUND's are instantaneous (its contacts take no
time, so at the same eps it dissipates per collision exactly, ours up to the dashpot's discretisation). Both start from
ringlmp's jittered lattice (written to REBOUND by ringlmp.io.rebound), hot (10 Omega R), so the layer cools by
collisions: the comparison is of that cooling, a physical outcome of the collision model and the shearing sheet.

Tolerance: sigma (in-plane and vertical) and the rms height agree within 10 % at the end (15 % at tiny scale,
where N and the time are small and the noise larger); the script exits non-zero if they do not. Measured at full
size: within 0.9 % (sigma in-plane 1.703 vs 1.718 mm/s), 0.2 % (sigma_z) and 0.9 % (rms height), while the
collisions move sigma in-plane by -36 % and sigma_z by +56 % from the collisionless values (the "free" column:
REBOUND with collisions off), so the agreement is the collision model's, not the free epicycles'.
"""
import sys
from pathlib import Path

import numpy as np

try:
    import rebound
except ImportError:
    sys.exit("this example needs REBOUND: pip install \"ringlmp[rebound]\"")

import ringlmp
from ringlmp.analysis import Trajectory
from ringlmp.model.initial_state import jittered_lattice
from ringlmp.io import rebound as ringlmp_rebound
from ringlmp.physics.hill import peculiar_velocities

from _scale import out_dir, tiny

RESTITUTION = 0.5
ORBITS = 0.05 if tiny() else 0.25
TOLERANCE = 0.15 if tiny() else 0.10
size = 25.0 if tiny() else 40.0  # m

config = ringlmp.from_dict({
    "patch": {"size_m": [size, size], "tau_dyn": 0.5, "velocity_dispersion": 10.0, "initial_thickness": 10.0,
              "seed": 3},
    "contact": {"restitution_n": RESTITUTION, "restitution_t": 1.0, "mu_s": 0.0, "mu_r": 0.0, "mu_t": 0.0},
    "gravity": {"enabled": False},
    "run": {"orbits": ORBITS, "output_interval": f"{ORBITS / 5:g} orbits", "checkpoint_interval": f"{ORBITS:g} orbits"},
})
omega = config.physics.omega_orbit
start = jittered_lattice(config)
print(f"{start.n_particles} particles on {size:g} m x {size:g} m, eps = {RESTITUTION}, {ORBITS:g} orbits")


def layer(positions, velocities):
    """(sigma in-plane, sigma_z) [m/s] and rms height [m] of a state."""
    v_pec = peculiar_velocities(positions, velocities, omega)
    return (np.sqrt(np.mean(v_pec[:, :2]**2)), np.sqrt(np.mean(v_pec[:, 2]**2)),
            np.sqrt(np.mean((positions[:, 2] - positions[:, 2].mean())**2)))


# ---- ringlmp ----------------------------------------------------------------------------------------------------
with ringlmp.Simulation(config, Path(out_dir("example-rebound")) / "ringlmp", force=True, progress=False) as sim:
    sim.run()
    ours = sim.state()
ours_layer = layer(ours.positions, ours.velocities)

# ---- REBOUND, from the same particles -----------------------------------------------------------------------------
edges = np.array([[size, 0.0, 0.0], [0.0, size, 0.0], [0.0, 0.0, size]])  # s = 0 at t = 0, like ringlmp's start
def rebound_run(collisions: bool):
    """REBOUND's state after ORBITS, from ringlmp's starting particles (its box is made tall enough for z)."""
    sim_rb = ringlmp_rebound.to_simulation(start.positions, start.velocities, start.radii, start.masses, edges, 0.0,
                                           omega)
    if collisions:
        sim_rb.collision = "line"  # sweeps along each step: no missed collisions at this dt
        sim_rb.collision_resolve = "hardsphere"
        sim_rb.coefficient_of_restitution = lambda _sim, _speed: RESTITUTION  # constant, as ringlmp's restitution_n
    sim_rb.dt = 1e-3 * 2 * np.pi / omega  # 1/1000 orbit
    sim_rb.integrate(ours.time, exact_finish_time=1)  # the same end time as ringlmp's
    frame = ringlmp_rebound.frame_from_simulation(sim_rb)
    return layer(frame.positions, frame.velocities)


theirs_layer = rebound_run(collisions=True)
free_layer = rebound_run(collisions=False)

# ---- compare ----------------------------------------------------------------------------------------------------
start_layer = layer(start.positions, start.velocities)
names = ("sigma in-plane [mm/s]", "sigma_z [mm/s]", "rms height [m]")
scale = (1e3, 1e3, 1.0)
print(f"{'':24s} {'start':>9s} {'free':>9s} {'ringlmp':>9s} {'REBOUND':>9s}  rel. diff")
worst = 0.0
for name, k, a, f, b, c in zip(names, scale, start_layer, free_layer, ours_layer, theirs_layer):
    diff = abs(b - c) / c
    worst = max(worst, diff)
    print(f"{name:24s} {k * a:9.3f} {k * f:9.3f} {k * b:9.3f} {k * c:9.3f}  {100 * diff:5.1f} %")
print(f"ringlmp trajectory: {Trajectory(sim.trajectory_path).n_frames} frames in {sim.trajectory_path}")
if worst > TOLERANCE:
    sys.exit(f"ringlmp and REBOUND differ by {100 * worst:.0f} % (> {100 * TOLERANCE:.0f} %)")
print(f"agree within {100 * TOLERANCE:.0f} % (worst {100 * worst:.1f} %)")
