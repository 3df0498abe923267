"""Size segregation of a non-self-gravitating patch with a power-law size distribution (slow).

The run of docs/sizes.md, "Validation" (docs/records/sizes/segregation_q3_x4.toml: q = 3, R 0.5-2 m, tau_dyn 1,
60 m patch, 1550 particles, paper contacts, 3 orbits; ~5 CPU minutes), analysed from EQUILIBRATED_ORBITS to the end with
SizeResolved in 4 geometric radius bins, against independent answers:

- Segregation (Salo 1992; Salo et al. 2018): the small particles form a thicker, hotter layer. The ratio of rms
  heights and of 3-d velocity dispersions smallest/largest bin is > 1 by a margin, and the dispersion ratio is below
  full equipartition of random kinetic energy (m sigma^2 equal), sqrt(<m>_large / <m>_small) (4.7 here): collisions
  between unequal particles share energy only partly.
- Vertical virial. Without self-gravity a particle oscillates vertically at Omega, z'' = -Omega^2 z + F_z/m; in a
  steady state the time mean of d(z v_z)/dt vanishes, so for any set of particles
      Omega^2 sum m z^2 = sum m v_z^2 + sum z F_z,
  where the last, collisional, term is the collisional (non-local) vertical pressure. For the whole layer it is
  sum over contacts of z_ij F_ij,z = A P_zz,coll, which fix ring/stress measures from the contact forces
  (pressure_collisional): the positions of the frames must close it, Omega^2 sum m z^2 / A = P_zz,trans +
  P_zz,coll within 5 %. Per radius bin the collisional term is not measured separately; collisions push particles
  apart (the non-local pressure, ~ R / h of the kinetic one), so rms height >= sigma_z / Omega, more so for larger
  particles, by a factor that stays modest (1 <= h Omega / sigma_z <= 1.8; measured 1.23-1.53, docs/sizes.md):
  the harmonic relation h = sigma_z / Omega alone does not hold per bin in a layer a few radii thick.

Run as a script to print the numbers of docs/sizes.md from a run folder (any ringlmp run with a size distribution;
--run first runs the validation config there) and draw its figures (PREFIX_sizes_profiles.png, a snapshot of the
last frame coloured by radius PREFIX_snapshot_sizes.png):
    python tests/analysis/test_sizes_validation.py RUN_DIR [--run] [--from-orbits 1.5] [--figures PREFIX]
"""
from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path

import numpy as np
import pytest

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the source checkout, not a stale installed copy

from ringlmp import Simulation, load  # noqa: E402
from ringlmp.analysis.figures import plot_snapshot  # noqa: E402
from ringlmp.analysis.sizes import SizeResolved  # noqa: E402
from ringlmp.io.h5md import Trajectory  # noqa: E402

CONFIG = Path(__file__).resolve().parents[2] / "docs" / "records" / "sizes" / "segregation_q3_x4.toml"
EQUILIBRATED_ORBITS = 2.0  # the layer starts 10 R_max thick at 2 Omega R_max; energy and heights level off by ~2
VIRIAL_CLOSURE = 0.05
PER_BIN_SUPPORT = (1.0, 1.8)
SEGREGATION_MARGIN = 1.5


def run_or_reuse(out_dir: Path) -> Trajectory:
    """The validation run in out_dir (run there unless a finished one is present) as a Trajectory."""
    status = out_dir / "status.json"
    if not status.is_file() or json.loads(status.read_text())["state"] != "done":
        Simulation(load(CONFIG), out_dir, progress=False, force=True).run().close()
    return Trajectory(out_dir / "trajectory.h5")


def frames_between(trajectory: Trajectory, from_orbits: float, to_orbits: float = np.inf) -> np.ndarray:
    """Indices (into ``trajectory``) of the frames from ``from_orbits`` to ``to_orbits`` (inclusive)."""
    orbits = trajectory.times * trajectory.omega_orbit / (2 * np.pi)
    return np.flatnonzero((orbits >= from_orbits - 1e-3) & (orbits <= to_orbits + 1e-3))


def measure(trajectory: Trajectory, from_orbits: float = EQUILIBRATED_ORBITS, to_orbits: float = np.inf) -> dict:
    """Size-resolved means over the frames from ``from_orbits`` to ``to_orbits`` and the whole-layer vertical virial.

    Heights [m], dispersions [m/s] per bin (mean over frames), virial terms in kg s-2 (per patch area). The
    pressures are interval means over the steps since the previous frame, so they are averaged with those steps as
    weights (a run's last frame closes a short interval: 27 steps here)."""
    omega = trajectory.omega_orbit
    selected = frames_between(trajectory, from_orbits, to_orbits)
    equilibrated = trajectory.select(selected)
    orbits = equilibrated.times * omega / (2 * np.pi)
    interval_steps = np.diff(trajectory.steps, prepend=trajectory.steps[0])[selected]
    sizes = SizeResolved(equilibrated).run().results
    which = np.clip(np.digitize(trajectory.radius, sizes.edges) - 1, 0, len(sizes.edges) - 2)
    bin_mass = np.array([trajectory.mass[which == b].mean() for b in range(len(sizes.edges) - 1)])
    dispersion = sizes.dispersion.mean(axis=0)  # (B, 3)
    speed = np.sqrt(np.sum(sizes.dispersion**2, axis=2))  # (F, B)
    height = sizes.height.mean(axis=0)
    potential = [omega**2 * np.sum(trajectory.mass * frame.positions_hill[:, 2] ** 2) / frame.lattice.area
                 for frame in equilibrated]
    p_zz = {part: float(np.average(equilibrated.observable(f"pressure_{part}")[:, 2, 2], weights=interval_steps))
            for part in ("translational", "collisional")}
    return {"orbits": [float(orbits[0]), float(orbits[-1])],
            "n_frames": len(equilibrated.frame_indices), "bin_edges": sizes.edges.tolist(),
            "counts": sizes.counts.tolist(), "bin_mean_mass": bin_mass.tolist(),
            "height": height.tolist(), "height_error": sizes.height.std(axis=0, ddof=1).tolist(),
            "dispersion": dispersion.tolist(), "filling_factor": sizes.filling_factor.mean(axis=0).tolist(),
            "tau_dyn": sizes.tau_dyn.mean(axis=0).tolist(),
            "height_over_sigma_z": (height * omega / dispersion[:, 2]).tolist(),
            "height_ratio": float(np.mean(sizes.height[:, 0] / sizes.height[:, -1])),
            "dispersion_ratio": float(np.mean(speed[:, 0] / speed[:, -1])),
            "equipartition_bound": float(np.sqrt(bin_mass[-1] / bin_mass[0])),
            "virial_potential": float(np.mean(potential)), "pressure_zz": p_zz,
            "virial_closure": float(np.mean(potential) / (p_zz["translational"] + p_zz["collisional"]))}


@pytest.mark.slow
def test_small_particles_thicker_hotter_and_the_vertical_virial(tmp_path):
    result = measure(run_or_reuse(tmp_path / "segregation"))
    assert SEGREGATION_MARGIN < result["height_ratio"], result
    assert SEGREGATION_MARGIN < result["dispersion_ratio"] < result["equipartition_bound"], result
    assert np.all(np.diff(result["height"]) < 0), result  # thinner with every radius bin
    assert np.all(np.diff(np.linalg.norm(result["dispersion"], axis=1)) < 0), result
    assert abs(result["virial_closure"] - 1.0) < VIRIAL_CLOSURE, result
    low, high = PER_BIN_SUPPORT
    support = result["height_over_sigma_z"]
    assert all(low <= ratio <= high for ratio in support), result
    assert support[0] < support[-1], result  # the largest particles lean most on collisions


def draw_figures(trajectory: Trajectory, from_orbits: float, to_orbits: float, prefix: Path, dpi: int = 80):
    """Profiles per radius bin over the frames from ``from_orbits`` to ``to_orbits`` and the last of them coloured
    by radius (small PNGs for docs/)."""
    equilibrated = trajectory.select(frames_between(trajectory, from_orbits, to_orbits))
    orbits = equilibrated.times * trajectory.omega_orbit / (2 * np.pi)
    sizes = SizeResolved(equilibrated).run()
    prefix.parent.mkdir(parents=True, exist_ok=True)
    names = sizes.figures(prefix.parent)
    profiles = prefix.parent / names["sizes_profiles"]
    profiles.replace(prefix.parent / f"{prefix.name}_sizes_profiles.png")
    (prefix.parent / names["snapshot_sizes"]).unlink()  # drawn again below, smaller
    last = equilibrated[equilibrated.n_frames - 1]
    snapshot = prefix.parent / f"{prefix.name}_snapshot_sizes.png"
    plot_snapshot(last.positions_hill, trajectory.radius, last.box_edges_hill, snapshot, colors=trajectory.radius,
                  color_label="radius [m]", cmap="viridis", title=f"t = {orbits[-1]:.2f} orbits, N = "
                  f"{trajectory.n_particles}, R {trajectory.radius.min():.2f}-{trajectory.radius.max():.2f} m",
                  masses=trajectory.mass, dpi=dpi)
    from PIL import Image  # matplotlib's own dependency; a 128-colour palette keeps the PNG ~100 kB
    Image.open(snapshot).convert("RGB").quantize(colors=128).save(snapshot, optimize=True)


if __name__ == "__main__":
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("run_dir", type=Path)
    parser.add_argument("--run", action="store_true", help="run the validation config there unless finished")
    parser.add_argument("--from-orbits", type=float, default=EQUILIBRATED_ORBITS)
    parser.add_argument("--to-orbits", type=float, default=np.inf)
    parser.add_argument("--figures", type=Path, help="PNG prefix, e.g. docs/records/sizes/segregation_q3_x4")
    args = parser.parse_args()
    trajectory = run_or_reuse(args.run_dir) if args.run else Trajectory(args.run_dir / "trajectory.h5")
    print(json.dumps(measure(trajectory, args.from_orbits, args.to_orbits), indent=1))
    if args.figures:
        draw_figures(trajectory, args.from_orbits, args.to_orbits, args.figures)
