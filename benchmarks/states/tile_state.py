"""Tile a saved patch state n_x x n_y times into a larger patch: the benchmark states of a 2 x 2 lambda_c clumped
layer (the target run of benchmarks/RESULTS.md, "the target run, measured") from the 1 lambda_c frame in the
repository.

The config's start state (patch.initial_state: the last frame of an H5MD file, Hill frame) is periodic under its
box's edge vectors e_x = (L_x, tilt, 0) and e_y = (0, L_y, 0); the copies sit at i e_x + j e_y (i, j centred on
0), each moved with the Keplerian shear (v_y -= 1.5 Omega dx), so the tiled layer is periodic under n_x e_x and
n_y e_y and every copy is a valid shearing-sheet image. Writes the tiled frame and a config (the source config with
patch.size_lambda scaled and patch.initial_state pointing at it; masses as the start state has them).

Usage: python benchmarks/states/tile_state.py CONFIG.toml OUT_DIR [--tiles 2 2]
"""

from __future__ import annotations

import argparse
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[2]))  # the source checkout

from ringlmp import load  # noqa: E402
from ringlmp.physics.constants import G  # noqa: E402
from ringlmp.model.initial_state import initial_particles  # noqa: E402
from ringlmp.io.h5md.writer import H5MDWriter  # noqa: E402
from ringlmp.physics.observables import frame_observables  # noqa: E402
from ringlmp.model.plan import make_plan  # noqa: E402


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
    config = load(args.config)
    state = initial_particles(config)  # the source frame, read and checked against its config
    edges = np.array([[config.physics.patch_size[0], state.image_offset, 0.0], [0.0, config.physics.patch_size[1], 0.0],
                      [0.0, 0.0, make_plan(config).box_height]])
    positions, velocities, spins, tiled_edges = tile(state.positions, state.velocities, state.spins, edges,
                                                     config.physics.omega_orbit, args.tiles)
    copies = args.tiles[0] * args.tiles[1]
    args.out_dir.mkdir(parents=True, exist_ok=True)
    out_state = (args.out_dir / f"tiled_{args.tiles[0]}x{args.tiles[1]}.h5").resolve()
    radii, masses = np.tile(state.radii, copies), np.tile(state.masses, copies)
    with H5MDWriter(out_state, radii, masses, {"omega_orbit": config.physics.omega_orbit, "G": G}) as writer:
        writer.append(0, 0.0, positions, velocities, spins, tiled_edges,
                      observables=frame_observables(positions, velocities, spins, masses, radii,
                                                    config.physics.omega_orbit))
    size = config.physics.patch.size_lambda
    tiled = config.replace(patch={"size_lambda": [size[0] * args.tiles[0], size[1] * args.tiles[1]],
                                  "initial_state": str(out_state)})
    (args.out_dir / "config.toml").write_text(tiled.to_toml())
    print(f"{len(positions)} particles, box {tiled_edges[0, 0]:.4g} x {tiled_edges[1, 1]:.4g} m -> {args.out_dir}")


if __name__ == "__main__":
    main()
