"""A run far beyond the machine's memory is refused up front with the estimate, before any LAMMPS process starts
and before the run folder is touched (issue 33)."""

from __future__ import annotations

import pytest

from ringlmp import Simulation, from_dict, memory
from ringlmp.config import ConfigError


def test_the_estimate_grows_with_particles_and_processes():
    assert memory.run_memory_bytes(0, 1) == memory.PROCESS_BYTES
    assert memory.run_memory_bytes(0, 4) == 5 * memory.PROCESS_BYTES  # the driver and four workers
    assert memory.run_memory_bytes(10**6, 1) - memory.run_memory_bytes(0, 1) == 10**6 * memory.PARTICLE_BYTES
    assert memory.memory_problem(1000, 1, available=10**9) is None
    assert "need ~" in memory.memory_problem(10**6, 1, available=10**9)


def test_the_machine_says_what_it_has():
    available = memory.available_memory_bytes()
    assert available is None or 0 < available < 2**50


def test_a_patch_far_beyond_the_memory_is_refused_before_lammps(tmp_path, monkeypatch):
    monkeypatch.setattr(memory, "available_memory_bytes", lambda: 2 * 2**30)  # a 2 GiB machine
    config = from_dict({"patch": {"size_lambda": [40.0, 40.0], "tau_dyn": 1.0}, "gravity": {"enabled": False}})
    assert config.n_particles > 10**6
    with pytest.raises(ConfigError, match=rf"{config.n_particles} particles on 1 rank\(s\) need ~.* GiB, this "
                                          r"machine has 2 GiB available"):
        Simulation(config, tmp_path / "huge", progress=False)
    assert not (tmp_path / "huge").exists()  # nothing written
