"""One grammar: "orbits" is a run's total length everywhere and `more_orbits` the one increment;
one output option, -o/--out; --set SECTION.FIELD=VALUE and --ranks on every command that reads a config; a
retired spelling refused naming the one in use."""

from __future__ import annotations

import subprocess
import sys

import pytest

from ringlmp import Simulation, from_dict, load
from ringlmp.io import h5md


def cli(*args):
    return subprocess.run([sys.executable, "-m", "ringlmp.cli", *args], capture_output=True, text=True)


def small(**run):
    return from_dict({"patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.5, "seed": 3}, "gravity": {"enabled": False},
                      "run": {"orbits": 0.004, "output_interval": 50, "checkpoint_interval": 200, **run}})


@pytest.mark.parametrize("args, old, new", [
    (("analyze", "x.h5", "--out-dir", "d"), "--out-dir", "-o/--out"),
    (("convert", "x.dump", "--output", "y.h5"), "--output", "-o/--out"),
    (("movie", "x.h5", "--output", "m.mp4"), "--output", "-o/--out"),
])
def test_old_output_spellings_are_refused_naming_the_new_one(args, old, new):
    result = cli(*args)
    assert result.returncode == 2 and f"{old} is now {new}" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1


def test_python_orbits_keyword_is_refused_naming_both_new_ones(tmp_path):
    with Simulation(small(), tmp_path / "r", progress=False) as sim:
        with pytest.raises(TypeError, match=r"more_orbits=x\) for x more orbits or run\(to_orbits=x\)"):
            sim.run(orbits=0.002)
        assert not (tmp_path / "r" / "trajectory.h5").exists()  # refused before anything ran


def test_to_orbits_is_a_total_and_more_orbits_an_increment(tmp_path):
    with Simulation(small(), tmp_path / "r", progress=False) as sim:
        sim.run(to_orbits=0.002)
        half = sim.lammps_step
        sim.run(to_orbits=0.002)  # already there: nothing to do
        assert sim.lammps_step == half
        sim.run(more_orbits=0.001)
        assert sim.lammps_step == half + round(0.001 * small().contact_steps_per_orbit)  # no gravity: contact steps


def test_cli_more_orbits_extends_a_resumed_run_and_orbits_sets_its_total(tmp_path):
    config_path = tmp_path / "c.toml"
    config_path.write_text(small().to_toml())
    out = tmp_path / "r"
    assert cli("run", str(config_path), "--out", str(out), "--orbits", "0.002").returncode == 0
    extended = cli("run", "--resume", str(out), "--more-orbits", "0.002")
    assert extended.returncode == 0, extended.stderr
    steps = h5md.Trajectory(out / "trajectory.h5").steps
    half = round(0.002 * small().contact_steps_per_orbit)
    assert steps[-1] == 2 * half  # 0.002 done + 0.002 more
    below = cli("run", "--resume", str(out), "--orbits", "0.003")  # a total below what is done: nothing to do
    assert below.returncode == 0 and "nothing to do" in below.stderr
    assert h5md.Trajectory(out / "trajectory.h5").steps[-1] == 2 * half
    fresh = cli("run", str(config_path), "--out", str(tmp_path / "new"), "--more-orbits", "1")
    assert fresh.returncode != 0 and "--more-orbits extends a resumed run" in fresh.stderr


def test_set_and_ranks_override_the_config(tmp_path):
    config_path = tmp_path / "c.toml"
    config_path.write_text(small().to_toml())
    result = cli("render", str(config_path), "-o", str(tmp_path / "d"), "--set", "contact.restitution_n=0.5",
                 "--set", "patch.size_m=[30.0, 36.0]", "--ranks", "3")
    assert result.returncode == 0, result.stderr
    rendered = load(tmp_path / "d" / "config.toml")
    assert rendered.physics.contact.restitution_n == 0.5 and rendered.physics.patch.size_m == (30.0, 36.0)
    assert rendered.run.ranks == 3
    bad = cli("render", str(config_path), "-o", str(tmp_path / "e"), "--set", "contact.restitution_n=1.5")
    assert bad.returncode != 0 and "contact.restitution_n" in bad.stderr and "Traceback" not in bad.stderr
    unknown = cli("render", str(config_path), "-o", str(tmp_path / "f"), "--set", "contact.nope=1")
    assert unknown.returncode != 0 and "nope" in unknown.stderr and "Traceback" not in unknown.stderr
    malformed = cli("render", str(config_path), "-o", str(tmp_path / "g"), "--set", "restitution=0.5")
    assert malformed.returncode == 2 and "SECTION.FIELD=VALUE" in malformed.stderr
    ranks = cli("run", str(config_path), "--out", str(tmp_path / "h"), "--ranks", "0")
    assert ranks.returncode != 0 and "run.ranks" in ranks.stderr
    launcher = cli("run", str(config_path), "--out", str(tmp_path / "i"), "--launcher", "srun;reboot")
    assert launcher.returncode == 2 and "run.launcher = 'srun;reboot'" in launcher.stderr
    assert not (tmp_path / "i").exists()
