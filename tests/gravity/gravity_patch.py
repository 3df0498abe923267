"""Test helpers: random sheets of particles, and LAMMPS force evaluations with ringlmp's gravity commands.

The deck mirrors the driver's (units si, atom_style hybrid sphere charge, triclinic box in LAMMPS axes centred on 0,
boundary p p p, fix hill with the background keyword) without contacts, so the forces are gravity alone.
"""

from __future__ import annotations

import numpy as np

from ringlmp.engine import deck
from ringlmp.model import gravity
from ringlmp.config import Config
from ringlmp.engine.runtime import new_lammps


def patch_config(side: float, tau_dyn: float = 1.4, accuracy: float = 1e-3, height_factor: float = 1.3,
                 **sections) -> Config:
    """A square patch of side `side` m with default particles."""
    sections.setdefault("patch", {})
    sections["patch"].update({"size_m": [side, side], "tau_dyn": tau_dyn, "height_factor": height_factor})
    sections.setdefault("gravity", {})
    sections["gravity"].update({"accuracy": accuracy})
    return Config().replace(**sections)


def random_layer(n: int, length_x: float, length_y: float, tilt_xy: float, thickness: float, radius: float,
                 seed: int) -> np.ndarray:
    """n non-overlapping sphere centres (m, LAMMPS axes) uniformly in a sheared cell, |Z| < thickness / 2."""
    rng = np.random.default_rng(seed)
    placed = []
    while len(placed) < n:
        u, v = rng.random(2)
        candidate = np.array([(u - 0.5) * length_x + (v - 0.5) * tilt_xy, (v - 0.5) * length_y,
                              (rng.random() - 0.5) * thickness])
        ok = True
        for other in placed[-400:] if len(placed) > 4000 else placed:
            d = candidate - other
            d[:2] -= np.round(d[1] / length_y) * np.array([tilt_xy, length_y])
            d[0] -= np.round(d[0] / length_x) * length_x
            if d @ d < (2.0 * radius) ** 2:
                ok = False
                break
        if ok:
            placed.append(candidate)
    return np.array(placed)


def lammps_gravity(config: Config, positions: np.ndarray, tilt_xy: float = 0.0, settings=None,
                   background: bool = True, deform_steps: int = 0, deform_rate: float = 0.0,
                   extra_commands=(), log: str = "none"):
    """Gravity forces (N) from LAMMPS on particles at `positions` (LAMMPS axes, m) in the config's box.

    deform_steps > 0 runs that many tiny steps of fix deform at tilt rate deform_rate (m/s) first (box flips
    included; particles hardly move). Returns (forces, positions, tilt_xy) after the run, sorted by atom id.
    """
    settings = settings or gravity.choose_pppm(config)
    length_x, length_y, length_z = gravity.box_lammps(config)
    lmp = new_lammps(["-log", log, "-screen", "none"], required_styles=(("fix", "hill"), ("kspace", "pppm")))
    try:
        cmds = ["units si", "atom_style hybrid sphere charge", "dimension 3", "boundary p p p",
                "atom_modify map array",
                f"region box prism {-length_x / 2!r} {length_x / 2!r} {-length_y / 2!r} {length_y / 2!r} "
                f"{-length_z / 2!r} {length_z / 2!r} {tilt_xy!r} 0 0",
                "create_box 1 box"]
        for cmd in cmds:
            lmp.command(cmd)
        n = len(positions)
        lmp.create_atoms(n, list(range(1, n + 1)), [1] * n, np.asarray(positions, dtype=float).ravel().tolist())
        radius = config.physics.particles.radius
        lmp.command(f"set group all diameter {2 * radius!r}")
        lmp.command(f"set group all density {config.physics.particles.density!r}")
        lmp.command(deck.charge_command(settings))
        lmp.command(f"pair_style {deck.gravity_pair_substyle(settings)}")
        lmp.command("pair_coeff * *")
        for cmd in deck.gravity_commands(settings):
            lmp.command(cmd)
        lmp.command("neighbor 1.0 bin")
        fix = f"fix integrate all hill {config.physics.omega_orbit!r}"
        if background:
            fix += " " + deck.background_keyword(settings)
        lmp.command(fix)
        for cmd in extra_commands:
            lmp.command(cmd)
        if deform_steps:
            lmp.command("comm_modify vel yes")
            lmp.command(f"fix shear all deform 1 xy vel {deform_rate!r} remap v flip yes")
            lmp.command("timestep 1.0e-3")
            lmp.command(f"run {deform_steps}")
        lmp.command("run 0")
        ids = np.ctypeslib.as_array(lmp.gather_atoms("id", 0, 1)).astype(int)
        order = np.argsort(ids)
        x = np.ctypeslib.as_array(lmp.gather_atoms("x", 1, 3)).reshape(-1, 3)[order]
        f = np.ctypeslib.as_array(lmp.gather_atoms("f", 1, 3)).reshape(-1, 3)[order]
        tilt = lmp.extract_box()[2]
        return f.copy(), x.copy(), tilt
    finally:
        lmp.close()
