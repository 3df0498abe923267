"""run.launcher: what starts a multi-rank run's ranks (the wheel's mpiexec, srun or a site's command)."""

from __future__ import annotations

import json
import shutil

import pytest

from ringlmp import Simulation, from_dict
from ringlmp.config import ConfigError
from ringlmp.engine.launcher import SRUN, LauncherNotFound, launch_command, ranks_on_this_node
from ringlmp.engine.runtime import mpiexec
from ringlmp.lifecycle.run_folder import RunFolder
from ringlmp.lifecycle.simulation import SimulationError


def run_config(**run):
    return from_dict({"patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.5, "seed": 3}, "gravity": {"enabled": False},
                      "run": {"orbits": 0.002, "output_interval": 200, "checkpoint_interval": 400, **run}})


@pytest.mark.parametrize("launcher", ["mpiexec", "srun", "/opt/mpich/bin/mpiexec -bind-to core", "mpirun"])
def test_named_launchers_and_site_commands_are_accepted(launcher):
    assert run_config(launcher=launcher).run.launcher == launcher


@pytest.mark.parametrize("launcher", ["", "   ", "mpiexec; rm -rf ~", "srun $(id)", "mpirun 'a b'", 3, ["srun"]])
def test_a_launcher_that_is_not_plain_words_is_refused_naming_the_field(launcher):
    with pytest.raises(ConfigError, match=r"run.launcher = .*must be 'mpiexec' .* 'srun' .*appends -n RANKS"):
        run_config(launcher=launcher)


def test_the_default_is_the_wheels_mpiexec_unchanged():
    assert run_config().run.launcher == "mpiexec"
    assert launch_command("mpiexec", 4) == [str(mpiexec()), "-n", "4"]


@pytest.mark.skipif(shutil.which("srun") is None, reason="Slurm's srun is not installed")
def test_srun_starts_one_pmi2_job_of_all_ranks():
    assert launch_command("srun", 128) == [*SRUN, "-n", "128"]
    assert "--mpi=pmi2" in SRUN  # the PMI the wheel's mpich speaks; --mpi=none would start 128 single-rank jobs


def test_a_site_command_is_run_as_written_with_the_rank_count_appended(tmp_path):
    site = tmp_path / "site-mpiexec"
    site.write_text("#!/bin/sh\n")
    site.chmod(0o755)
    assert launch_command(f"{site} -bind-to core", 64) == [str(site), "-bind-to", "core", "-n", "64"]
    with pytest.raises(LauncherNotFound, match=r"run.launcher = '/nowhere/mpiexec': /nowhere/mpiexec not found"):
        launch_command("/nowhere/mpiexec", 2)


def test_memory_counts_the_ranks_on_this_node(monkeypatch):
    monkeypatch.setenv("SLURM_JOB_NUM_NODES", "4")
    assert ranks_on_this_node("srun", 128) == 32
    assert ranks_on_this_node("mpiexec", 8) == 8  # the wheel's mpiexec forks every rank here
    monkeypatch.delenv("SLURM_JOB_NUM_NODES")
    assert ranks_on_this_node("srun", 128) == 128


def test_ranks_that_are_not_one_mpi_job_are_refused(tmp_path):
    """A launcher that starts independent single-rank processes (srun without PMI) would have every rank write the
    folder as rank 0: each worker checks the size of its MPI world first."""
    singletons = tmp_path / "singletons"
    singletons.write_text('#!/bin/sh\nshift 2\n"$@" & "$@" || exit 1\nwait $! || exit 1\n')  # two unwired copies
    singletons.chmod(0o755)
    with pytest.raises(SimulationError, match=r"not one MPI job of run.ranks = 2 \(this one is in a job of 1\)"):
        with Simulation(run_config(ranks=2, launcher=str(singletons)), tmp_path / "r", progress=False) as sim:
            sim.run()
    status = json.loads((tmp_path / "r" / "status.json").read_text())
    assert status["state"] == "failed" and "not one MPI job" in status["error"]
    assert not (tmp_path / "r" / "trajectory.h5").exists()


def test_a_resume_may_change_the_launcher(tmp_path):
    """A run started on a workstation goes on under srun on a cluster: the launcher is run control."""
    (tmp_path / "r").mkdir()
    (tmp_path / "r" / "config.toml").write_text(run_config(ranks=2).to_toml())
    resumed = RunFolder(tmp_path / "r").resumed_config(run_config(ranks=64, launcher="srun"))
    assert (resumed.run.ranks, resumed.run.launcher) == (64, "srun")


def test_a_failing_launcher_is_named_not_an_earlier_runs_error(tmp_path):
    """The ranks died before writing a word (MPI_Init failed, the launcher refused): the error names the launcher and
    its exit code, not the reason an earlier stop left in status.json."""
    with Simulation(run_config(), tmp_path / "r", progress=False) as sim:
        sim.run()
    status = json.loads((tmp_path / "r" / "status.json").read_text())
    (tmp_path / "r" / "status.json").write_text(json.dumps({**status, "state": "killed", "error": "an old stop"}))
    with pytest.raises(SimulationError, match=r"run.launcher = 'false' exited with code 1") as failure:
        with Simulation(run_config(ranks=2, launcher="false"), tmp_path / "r", resume=True, progress=False) as sim:
            sim.run(more_orbits=0.002)
    assert "an old stop" not in str(failure.value)
