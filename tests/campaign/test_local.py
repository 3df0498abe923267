"""Local executor with real tiny runs: core budget, failure isolation, kill and resume, status."""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import time

import h5py
import pytest

from ringlmp.campaign import load_campaign, run_local, run_states, states
from ringlmp.cli import main as sweep_main
from ringlmp.campaign.spec import CampaignError

QUIET = dict(log=lambda *_: None)


def _intervals(runs):
    spans = []
    for run in runs:
        launch = json.loads((run.directory / "launch.json").read_text())
        spans.append((launch["started"], launch["finished"], launch["ranks"]))
    return spans


def _max_concurrent_ranks(spans):
    events = sorted([(start, ranks) for start, _, ranks in spans] + [(stop, -ranks) for _, stop, ranks in spans],
                    key=lambda event: (event[0], event[1]))  # a stop before a start at the same instant
    used = peak = 0
    for _, delta in events:
        used += delta
        peak = max(peak, used)
    return peak


def test_core_budget_never_exceeded(tiny_campaign):
    """Four 1-rank runs on 2 cores run two at a time, never three; 2-rank runs on 3 cores run one at a time."""
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05, 0.2, 0.5, 2.0]'))
    runs = run_local(campaign, max_cores=2, **QUIET)
    assert [run.state for run in runs] == ["done"] * 4
    assert _max_concurrent_ranks(_intervals(runs)) == 2  # parallel, within the budget
    path = tiny_campaign('[sweep]\n"cohesion.strength" = [0.05, 0.5]', name="mpi")
    path.write_text(path.read_text().replace("[base.run]", "[base.run]\nranks = 2"))
    runs = run_local(load_campaign(path), max_cores=3, **QUIET)
    assert [run.state for run in runs] == ["done"] * 2
    assert _max_concurrent_ranks(_intervals(runs)) == 2  # 2 + 2 > 3: one at a time


def test_run_larger_than_budget_is_refused(tiny_campaign):
    path = tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]')
    path.write_text(path.read_text().replace("[base.run]", "[base.run]\nranks = 4"))
    with pytest.raises(CampaignError, match="run.ranks = 4 exceeds the core budget of 2"):
        run_local(load_campaign(path), max_cores=2, **QUIET)


def test_failing_run_does_not_stop_the_others(tiny_campaign, tmp_path, capsys):
    """The middle statepoint starts from a corrupt initial_state file: it fails inside its run (validation cannot
    see it), the others finish, and status reports the failure with its error."""
    seed_run = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.05]', name="seed"))
    start = run_local(seed_run, **QUIET)[0].directory / "trajectory.h5"
    (tmp_path / "corrupt.h5").write_bytes(b"not an HDF5 file\n" * 10)
    path = tiny_campaign(f'[sweep]\nmode = "zip"\n"cohesion.strength" = [0.05, 0.5, 2.0]\n'
                         f'"patch.initial_state" = ["{start}", "{tmp_path}/corrupt.h5", "{start}"]\n')
    campaign = load_campaign(path)
    runs = run_local(campaign, max_cores=2, **QUIET)
    assert [run.state for run in runs] == ["done", "failed", "done"]
    assert "corrupt.h5" in runs[1].error
    for run in (runs[0], runs[2]):
        with h5py.File(run.directory / "trajectory.h5") as h5:
            assert h5["particles/ring/position/value"].shape[0] == 5
    assert sweep_main(["sweep", "status", str(path)]) == 1
    out = capsys.readouterr().out
    assert "2 done, 1 failed of 3 runs" in out and "failures:" in out and campaign.statepoints[1].id in out
    again = run_local(campaign, **QUIET)  # re-running skips done and failed runs
    assert [run.state for run in again] == ["done", "failed", "done"]


def test_kill_campaign_and_resume(tiny_campaign):
    """SIGKILL the whole campaign (executor and its run) mid-way; re-running skips the finished run, resumes the
    killed one from its checkpoint and starts the pending one."""
    path = tiny_campaign('[sweep]\n"cohesion.strength" = [0.05, 0.5, 2.0]', orbits=0.01)
    text = path.read_text().replace('checkpoint_interval = "0.001 orbits"', 'checkpoint_interval = "0.002 orbits"')
    path.write_text(text)
    campaign = load_campaign(path)
    command = [sys.executable, "-m", "ringlmp.cli", "sweep", "run", str(path), "--max-cores", "1"]
    process = subprocess.Popen(command, start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               env=dict(os.environ))
    deadline = time.monotonic() + 60
    killed_at = None
    while time.monotonic() < deadline:
        current = states(campaign)
        second = current[1].directory / "status.json"
        if current[0].state == "done" and second.is_file():
            status = json.loads(second.read_text())
            if status.get("checkpoint") and status.get("step", 0) < status.get("total_steps", 1):
                os.killpg(process.pid, signal.SIGKILL)
                killed_at = status["step"]
                break
        time.sleep(0.05)
    process.wait(timeout=10)
    assert killed_at is not None, "the second run never reached a checkpoint"
    # the SIGKILLed run was the executor's child: it counts as running until init has reaped it (slow under load)
    settle = time.monotonic() + 10
    while states(campaign)[1].state == "running" and time.monotonic() < settle:
        time.sleep(0.05)
    before = [run.state for run in states(campaign)]
    assert before == ["done", "killed", "pending"]
    first_trajectory = campaign.run_directory(campaign.statepoints[0]) / "trajectory.h5"
    first_mtime = first_trajectory.stat().st_mtime_ns
    runs = run_local(campaign, max_cores=1, **QUIET)
    assert [run.state for run in runs] == ["done"] * 3
    assert first_trajectory.stat().st_mtime_ns == first_mtime  # finished run skipped
    resumed = json.loads((runs[1].directory / "launch.json").read_text())
    assert "--resume" in resumed["command"]
    with h5py.File(runs[1].directory / "trajectory.h5") as h5:
        steps = h5["particles/ring/position/step"][:]
    assert list(steps) == sorted(set(steps))  # no duplicated frames after the resume
    with h5py.File(runs[0].directory / "trajectory.h5") as h5:
        assert len(h5["particles/ring/position/step"][:]) == len(steps)


def test_two_executors_on_one_campaign_start_each_run_once(tiny_campaign):
    """Two `sweep run` processes on one campaign (e.g. one per core, or a second started by hand): a run the other
    executor took after this one made its queue is skipped, not launched into a folder another process holds."""
    path = tiny_campaign('[sweep]\n"cohesion.strength" = [0.05, 0.2, 0.5, 2.0]', orbits=0.004)
    command = [sys.executable, "-m", "ringlmp.cli", "sweep", "run", str(path), "--max-cores", "1"]
    executors = []
    for _ in range(2):  # the second starts once the first has launched its first run (as one started by hand)
        executors.append(subprocess.Popen(command, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True))
        deadline = time.monotonic() + 60
        while not list(path.parent.glob("tiny/runs/*/launch.json")) and time.monotonic() < deadline:
            time.sleep(0.05)
    logs = [process.communicate(timeout=300)[0] for process in executors]
    campaign = load_campaign(path)
    assert [run.state for run in states(campaign)] == ["done"] * 4
    started = [line.split()[3] for log in logs for line in log.splitlines() if "sweep: starting" in line]
    assert sorted(started) == sorted(sp.id for sp in campaign.statepoints)  # each run launched exactly once
    assert all(process.returncode == 0 for process in executors), logs


def test_a_retried_failure_resumes_from_its_checkpoint_and_keeps_its_frames(tiny_campaign):
    """A run that failed half-way (a full disk, a lost node) is resumed by --retry-failed, not started afresh:
    the frames it wrote stay bit for bit and the run ends at the campaign's orbits."""
    from ringlmp import Simulation
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.5]', orbits=0.004))
    run_dir = campaign.run_directory(campaign.statepoints[0])
    run_states.prepare(campaign, log=lambda *_: None)  # the campaign's run folder (config.toml, statepoint.json)
    with Simulation(campaign.statepoints[0].config, run_dir, progress=False) as sim:
        sim.run(more_orbits=0.002)
    status_path = run_dir / "status.json"
    status = json.loads(status_path.read_text())
    status.update(state="failed", error="No space left on device")
    status_path.write_text(json.dumps(status))
    with h5py.File(run_dir / "trajectory.h5") as h5:
        written = h5["particles/ring/position/value"][:]
    assert [run.state for run in run_local(campaign, **QUIET)] == ["failed"]  # not retried unless asked
    runs = run_local(campaign, retry_failed=True, **QUIET)
    assert [run.state for run in runs] == ["done"]
    with h5py.File(run_dir / "trajectory.h5") as h5:
        steps = h5["particles/ring/position/step"][:]
        kept = h5["particles/ring/position/value"][: len(written)]
    assert (kept == written).all() and (steps[1:] > steps[:-1]).all()
    assert steps[-1] == campaign.statepoints[0].config.n_contact_steps
