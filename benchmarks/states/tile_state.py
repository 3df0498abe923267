"""Tile a saved patch state n_x x n_y times into a larger patch: the benchmark states of a 2 x 2 lambda_c clumped
layer (issue 31's target run) from the 1 lambda_c frame in the repository.

The state's last frame (H5MD, Hill frame) is periodic under its box's edge vectors e_x = (L_x, tilt, 0) and
e_y = (0, L_y, 0); the copies sit at i e_x + j e_y (i, j centred on 0), each moved with the Keplerian shear (v_y -= 1.5 Omega dx), so
the tiled layer is periodic under n_x e_x and n_y e_y and every copy is a valid shearing-sheet image. Writes the
tiled frame and a config (the source config with patch.size_lambda scaled and patch.initial_state pointing at it).

Usage: python benchmarks/states/tile_state.py CONFIG.toml OUT_DIR [--tiles 2 2]
"""

from __future__ import annotations

import argparse
import sys
import tomllib
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the source checkout

from ringlmp.io.h5md import H5MDWriter, Trajectory  # noqa: E402


def tile(positions, velocities, spins, edges, omega, tiles):
    """Positions (N,3) m, velocities (N,3) m/s, spins (N,3) rad/s of a state in the box `edges` (3,3) m, tiled
    tiles = (n_x, n_y) times: the (n_x n_y N, 3) arrays and the tiled box's edges."""
    centred = [np.arange(n) - 0.5 * (n - 1) for n in tiles]  # the tiled patch stays centred on the origin
    shifts = np.array([i * edges[0] + j * edges[1] for i in centred[0] for j in centred[1]])
    tiled_positions = np.concatenate([positions + shift for shift in shifts])
    tiled_velocities = np.concatenate([velocities + [0.0, -1.5 * omega * shift[0], 0.0] for shift in shifts])
    tiled_edges = edges.copy()
    tiled_edges[0] *= tiles[0]
    tiled_edges[1] *= tiles[1]
    return tiled_positions, tiled_velocities, np.concatenate([spins] * len(shifts)), tiled_edges


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("config", type=Path)
    parser.add_argument("out_dir", type=Path)
    parser.add_argument("--tiles", type=int, nargs=2, default=(2, 2))
    args = parser.parse_args()
    source = tomllib.loads(args.config.read_text())
    state_path = (args.config.parent / source["patch"]["initial_state"]).resolve()
    trajectory = Trajectory(state_path)
    frame = trajectory[len(trajectory) - 1]
    omega = trajectory.omega_orbit
    positions, velocities, spins, edges = tile(frame.positions_hill, frame.velocities_hill,
                                               frame.angular_velocities_hill, frame.box_edges_hill, omega, args.tiles)
    copies = args.tiles[0] * args.tiles[1]
    args.out_dir.mkdir(parents=True, exist_ok=True)
    out_state = args.out_dir / f"tiled_{args.tiles[0]}x{args.tiles[1]}.h5"
    mass = trajectory.mass if trajectory.has_mass else None
    with H5MDWriter(out_state, np.tile(trajectory.radius, copies),
                    np.tile(mass, copies) if mass is not None else np.full(len(positions), np.nan),
                    {"omega_orbit": omega, "G": trajectory.gravitational_constant}) as writer:
        writer.append(frame.step, frame.time, positions, velocities, spins, edges)
    text = args.config.read_text()
    size = source["patch"]["size_lambda"]
    text = text.replace(f"size_lambda = {size}".replace("'", '"'),
                        f"size_lambda = [{size[0] * args.tiles[0]}, {size[1] * args.tiles[1]}]")
    text = text.replace(f'initial_state = "{source["patch"]["initial_state"]}"', f'initial_state = "{out_state.name}"')
    (args.out_dir / "config.toml").write_text(text)
    print(f"{len(positions)} particles, box {edges[0, 0]:.4g} x {edges[1, 1]:.4g} m -> {args.out_dir}")


if __name__ == "__main__":
    main()
