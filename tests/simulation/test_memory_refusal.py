"""A run far beyond the machine's memory is refused up front with the estimate, before any LAMMPS process starts
and before the run folder is touched."""

from __future__ import annotations

import subprocess
import sys

import pytest

from ringlmp import Simulation, from_dict
from ringlmp.engine import memory
from ringlmp.config import ConfigError


def test_the_estimate_bounds_a_real_runs_peak_memory(tmp_path):
    """The estimate against the peak resident memory of a real run measured by the kernel (VmHWM of a child
    running a 1-rank patch with gravity): it must not be below it, nor far above it. Not getrusage's ru_maxrss:
    a child started by vfork and exec inherits its launcher's peak there (pytest's, hundreds of MB into the
    suite)."""
    script = f"""
from ringlmp import Simulation, from_dict
config = from_dict({{"patch": {{"size_m": [150.0, 150.0], "tau_dyn": 1.0, "seed": 3}},
                    "run": {{"orbits": 0.0002, "output_interval": 50, "checkpoint_interval": 100000}}}})
with Simulation(config, {str(tmp_path / "r")!r}, progress=False) as sim:
    sim.run()
peak_kb = open("/proc/self/status").read().split("VmHWM:")[1].split()[0]
print(config.physics.n_particles, int(peak_kb) * 1024)
"""
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    n_particles, peak_bytes = map(int, result.stdout.split())
    estimate = memory.run_memory_bytes(n_particles, 1)
    assert peak_bytes <= estimate <= 3 * peak_bytes
    assert memory.memory_problem(n_particles, 1, available=2 * peak_bytes) is None
    assert "need ~" in memory.memory_problem(100 * n_particles, 1, available=2 * peak_bytes)


def test_the_machine_says_what_it_has():
    available = memory.available_memory_bytes()
    assert available is None or 0 < available < 2**50


def test_a_patch_far_beyond_the_memory_is_refused_before_lammps(tmp_path, monkeypatch):
    monkeypatch.setattr(memory, "available_memory_bytes", lambda: 2 * 2**30)  # a 2 GiB machine
    config = from_dict({"patch": {"size_lambda": [40.0, 40.0], "tau_dyn": 1.0}, "gravity": {"enabled": False}})
    assert config.physics.n_particles > 10**6
    with pytest.raises(ConfigError, match=rf"{config.physics.n_particles} particles on 1 rank\(s\) need ~.* GiB, this "
                                          r"machine has 2 GiB available"):
        Simulation(config, tmp_path / "huge", progress=False)
    assert not (tmp_path / "huge").exists()  # nothing written
