"""Slurm executor: the array script from templates, and a real job array on a single-node Slurm (DESIGN §7)."""

from __future__ import annotations

import json
import os
import shlex
import signal
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np
import pytest

from ringlmp.campaign import load_campaign, scheduler_states, states, submit
from ringlmp.campaign.spec import CampaignError, walltime_seconds
from ringlmp.campaign.slurm import render_array_script
from ringlmp.campaign.task import WalltimeWarning, resubmit_after_warning
from ringlmp.model.plan import make_plan

SLURM_TABLE = """
[slurm]
partition = "debug"
walltime = "00:05:00"
account = "ringsproj"
"""


def test_dry_run_writes_array_script_without_submitting(tiny_campaign, tmp_path):
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05, 0.5]', extra=SLURM_TABLE))
    result = submit(campaign, dry_run=True, log=lambda *_: None)
    assert result["job_id"] is None and result["n_tasks"] == 2
    text = result["script"].read_text()
    assert "#SBATCH --array=0-1\n" in text
    assert "#SBATCH --partition=debug" in text and "#SBATCH --account=ringsproj" in text
    assert "#SBATCH --time=00:05:00" in text and "#SBATCH --cpus-per-task=1" in text
    assert "ringlmp.campaign.task" in text and str(result["manifest"]) in text
    assert subprocess.run(["bash", "-n", str(result["script"])]).returncode == 0
    assert not (campaign.directory / "slurm" / "jobs.json").exists()


def test_bad_slurm_table_is_refused(tiny_campaign):
    with pytest.raises(CampaignError, match="slurm.walltime"):
        load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]', extra='[slurm]\nwalltime = "soon"'))
    with pytest.raises(CampaignError, match="slurm.partition"):
        load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]',
                                    extra='[slurm]\npartition = "a; rm -rf /"'))
    with pytest.raises(CampaignError, match="slurm.nodes"):
        load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]', extra='[slurm]\nnodes = 2'))


def sbatch_options(script: str) -> dict[str, str]:
    """The #SBATCH lines of a job script as {option: value} ("" for a flag)."""
    options = {}
    for line in script.splitlines():
        if line.startswith("#SBATCH "):
            key, _, value = line.removeprefix("#SBATCH ").partition("=")
            options[key] = value
    return options


MULTI_NODE = 'ranks = 128\nlauncher = "srun"\n[slurm]\nwalltime = "1-00:00:00"\nwalltime_warning = 600\n'


def test_a_four_node_job_runs_4_x_32_ranks_started_by_srun(tiny_campaign):
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05, 0.5]',
                                           extra=MULTI_NODE + "nodes = 4"))
    text = render_array_script(campaign, campaign.directory / "m.json", 2)
    options = sbatch_options(text)
    assert (options["--nodes"], options["--ntasks-per-node"], options["--cpus-per-task"]) == ("4", "32", "1")
    assert "--ntasks" not in options and "HYDRA_BOOTSTRAP" not in text  # srun spreads the ranks, no forked mpiexec
    assert options["--time"] == "1-00:00:00" and options["--signal"] == "B:USR1@600"
    lines = text.splitlines()
    launch = lines[lines.index("# each run's ranks (run.launcher = \"srun\"):") + 1]
    words = shlex.split(launch.removeprefix("# "))
    assert words == ["srun", "--mpi=pmi2", "--kill-on-bad-exit=1", "-n", "128", "python", "-m", "ringlmp.lifecycle.mpi_worker",
                     "..."]
    assert int(words[4]) == int(options["--nodes"]) * int(options["--ntasks-per-node"])
    assert text.rstrip().splitlines()[-1] == (f"exec {shlex.quote(sys.executable)} -m ringlmp.campaign.task "
                                              f"{campaign.directory / 'm.json'} \"${{SLURM_ARRAY_TASK_ID}}\"")
    assert subprocess.run(["bash", "-n"], input=text, text=True).returncode == 0


def test_ranks_per_node_gives_the_nodes_and_the_cli_sets_them(tiny_campaign):
    path = tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]', extra=MULTI_NODE + "ranks_per_node = 16")
    assert sbatch_options(render_array_script(load_campaign(path), path.parent / "m.json", 1))["--nodes"] == "8"
    result = subprocess.run([sys.executable, "-m", "ringlmp.cli", "sweep", str(path), "--executor", "slurm",
                             "--nodes", "2", "--dry-run"], capture_output=True, text=True)
    assert result.returncode != 0 and "slurm.nodes = 2 x slurm.ranks_per_node = 16" in result.stderr
    path.write_text(path.read_text().replace("ranks_per_node = 16", ""))
    result = subprocess.run([sys.executable, "-m", "ringlmp.cli", "sweep", str(path), "--executor", "slurm",
                             "--nodes", "2", "--dry-run"], capture_output=True, text=True)
    assert result.returncode == 0, result.stderr
    options = sbatch_options((path.parent / "tiny" / "slurm" / "array-0.sh").read_text())
    assert (options["--nodes"], options["--ntasks-per-node"]) == ("2", "64")


@pytest.mark.parametrize("extra, message", [
    ("nodes = 3", r"slurm.nodes = 3: does not give the runs' run.ranks = 128"),
    ("nodes = 0", r"slurm.nodes = 0: allowed range is \[1, 4096\]"),
    ("ranks_per_node = 2000", r"slurm.ranks_per_node = 2000: allowed range is \[1, 1024\]"),
    ("nodes = 4\nranks_per_node = 16", r"slurm.nodes = 4 x slurm.ranks_per_node = 16: does not give .* = 128"),
    ("requeue = 1", r"slurm.requeue = 1: must be a bool"),
])
def test_a_job_layout_that_cannot_be_is_refused_naming_the_field(tiny_campaign, extra, message):
    with pytest.raises(CampaignError, match=message):
        load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]', extra=MULTI_NODE + extra))


def test_the_walltime_warning_must_come_before_the_walltime(tiny_campaign):
    with pytest.raises(CampaignError, match=r"slurm.walltime_warning = 3600: must be shorter than slurm.walltime "
                                            r"\(3600 s\)"):
        load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]', extra="[slurm]\nwalltime_warning = 3600"))


def test_no_time_limit_means_no_warning(tiny_campaign):
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]', extra='[slurm]\nwalltime = "0"'))
    assert "--signal" not in sbatch_options(render_array_script(campaign, campaign.directory / "m.json", 1))


def test_the_warning_asks_the_run_to_stop_even_before_it_has_started():
    previous = signal.getsignal(signal.SIGUSR1)
    try:
        warning = WalltimeWarning()
        os.kill(os.getpid(), signal.SIGUSR1)  # before the run is launched: remembered, not fatal
        run = subprocess.Popen(["sleep", "30"])
        warning.watch(run)
        assert warning.received and run.wait(timeout=10) == -signal.SIGTERM
    finally:
        signal.signal(signal.SIGUSR1, previous)


def test_a_job_that_reached_no_new_checkpoint_is_not_resubmitted(tmp_path, capsys):
    (tmp_path / "status.json").write_text(json.dumps({"state": "killed", "checkpoint_step": 400}))
    assert resubmit_after_warning(tmp_path / "manifest-0.json", 0, tmp_path, started_from=400) == 1
    assert "before" in capsys.readouterr().err and not (tmp_path / "jobs.json").exists()


def test_several_nodes_need_a_launcher_that_reaches_them(tiny_campaign):
    with pytest.raises(CampaignError,
                       match=r"slurm.nodes = 2 with run.launcher = 'mpiexec': .*run.launcher = \"srun\""):
        load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]', extra="ranks = 4\n[slurm]\nnodes = 2"))


@pytest.mark.parametrize("walltime, seconds", [("30", 1800), ("30:15", 1815), ("02:00:00", 7200), ("1-12", 129600),
                                               ("1-12:30", 131400), ("1-00:00:10", 86410)])
def test_walltime_in_seconds_reads_every_slurm_form(walltime, seconds):
    assert walltime_seconds(walltime) == seconds


def test_the_walltime_warning_defaults_to_five_minutes_or_half_a_short_walltime(tiny_campaign):
    for walltime, lead in (("02:00:00", 300), ("00:05:00", 150)):
        campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]',
                                               extra=f'[slurm]\nwalltime = "{walltime}"'))
        assert sbatch_options(render_array_script(campaign, campaign.directory / "m.json", 1))["--signal"] == \
            f"B:USR1@{lead}"
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]', extra="[slurm]\nrequeue = false"))
    options = sbatch_options(render_array_script(campaign, campaign.directory / "m.json", 1))
    assert "--signal" not in options


def test_template_inheritance_and_strict_undefined(tiny_campaign):
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]',
                                           extra='[slurm]\nmax_parallel = 2\nsetup = ["module load mpich"]'))
    text = render_array_script(campaign, campaign.directory / "m.json", 5)
    assert text.startswith("#!/bin/bash\n") and "#SBATCH --array=0-4%2" in text
    assert "module load mpich" in text and "HYDRA_BOOTSTRAP=fork" in text  # from base.sh.j2's blocks
    options = sbatch_options(text)  # one node, one task forking run.ranks ranks: as before multi-node jobs
    assert (options["--nodes"], options["--ntasks"], options["--cpus-per-task"]) == ("1", "1", "1")


def test_job_array_end_to_end(slurm, tiny_campaign):
    """Submit three tiny statepoints as one array, wait for the queue to drain, check every run finished."""
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05, 0.5, 2.0]',
                                           extra='[slurm]\npartition = "debug"\nwalltime = "00:05:00"'))
    result = submit(campaign, log=lambda *_: None)
    assert result["job_id"] and result["n_tasks"] == 3
    deadline = time.monotonic() + 50
    while time.monotonic() < deadline:
        queued = subprocess.run(["squeue", "-h", "-j", result["job_id"]], capture_output=True, text=True)
        if queued.returncode == 0 and not queued.stdout.strip() and all(r.state == "done" for r in states(campaign)):
            break
        time.sleep(0.5)
    runs = scheduler_states(campaign, log=lambda *_: None)
    logs = "\n".join(p.read_text()[-800:] for p in (campaign.directory / "slurm").glob("*.out"))
    assert [run.state for run in runs] == ["done"] * 3, logs
    for run in runs:
        with h5py.File(run.directory / "trajectory.h5") as h5:
            assert h5["particles/ring/position/value"].shape[0] >= 2
    again = submit(campaign, log=lambda *_: None)  # everything done: nothing is submitted
    assert again["job_id"] is None and again["n_tasks"] == 0


def squeue_state(job: str) -> str:
    """The state of one array task ("" once it has left the queue)."""
    result = subprocess.run(["squeue", "-h", "-j", job, "-o", "%T"], capture_output=True, text=True)
    return result.stdout.strip() if result.returncode == 0 else ""


def wait_until(predicate, timeout: float, what: str, logs) -> None:
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.25)
    raise AssertionError(f"timed out after {timeout:g} s waiting for {what}\n" + logs())


def remove_killed_step_memory(job_id: str) -> None:
    """Delete the shared memory mpich left in /dev/shm for the step `job_id`.0 that the test killed (named by the
    FNV-1a hash of the PMI name "JOBID.STEP"), so test sessions do not fill a shared machine's /dev/shm."""
    value = 0x811C9DC5
    for byte in f"{job_id}.0".encode():
        value = ((value ^ byte) * 0x01000193) & 0xFFFFFFFF
    for kind in ("shm", "vci"):
        Path(f"/dev/shm/mpich_{kind}_{value:x}_0").unlink(missing_ok=True)


def assert_every_frame_once(run_directory, config):
    """Frames at every output step from 0 to the end, each once (the frame-time rule of docs/h5md_layout.md)."""
    schedule = make_plan(config).schedule
    expected = np.arange(0, schedule.n_lammps_steps + 1, schedule.output_every)
    if expected[-1] != schedule.n_lammps_steps:
        expected = np.append(expected, schedule.n_lammps_steps)
    with h5py.File(run_directory / "trajectory.h5", "r") as h5:
        np.testing.assert_array_equal(h5["particles/ring/position/step"][:], expected)


def test_a_walltime_warning_stops_the_run_and_the_task_resubmitted_finishes_it(slurm, tiny_campaign, request):
    """A 2-rank run under srun gets the walltime warning the way Slurm sends it (USR1 to the batch shell, here by
    scancel instead of a clock): it stops at a checkpoint, the task submits itself again, and the new job resumes
    and finishes the run with every frame once. The run is long enough (0.1 orbit, ~4 s on CI's 2 cores) that the
    warning, sent at its first checkpoint, reaches it well before its end: at 0.006 orbit (0.25 s) CI's run had
    finished its last chunk by the time the stop arrived."""
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.5]', orbits=0.1,
                                           extra='ranks = 2\nlauncher = "srun"\n[slurm]\npartition = "debug"\n'
                                                 'walltime = "00:10:00"'))
    result = submit(campaign, log=lambda *_: None)
    job = f"{result['job_id']}_0"
    run_directory = campaign.run_directory(campaign.statepoints[0])
    logs = lambda: "\n".join(p.read_text()[-1500:] for p in  # noqa: E731
                             [*(campaign.directory / "slurm").glob("*.out"), run_directory / "run.err"] if p.is_file())

    def checkpointed() -> bool:
        status = run_directory / "status.json"
        return status.is_file() and json.loads(status.read_text()).get("checkpoint_step", 0) > 0

    wait_until(checkpointed, 60, "the run's first checkpoint", logs)
    subprocess.run(["scancel", "--signal=USR1", "--batch", job], check=True)
    request.addfinalizer(lambda: remove_killed_step_memory(result["job_id"]))
    jobs_file = campaign.directory / "slurm" / "jobs.json"
    wait_until(lambda: len(json.loads(jobs_file.read_text())["jobs"]) == 2, 60, "the task to resubmit itself", logs)
    again = json.loads(jobs_file.read_text())["jobs"][1]
    assert again["resubmits"] == result["job_id"] and again["n_tasks"] == 1
    assert scheduler_states(campaign, log=lambda *_: None)[0].state in ("queued", "running")  # tracked by squeue
    wait_until(lambda: not squeue_state(f"{again['job_id']}_0") and states(campaign)[0].state == "done", 90,
               "the resumed run", logs)
    first = (campaign.directory / "slurm" / f"{job}.out").read_text()
    assert f"resubmitted as job {again['job_id']}" in first, first
    second = (campaign.directory / "slurm" / f"{again['job_id']}_0.out").read_text()
    assert "is killed" in second and second.rstrip().endswith("done"), second
    assert_every_frame_once(run_directory, campaign.statepoints[0].config)


@pytest.mark.slow
def test_a_run_longer_than_its_walltime_goes_on_in_new_jobs_until_done(slurm, tiny_campaign):
    """Slurm's own clock: one-minute jobs, warned 30 s before their end (slurm.walltime_warning's default for so
    short a walltime), carry a one-rank run over several of them (0.12-0.26 orbit per job on this project's 2
    shared cores: 0.8 orbit took 4 jobs in 115 s; cores several times faster still need two); it ends done with
    every frame once."""
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.5]', orbits=0.8,
                                           extra='[slurm]\npartition = "debug"\nwalltime = "00:01:00"'))
    options = sbatch_options(render_array_script(campaign, campaign.directory / "m.json", 1))
    assert (options["--time"], options["--signal"]) == ("00:01:00", "B:USR1@30")
    submit(campaign, log=lambda *_: None)
    jobs_file = campaign.directory / "slurm" / "jobs.json"
    logs = lambda: "\n".join(p.read_text()[-600:] for p in (campaign.directory / "slurm").glob("*.out"))  # noqa: E731

    def finished() -> bool:
        jobs = json.loads(jobs_file.read_text())["jobs"]
        return not squeue_state(f"{jobs[-1]['job_id']}_0") and states(campaign)[0].state == "done"

    wait_until(finished, 1500, "the run to finish over several jobs", logs)
    jobs = json.loads(jobs_file.read_text())["jobs"]
    assert len(jobs) >= 2, logs()
    assert all(job["resubmits"] == previous["job_id"] for previous, job in zip(jobs, jobs[1:]))
    assert_every_frame_once(campaign.run_directory(campaign.statepoints[0]), campaign.statepoints[0].config)
