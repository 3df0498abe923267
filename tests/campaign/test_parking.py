"""Parking a campaign (ringlmp sweep park): a run stopped at its checkpoint, its resume state committed to git, a
fresh clone resuming it with the same statepoint id from the parked step."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import time
from pathlib import Path

import h5py
import numpy as np

from ringlmp.lifecycle import parked_run
from ringlmp.campaign import load_campaign, states
from ringlmp.campaign.parking import default_directory, park
from ringlmp.io.h5md import Trajectory

from ring_synthetic import box_edges


def _git(*args, cwd):
    subprocess.run(["git", *args], cwd=cwd, check=True, capture_output=True,
                   env=dict(os.environ, GIT_AUTHOR_NAME="t", GIT_AUTHOR_EMAIL="t@t", GIT_COMMITTER_NAME="t",
                            GIT_COMMITTER_EMAIL="t@t"))


def _sweep(path: Path, *extra) -> subprocess.Popen:
    return subprocess.Popen([sys.executable, "-m", "ringlmp.cli", "sweep", "run", str(path), "--max-cores", "1",
                             *extra], start_new_session=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)


def _status(path: Path) -> str:
    result = subprocess.run([sys.executable, "-m", "ringlmp.cli", "sweep", "status", str(path)], capture_output=True,
                            text=True, timeout=60)
    assert result.returncode == 0, result.stderr
    return result.stdout


def _wait_for_a_checkpoint(campaign, deadline_s: float = 90.0) -> None:
    """Until the run has a checkpoint past its first and is not finished."""
    status_path = campaign.run_directory(campaign.statepoints[0]) / "status.json"
    deadline = time.monotonic() + deadline_s
    while time.monotonic() < deadline:
        if status_path.is_file():
            status = json.loads(status_path.read_text())
            if status.get("checkpoint") and 0 < status.get("step", 0) < status.get("total_steps", 1) // 2:
                return
        time.sleep(0.05)
    raise AssertionError("the run never reached a checkpoint")


def test_a_parked_run_resumes_from_a_fresh_clone(tiny_campaign, tmp_path):
    repository = tmp_path / "repository"
    repository.mkdir()
    source = tiny_campaign('[sweep]\n"cohesion.strength" = [0.5]', orbits=0.02)
    path = repository / source.name
    shutil.copyfile(source, path)
    campaign = load_campaign(path)
    executor = _sweep(path)
    _wait_for_a_checkpoint(campaign)

    parked = park(campaign, log=lambda *_: None)
    executor.wait(timeout=60)  # park stopped the run and its executor
    folder = default_directory(campaign) / campaign.statepoints[0].id
    assert [p.checkpoint.parent for p in parked] == [folder]
    assert states(campaign)[0].state == "killed"
    status = json.loads((folder / "status.json").read_text())
    assert "pid" not in status and status["state"] == "killed"
    step = parked_run.parked_step(folder)
    assert step == status["step"] and len(list(folder.glob("checkpoint.*.restart.xz"))) == 1
    # parking again keeps one state per run
    park(campaign, log=lambda *_: None)
    assert len(list(folder.glob("checkpoint.*.restart.xz"))) == 1
    assert "on this machine only" not in _status(path)  # what is here is parked

    _git("init", "-q", cwd=repository)
    _git("add", path.name, "parked", cwd=repository)
    _git("commit", "-q", "-m", "parked", cwd=repository)
    clone = tmp_path / "clone"
    _git("clone", "-q", str(repository), str(clone), cwd=tmp_path)
    cloned = load_campaign(clone / path.name)
    assert not cloned.runs_directory.exists()  # a fresh machine: no run folder, only what git kept
    assert [sp.id for sp in cloned.statepoints] == [sp.id for sp in campaign.statepoints]
    listed = _status(clone / path.name)  # before anything is taken back, status names the parked state
    assert f"parked at {status['orbits_done']:.4g} orbits (step {step})" in listed, listed

    _sweep(clone / path.name).wait(timeout=180)
    run = states(cloned)[0]
    assert run.state == "done", run
    launch = json.loads((run.directory / "launch.json").read_text())
    assert "--resume" in launch["command"]
    with h5py.File(run.directory / "trajectory.h5") as h5:
        steps = list(h5["particles/ring/position/step"][:])
    # the resumed trajectory starts with the first frame after the parked step
    assert step < steps[0] <= step + (steps[1] - steps[0]) and steps == sorted(set(steps))
    assert json.loads((run.directory / "status.json").read_text())["statepoint"] == campaign.statepoints[0].id

    # status warns that the finished run's record is only on this machine until it is parked
    assert "done on this machine only" in _status(clone / path.name)
    # the finished run parks as its record: the next fresh clone knows it is done and does not run it again
    park(cloned, log=lambda *_: None)
    assert "on this machine only" not in _status(clone / path.name)
    cloned_folder = default_directory(cloned) / cloned.statepoints[0].id
    assert parked_run.parked_done(cloned_folder) and not list(cloned_folder.glob("checkpoint.*"))
    packed_frame = cloned_folder / "last_frame.h5.xz"  # with its last frame, written once
    written = (packed_frame.read_bytes(), packed_frame.stat().st_mtime_ns)
    park(cloned, log=lambda *_: None)
    assert (packed_frame.read_bytes(), packed_frame.stat().st_mtime_ns) == written
    _git("add", "-A", "parked", cwd=clone)
    _git("commit", "-q", "-m", "done", cwd=clone)
    again = tmp_path / "again"
    _git("clone", "-q", str(clone), str(again), cwd=tmp_path)
    listed = _status(again / path.name)
    assert f"parked done at {run.orbits_done:.4g} orbits" in listed, listed
    result = subprocess.run([sys.executable, "-m", "ringlmp.cli", "sweep", "run", str(again / path.name),
                             "--max-cores", "1"], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr[-2000:]
    finished = states(load_campaign(again / path.name))[0]
    assert finished.state == "done" and not (finished.directory / "trajectory.h5").exists()
    # ... and the state it ended in: the last frame of the trajectory the other machine wrote
    whole, alone = Trajectory(run.directory / "trajectory.h5"), Trajectory(finished.directory / "last_frame.h5")
    assert len(alone) == 1 and alone.steps[0] == whole.steps[-1]
    for name in ("positions_hill", "velocities_hill", "angular_velocities_hill"):
        np.testing.assert_array_equal(getattr(alone[0], name), getattr(whole[len(whole) - 1], name))


def test_run_resume_goes_on_from_a_parked_folder(tiny_campaign, tmp_path):
    """`ringlmp run --resume` on a parked folder itself expands its checkpoint and goes on from that step."""
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.5]', orbits=0.02))
    executor = _sweep(campaign.source)
    _wait_for_a_checkpoint(campaign)
    park(campaign, into=tmp_path / "parked", log=lambda *_: None)
    executor.wait(timeout=60)
    folder = tmp_path / "parked" / campaign.statepoints[0].id
    step = parked_run.parked_step(folder)
    result = subprocess.run([sys.executable, "-m", "ringlmp.cli", "run", "--resume", str(folder)],
                            capture_output=True, text=True, timeout=180)
    assert result.returncode == 0, result.stderr[-2000:]
    with h5py.File(folder / "trajectory.h5") as h5:
        steps = list(h5["particles/ring/position/step"][:])
    assert step < steps[0] <= step + (steps[1] - steps[0])
    assert json.loads((folder / "status.json").read_text())["state"] == "done"


def test_a_failed_run_parks_as_failed_and_comes_back_failed(tmp_path):
    """A run that failed (here: an operation of its own refusing at step 600, after the checkpoint at 400) parks its
    last state with its failure: on a fresh machine it is back as failed, with the error, so the sweep skips it as the
    machine it failed on does (local.runs_to_do: failed runs only with retry_failed), and resuming it deliberately
    goes on from the parked step."""
    from ringlmp import Simulation, from_dict
    from ringlmp.lifecycle.operations import Operation
    from ringlmp.lifecycle.run_folder import RunFolder
    from ringlmp.lifecycle.simulation import SimulationError

    class Refuses(Operation):
        def act(self, sim, moment):
            if moment.step >= 600:
                raise SimulationError(f"refused at step {moment.step}")

    config = from_dict({"patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.5, "seed": 3}, "gravity": {"enabled": False},
                        "run": {"orbits": 0.03, "output_interval": 200, "checkpoint_interval": 400}})
    with Simulation(config, tmp_path / "run", progress=False) as sim:
        sim.add_operation(Refuses())
        try:
            sim.run()
        except SimulationError:
            pass
    assert RunFolder(tmp_path / "run").read_status()["state"] == "failed"

    parked_run.park(tmp_path / "run", tmp_path / "parked")
    record = json.loads((tmp_path / "parked" / "status.json").read_text())
    assert record["state"] == "failed" and "refused at step 600" in record["error"]
    assert parked_run.parked_step(tmp_path / "parked") == record["step"] > 0

    assert parked_run.unpark(tmp_path / "parked", tmp_path / "fresh")  # a fresh machine's run folder
    assert RunFolder(tmp_path / "fresh").read_status()["state"] == "failed"
    with Simulation(None, tmp_path / "fresh", resume=True, progress=False) as sim:  # resumed on purpose
        sim.run()
    with h5py.File(tmp_path / "fresh" / "trajectory.h5") as h5:
        assert h5["particles/ring/position/step"][0] > record["step"]
    assert RunFolder(tmp_path / "fresh").read_status()["state"] == "done"

    # a run whose ranks died before its status could say so (the campaign's launch record has the exit code): the
    # sweep passes the failure, and the parked record is failed with it
    parked_run.park(tmp_path / "fresh", tmp_path / "parked_again", failure="exit code 1: Out of range atoms")
    again = json.loads((tmp_path / "parked_again" / "status.json").read_text())
    assert again["state"] == "failed" and again["error"] == "exit code 1: Out of range atoms"


def test_a_done_run_s_record_carries_the_last_frame_of_its_state_or_none(write_trajectory, tmp_path):
    """The record is what a fresh clone needs (not to run the run again); its last frame is a picture of the state
    the record names: made once per finished state, dropped (not kept) when the run went on and no new one can be
    made, left out when it does not read; a damaged one taken back costs the picture, never the record."""
    rng = np.random.default_rng(3)
    path = write_trajectory((rng.random((3, 20, 3)) - 0.5) * [50.0, 50.0, 4.0], 0.5, box_edges(50.0, 50.0))
    run_dir = path.parent
    (run_dir / "config.toml").write_text("# a finished run's config\n")
    (run_dir / "status.json").write_text(json.dumps({"state": "done", "step": 20, "pid": 1}))
    record = tmp_path / "parked" / "run"
    frame = record / "last_frame.h5.xz"
    assert parked_run.park_done(run_dir, record) == frame
    assert json.loads((record / "status.json").read_text()) == {"state": "done", "step": 20, "last_frame_of_step": 20}
    made = frame.read_bytes()

    (run_dir / "status.json").write_text(json.dumps({"state": "done", "step": 30}))  # the run went on here
    write_trajectory((rng.random((4, 20, 3)) - 0.5) * [50.0, 50.0, 4.0], 0.5, box_edges(50.0, 50.0),
                     name="longer.h5").replace(path)
    assert parked_run.park_done(run_dir, record) == frame and frame.read_bytes() != made  # the new state's frame
    assert json.loads((record / "status.json").read_text())["last_frame_of_step"] == 30

    fresh = tmp_path / "fresh"  # a damaged frame taken back on a fresh clone: the record, not the picture
    frame.write_bytes(frame.read_bytes()[:1000])
    assert parked_run.unpark(record, fresh)
    assert json.loads((fresh / "status.json").read_text())["state"] == "done"
    assert sorted(p.name for p in fresh.iterdir()) == ["config.toml", "status.json"]

    path.unlink()  # no trajectory here, and the run went on: its old frame is no picture of the new state
    (run_dir / "status.json").write_text(json.dumps({"state": "done", "step": 40}))
    assert parked_run.park_done(run_dir, record) is None and not frame.exists()
    assert json.loads((record / "status.json").read_text()) == {"state": "done", "step": 40}

    write_trajectory((rng.random((3, 20, 3)) - 0.5) * [50.0, 50.0, 4.0], 0.5, box_edges(50.0, 50.0))
    with h5py.File(path, "r") as h5file:
        info = h5file["particles/ring/position/value"].id.get_chunk_info_by_coord((2, 0, 0))
    data = bytearray(path.read_bytes())
    data[info.byte_offset + 8: info.byte_offset + 64] = bytes(56)  # the last frame's positions
    path.write_bytes(bytes(data))
    assert parked_run.park_done(run_dir, record) is None
    assert sorted(p.name for p in record.iterdir()) == ["config.toml", "status.json"]
    assert not [p for p in run_dir.iterdir() if p.name.startswith("tmp")]  # its scratch copy went too

    frame.write_bytes(b"a done state's frame")  # the run went on and was stopped: a checkpoint record, no frame
    (run_dir / "checkpoint.50.restart").write_bytes(b"restart")
    (run_dir / "status.json").write_text(json.dumps({"state": "killed", "step": 50,
                                                     "checkpoint": "checkpoint.50.restart"}))
    parked_run.park(run_dir, record)
    assert sorted(p.name for p in record.iterdir()) == ["checkpoint.50.restart.xz", "config.toml", "status.json"]


def test_parked_is_refused_where_nothing_parked_is_read(tiny_campaign, tmp_path):
    path = tiny_campaign('[sweep]\n"cohesion.strength" = [0.5]')
    result = subprocess.run([sys.executable, "-m", "ringlmp.cli", "sweep", "report", str(path), "--parked",
                             str(tmp_path / "p")], capture_output=True, text=True, timeout=60)
    assert result.returncode != 0 and "--parked is an option of `ringlmp sweep run`, `status` and `park`" in \
        result.stderr, result.stderr
    assert not (tmp_path / "p").exists()


def test_status_names_a_checkpoint_newer_than_its_parked_state(tiny_campaign, tmp_path):
    """A run that went on past its parked step (or was never parked) is named as on this machine only; once its
    newest checkpoint is parked, it is not."""
    from ringlmp.campaign.parking import unparked_notes
    from ringlmp.campaign.run_states import RunState
    campaign = load_campaign(tiny_campaign('[sweep]\n"cohesion.strength" = [0.5]'))
    statepoint = campaign.statepoints[0]
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "checkpoint.200.restart").write_bytes(b"state")
    (run_dir / "status.json").write_text(json.dumps({"state": "killed", "checkpoint": "checkpoint.200.restart",
                                                     "checkpoint_step": 200, "step": 200}))
    run = RunState(statepoint, run_dir, "killed", 0.5, 1.0, has_checkpoint=True)
    parked = tmp_path / "parked"
    assert "nothing parked" in unparked_notes(campaign, [run], parked)[statepoint.id]
    folder = parked / statepoint.id
    folder.mkdir(parents=True)
    (folder / "status.json").write_text(json.dumps({"state": "killed", "checkpoint_step": 100}))
    (folder / "checkpoint.100.restart.xz").write_bytes(b"older")
    assert "step 200 is on this machine only (parked at step 100)" in unparked_notes(campaign, [run], parked)[
        statepoint.id]
    (folder / "checkpoint.100.restart.xz").rename(folder / "checkpoint.200.restart.xz")
    assert unparked_notes(campaign, [run], parked) == {}
