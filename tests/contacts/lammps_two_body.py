"""Two (or a few) spheres in a small periodic LAMMPS box, set up with ringlmp.model.contacts' commands.

units si, atom_style sphere, plain fix nve/sphere: no Hill terms, no gravity. Used by the contact tests.
"""

from __future__ import annotations

import os
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
import pytest

from ringlmp.model.contacts import ContactCommands

SCRATCH_PLUGIN = Path(os.environ.get("RINGLMP_BRIDGE_PLUGIN", "/tmp/contacts_build/bridgeplugin.so"))


def _num(value: float) -> str:
    return f"{float(value):.17g}"


def new_lammps():
    """A quiet LAMMPS instance with pair cohesion/bridge available (installed plugin, else the scratch build)."""
    from ringlmp.engine import runtime as lammps_runtime

    lammps = lammps_runtime.lammps_module()
    lmp = lammps.lammps(cmdargs=["-nocite", "-log", "none", "-screen", "none"])
    if not lmp.has_style("pair", "cohesion/bridge"):
        try:
            installed = lammps_runtime.plugin_file()
        except FileNotFoundError:
            installed = None
        if installed is not None:
            lmp.command(f"plugin load {installed}")  # a failed load only logs: has_style decides below
    if not lmp.has_style("pair", "cohesion/bridge") and SCRATCH_PLUGIN.is_file():
        lmp.command(f"plugin load {SCRATCH_PLUGIN}")
    return lmp


@dataclass
class Body:
    x: tuple[float, float, float]
    v: tuple[float, float, float] = (0.0, 0.0, 0.0)
    omega: tuple[float, float, float] = (0.0, 0.0, 0.0)
    radius: float = 1.0  # m
    density: float = 1000.0  # kg m^-3
    force: tuple[float, float, float] | None = None  # constant external force (fix addforce), N


@dataclass
class Trajectory:
    t: np.ndarray  # (steps+1,) s
    x: np.ndarray  # (steps+1, n, 3)
    v: np.ndarray
    omega: np.ndarray
    energy: np.ndarray = field(default_factory=lambda: np.zeros(0))  # pair potential energy, J
    force: np.ndarray = field(default_factory=lambda: np.zeros(0))  # (frames, n, 3) total force, N

    def overlap(self, i: int = 0, j: int = 1, radius_sum: float = 2.0) -> np.ndarray:
        return radius_sum - np.linalg.norm(self.x[:, i] - self.x[:, j], axis=1)


def run_bodies(commands: ContactCommands, bodies: list[Body], timestep: float, steps: int,
               respa_inner: int = 1, box: float = 40.0, record: bool = True, ramp_steps: int = 0, ramp_start: int = 0,
               extra: tuple[str, ...] = ()) -> Trajectory:
    """Integrate `bodies` with `commands`' contacts for `steps` steps of `timestep` (the outer step under respa).

    ramp_steps: external forces rise linearly from 0 over this many steps (quasi-static loading), starting at step
    ramp_start (before it they are zero).
    """
    lmp = new_lammps()
    if "cohesion/bridge" in commands.pair_style and not lmp.has_style("pair", "cohesion/bridge"):
        lmp.close()
        pytest.skip("pair cohesion/bridge plugin not built (install ringlmp or build the scratch plugin)")
    half = 0.5 * box
    lmp.commands_string(f"""
units si
atom_style sphere
atom_modify map array sort 0 0.0
boundary p p p
newton on
region box block {-half} {half} {-half} {half} {-half} {half}
create_box 1 box
""")
    for k, body in enumerate(bodies, start=1):
        lmp.command(f"create_atoms 1 single {_num(body.x[0])} {_num(body.x[1])} {_num(body.x[2])}")
        lmp.command(f"set atom {k} diameter {_num(2.0 * body.radius)} density {_num(body.density)}")
        lmp.command(f"set atom {k} vx {_num(body.v[0])} vy {_num(body.v[1])} vz {_num(body.v[2])}")
        lmp.command(f"set atom {k} omega {_num(body.omega[0])} {_num(body.omega[1])} {_num(body.omega[2])}")
    for line in commands.lines():
        lmp.command(line)
    lmp.command("neighbor 0.5 bin")
    lmp.command("neigh_modify delay 0 every 1 check yes")
    lmp.command("fix integrate all nve/sphere")
    if ramp_steps:
        lmp.command(f"variable ramp equal ternary(step<{ramp_start},0.0,"
                    f"ternary(step<{ramp_start + ramp_steps},(step-{ramp_start})/{ramp_steps},1.0))")
    for k, body in enumerate(bodies, start=1):
        if body.force is not None:
            lmp.command(f"group body{k} id {k}")
            if ramp_steps:
                for axis, value in zip("xyz", body.force):
                    lmp.command(f"variable f{axis}{k} equal {_num(value)}*v_ramp")
                lmp.command(f"fix push{k} body{k} addforce v_fx{k} v_fy{k} v_fz{k}")
            else:
                lmp.command(f"fix push{k} body{k} addforce {_num(body.force[0])} {_num(body.force[1])} {_num(body.force[2])}")
    for line in extra:
        lmp.command(line)
    lmp.command(f"timestep {_num(timestep)}")
    if respa_inner > 1:
        levels = " ".join(str(level) for level in commands.respa_levels)
        lmp.command(f"run_style respa 2 {respa_inner} hybrid {levels}")
    lmp.command("thermo_style custom step pe")
    lmp.command("run 0")

    n = len(bodies)

    def snapshot():
        ids = lmp.numpy.extract_atom("id")[:n]
        order = np.argsort(ids)
        return (np.array(lmp.numpy.extract_atom("x")[:n][order]), np.array(lmp.numpy.extract_atom("v")[:n][order]),
                np.array(lmp.numpy.extract_atom("omega")[:n][order]), lmp.get_thermo("pe"),
                np.array(lmp.numpy.extract_atom("f")[:n][order]))

    frames = [snapshot()]
    if record:
        for _ in range(steps):
            lmp.command("run 1 post no" if respa_inner > 1 else "run 1 pre no post no")
            frames.append(snapshot())
    else:
        lmp.command(f"run {steps}")
        frames.append(snapshot())
    lmp.close()
    t = timestep * np.arange(len(frames)) if record else np.array([0.0, steps * timestep])
    return Trajectory(t=t, x=np.array([f[0] for f in frames]), v=np.array([f[1] for f in frames]),
                      omega=np.array([f[2] for f in frames]), energy=np.array([f[3] for f in frames]),
                      force=np.array([f[4] for f in frames]))


def oblique_start(angle_deg: float, dt: float, speed: float = 0.005, spin0: float = 0.001):
    """(x0, v0, w0) of two unit spheres meeting at `angle_deg` off head-on at relative speed `speed` (m/s), body 0
    spinning at spin0 (rad/s) about z so the rolling and sliding laws both act; in contact within about a step."""
    angle = np.radians(angle_deg)
    normal = np.array([np.cos(angle), np.sin(angle), 0.0])
    gap = 1.4 * speed * np.cos(angle) * dt
    x0 = np.array([-(1 + gap / 2) * normal, (1 + gap / 2) * normal])
    v0 = np.array([[speed / 2, 0, 0], [-speed / 2, 0, 0]])
    w0 = np.array([[0, 0, spin0], [0, 0, 0]])
    return x0, v0, w0
