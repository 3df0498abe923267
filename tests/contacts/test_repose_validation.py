"""Slow validation: angle of repose of a heap of the paper's spheres (mu_s = 1, mu_R = 1.05, mu_T = 1.3, beta = 0.5;
Lu et al. 2018 Sect. 2.3 says they mimic medium-hard sand with an angle of repose of ~30 degrees).

Lifted-cylinder test: ~1370 spheres (R = 1 m) settle inside a frictionless tube (radius 15 m, fill height ~19 m,
aspect ratio ~1.3) standing on a rough floor of frozen, jittered spheres; the tube is lifted slowly (~0.01 m/s, a third
of the grains' flow speed sqrt(g d)), the heap settles, and the flank slope is fitted. g = 5e-4 m s^-2 keeps flow
speeds near 3 v_max and the static overlap at the bottom below 1% of R with k_n = "auto". docs/contact_model.md
("Angle of repose") says what this one measures; docs/records/2026-12-14_angle_of_repose.md records why a
column-collapse version of the test measures 9 degrees (a test artefact).

Both contact laws build the heap (contact.law "granular" and "pkdgrav"); without rotational resistance the granular
law's rolling and twisting sub-models are dropped, the pkdgrav law gets mu_r = mu_t = 0 (no rolling or twisting torque).

Run: python -m pytest -m slow tests/contacts/test_repose_validation.py (about 1 minute per heap on one core), or run
this file directly: python tests/contacts/test_repose_validation.py [--law granular|pkdgrav] [--no-rotational]
[--seed N]
"""

from __future__ import annotations

import math
import re
import sys
from dataclasses import dataclass

import numpy as np
import pytest

from lammps_two_body import new_lammps
from granular_law import law_commands, law_config
from ringlmp.config import CONTACT_LAWS

GRAVITY = 5e-4  # m s^-2
TUBE_RADIUS = 15.0  # m
LAYERS = 10  # initial simple-cubic layers inside the tube
SPACING = 2.1  # m, initial lattice spacing (loose, so grains settle only a few metres)
HALF_BOX = 42.0  # m, half-width of the periodic box: 99% of the grains end within ~37 m, clear of the images
FILL_STEPS = 10000  # settle inside the tube (with a light drag)
LIFT_STEPS = 40000  # lift the tube by its full height
RELAX_STEPS = 10000  # settle the heap
FLOOR_JITTER = 0.3  # m, random offsets of the frozen floor spheres (roughness)


@dataclass(frozen=True)
class Heap:
    angle: float  # degrees, fitted flank slope
    grains: int
    height: float  # m, surface height at the centre
    base_radius: float  # m, radius holding 99% of the grains (a few strays roll further along the floor)
    kinetic_energy: float  # J per grain, translational + rotational, at the end


def surface_profile(grains: np.ndarray, bin_width: float = 2.0) -> tuple[np.ndarray, np.ndarray]:
    """(radial bin centres, surface heights) of a heap centred on the z axis; height = mean z of the top three grains."""
    radial = np.hypot(grains[:, 0], grains[:, 1])
    edges = np.arange(0.0, radial.max() + bin_width, bin_width)
    centres, tops = [], []
    for lo, hi in zip(edges[:-1], edges[1:]):
        inside = (radial >= lo) & (radial < hi)
        if inside.sum() >= 3:
            centres.append(0.5 * (lo + hi))
            tops.append(np.sort(grains[inside, 2])[-3:].mean())
    return np.array(centres), np.array(tops)


def flank_angle(centres: np.ndarray, tops: np.ndarray) -> float:
    """Slope of the flank in degrees: straight-line fit where the surface is between 20% and 80% of its maximum."""
    flank = (tops > 0.2 * tops.max()) & (tops < 0.8 * tops.max())
    if flank.sum() < 3:
        raise ValueError(f"heap has no flank to fit (surface heights {np.round(tops, 1).tolist()})")
    slope = -np.polyfit(centres[flank], tops[flank], 1)[0]
    return math.degrees(math.atan(slope))


def heap(law: str, rotational: bool = True, seed: int = 3) -> Heap:
    """Build a heap of contact law `law` by lifting a filled tube; rotational=False drops rolling and twisting
    resistance."""
    sections = {"gravity": {"enabled": False}}
    if law == "pkdgrav" and not rotational:
        sections["contact"] = {"mu_r": 0.0, "mu_t": 0.0}
    config = law_config(sections, law)
    commands = law_commands(config)
    lines = commands.lines()
    if law == "granular" and not rotational:
        lines = [re.sub(r" (rolling|twisting) sds \S+ \S+ \S+", "", line) for line in lines]
    p = commands.parameters
    fill_top = SPACING * (LAYERS + 0.5) + 2.0  # m
    tube_top = fill_top + 8.0  # m
    lift_speed = (tube_top + 2.0) / (LIFT_STEPS * config.contact_timestep)  # m s^-1, tube clears the floor by the end
    lmp = new_lammps()
    # every region in box units: LAMMPS's default, lattice units, would scale them by the lattice spacing (the record)
    lmp.commands_string(f"""
units si
atom_style sphere
boundary p p f
region box block {-HALF_BOX} {HALF_BOX} {-HALF_BOX} {HALF_BOX} -2 {tube_top + 10} units box
create_box 2 box
lattice sc 2.0
region floor block {-HALF_BOX} {HALF_BOX} {-HALF_BOX} {HALF_BOX} -0.5 0.5 units box
create_atoms 2 region floor
lattice sc {SPACING}
region fill cylinder z 0 0 {TUBE_RADIUS - 1.1} 2.5 {fill_top} units box
create_atoms 1 region fill
set group all diameter 2.0 density 1000
group floor type 2
group grains type 1
displace_atoms floor random {FLOOR_JITTER} {FLOOR_JITTER} 0.0 {seed + 1} units box
displace_atoms floor random 0.0 0.0 {FLOOR_JITTER} {seed + 2} units box
displace_atoms grains random 0.04 0.04 0.04 {seed} units box
""")
    for line in lines:
        lmp.command(line)
    lmp.commands_string(f"""
neighbor 0.4 bin
neigh_modify delay 0 every 1 check yes exclude type 2 2
fix integrate grains nve/sphere
fix weight grains gravity {GRAVITY!r} vector 0 0 -1
variable lift equal "(step > {FILL_STEPS}) * (step - {FILL_STEPS}) * dt * {lift_speed!r}"
region tube cylinder z 0 0 {TUBE_RADIUS} 0 {tube_top} side in open 1 open 2 move NULL NULL v_lift units box
fix tube grains wall/gran/region granular hooke {p.k_n!r} {config.physics.contact.restitution_n!r} damping coeff_restitution tangential linear_nohistory 0 0 region tube
fix drag grains viscous 40
compute ke grains ke
compute spin grains erotate/sphere
thermo_style custom step c_ke c_spin
timestep {config.contact_timestep!r}
run {FILL_STEPS}
unfix drag
run {LIFT_STEPS + RELAX_STEPS}
""")
    n = lmp.get_natoms()
    x = np.array(lmp.numpy.extract_atom("x")[:n])
    kind = np.array(lmp.numpy.extract_atom("type")[:n])
    energy = lmp.numpy.extract_compute("ke", 0, 0) + lmp.numpy.extract_compute("spin", 0, 0)
    lmp.close()
    grains = x[kind == 1]
    centres, tops = surface_profile(grains)
    return Heap(angle=flank_angle(centres, tops), grains=len(grains), height=float(tops[0]),
                base_radius=float(np.percentile(np.hypot(grains[:, 0], grains[:, 1]), 99.0)),
                kinetic_energy=float(energy) / len(grains))


def _check_valid(result: Heap) -> None:
    # settled: 1e-3 J per 4189-kg grain is a speed of 7e-4 m/s, 1/40 of sqrt(g d)
    assert result.kinetic_energy < 1e-3, result
    assert result.base_radius < HALF_BOX - 2.0, result  # bulk of the heap >= 4 m (2 diameters) from its images


@pytest.mark.slow
@pytest.mark.parametrize("law", CONTACT_LAWS)
def test_heap_without_rotational_resistance_near_21_degrees(law):
    """Frictional spheres (mu_s = 1) without rolling resistance: ~20-22 degrees; checks the test itself.

    Measured (seeds 3, 7): granular 21.3, 19.4 degrees; pkdgrav 20.6, 20.3 degrees.
    """
    result = heap(law, rotational=False)
    _check_valid(result)
    assert 18.0 <= result.angle <= 26.0, result


@pytest.mark.slow
@pytest.mark.parametrize("law", CONTACT_LAWS)
def test_angle_of_repose_near_30_degrees(law):
    """The paper's parameters: ~30 degrees. Measured (seeds 3, 7, 11, 19): granular 27.1, 31.7, 29.9, 29.1 degrees
    (mean 29.4); pkdgrav 32.4, 27.4, 27.2, 32.8 degrees (mean 29.9). One heap scatters by +-3 degrees with the seed.
    """
    result = heap(law)
    _check_valid(result)
    assert 26.0 <= result.angle <= 34.0, result


if __name__ == "__main__":
    seed = int(sys.argv[sys.argv.index("--seed") + 1]) if "--seed" in sys.argv else 3
    law = sys.argv[sys.argv.index("--law") + 1] if "--law" in sys.argv else "pkdgrav"
    print(heap(law, rotational="--no-rotational" not in sys.argv, seed=seed))
