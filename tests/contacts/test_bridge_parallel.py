"""pair cohesion/bridge gives the same forces and energy on 1 and 2 MPI ranks, with newton on and off."""

import subprocess

import numpy as np
import pytest

from lammps_two_body import SCRATCH_PLUGIN

DECK = """
units si
atom_style sphere
boundary p p p
newton {newton}
read_data {data}
plugin load {plugin}
pair_style cohesion/bridge
pair_coeff * * 2.0 0.5
neighbor 0.2 bin
thermo_style custom step pe
thermo_modify format float %.15g
run 0
write_dump all custom {dump} id fx fy fz modify sort id format float %.15g
"""


def write_data(path, count=400, side=12.0):
    """Random overlapping spheres of diameters 0.6-1.4 m (same file for every rank count)."""
    rng = np.random.default_rng(5)
    rows = [f"{k + 1} 1 {d:.6f} 1000 {x:.6f} {y:.6f} {z:.6f}"
            for k, (d, x, y, z) in enumerate(zip(rng.uniform(0.6, 1.4, count), *rng.uniform(0, side, (3, count))))]
    path.write_text(f"spheres\n\n{count} atoms\n1 atom types\n\n0 {side} xlo xhi\n0 {side} ylo yhi\n"
                    f"0 {side} zlo zhi\n\nAtoms # sphere\n\n" + "\n".join(rows) + "\n")


def run_deck(tmp_path, ranks, newton, plugin):
    from ringlmp.engine import runtime as lammps_runtime

    data = tmp_path / "spheres.data"
    if not data.exists():
        write_data(data)
    dump = tmp_path / f"f_{ranks}_{newton}.txt"
    deck = tmp_path / f"in_{ranks}_{newton}.lmp"
    deck.write_text(DECK.format(newton=newton, plugin=plugin, dump=dump, data=data))
    command = [str(lammps_runtime.mpiexec()), "-n", str(ranks), str(lammps_runtime.lmp_executable()),
               "-in", str(deck), "-log", "none", "-nocite"]
    out = subprocess.run(command, capture_output=True, text=True, timeout=120,
                         env=lammps_runtime.subprocess_environment(), check=True).stdout
    lines = out.splitlines()
    energy = float(lines[[k for k, line in enumerate(lines) if line.split()[:2] == ["Step", "PotEng"]][0] + 1].split()[1])
    return energy, np.loadtxt(dump, skiprows=9)


@pytest.mark.mpi
def test_ranks_and_newton_agree(tmp_path):
    plugin = SCRATCH_PLUGIN
    try:
        from ringlmp.engine.runtime import new_lammps
        probe = new_lammps(["-log", "none", "-screen", "none"], required_styles=(("pair", "cohesion/bridge"),))
        probe.close()
        from ringlmp.engine.plugin import plugin_file
        plugin = plugin_file()
    except Exception:  # noqa: BLE001 - installed plugin lacks the style: use the scratch build
        if not SCRATCH_PLUGIN.is_file():
            pytest.skip("pair cohesion/bridge plugin not built")
    energy, forces = run_deck(tmp_path, 1, "on", plugin)
    assert energy < 0 and np.abs(forces[:, 1:]).max() > 0
    for ranks, newton in ((2, "on"), (2, "off"), (1, "off")):
        e, f = run_deck(tmp_path, ranks, newton, plugin)
        assert e == pytest.approx(energy, rel=1e-12)
        np.testing.assert_allclose(f, forces, rtol=1e-10, atol=1e-12)
