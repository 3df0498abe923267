"""A run folder whose records were damaged or lost (a cut trajectory, a cut checkpoint, a lost status.json or
trajectory, a full disk) resumes from what is intact, never from what is not, and refuses what it cannot check
(docs/design.md, "Guarantees")."""

from __future__ import annotations

import contextlib
import json
import os
import shutil
import subprocess
import sys
import uuid
from pathlib import Path

import h5py
import numpy as np
import pytest

from ringlmp import Simulation, from_dict
from ringlmp.io import h5md
from ringlmp.lifecycle.run_folder import RunFolderError
from ringlmp.lifecycle.simulation import SimulationError


def patch(**run):
    """A 30 m patch without gravity (~140 particles): a run of 0.01 orbit takes a few seconds."""
    return from_dict({"patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.5, "seed": 3},
                      "gravity": {"enabled": False},
                      "run": {"orbits": 0.004, "output_interval": 50, "checkpoint_interval": 400, **run}})


def cli(*args):
    return subprocess.run([sys.executable, "-m", "ringlmp.cli", *args], capture_output=True, text=True)


def frames_of(path):
    """(steps, positions) of every published frame."""
    with h5py.File(path, "r", locking=False) as h5file:
        count = h5md.published_frames(h5file)
        return (h5file["particles/ring/position/step"][:count], h5file["particles/ring/position/value"][:count])


def test_a_cut_trajectory_keeps_its_intact_frames_bit_for_bit(tmp_path):
    config = patch(orbits=0.004)
    with Simulation(config, tmp_path / "r", progress=False) as sim:
        sim.run(more_orbits=0.002)
    path = tmp_path / "r" / "trajectory.h5"
    steps_before, positions_before = frames_of(path)
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * 0.8)])  # a crash mid-write: HDF5 no longer opens the file
    with pytest.raises(OSError):
        h5py.File(path, "r")
    result = cli("run", "--resume", str(tmp_path / "r"))
    assert result.returncode == 0, result.stderr
    kept = int(result.stderr.split("rebuilt with its ")[1].split()[0])
    assert 1 < kept < len(steps_before)  # more than the first frame, fewer than all: the cut lost the rest
    steps, positions = frames_of(path)
    np.testing.assert_array_equal(steps[:kept], steps_before[:kept])
    np.testing.assert_array_equal(positions[:kept], positions_before[:kept])  # recovered, not re-run
    assert np.all(np.diff(steps) > 0) and steps[-1] == config.n_contact_steps
    assert (tmp_path / "r" / "trajectory.damaged-0.h5").read_bytes() == data[: int(len(data) * 0.8)]  # kept as is


def test_with_status_lost_a_cut_newest_checkpoint_is_set_aside_for_the_older_good_one(tmp_path):
    config = patch(orbits=0.004)
    with Simulation(config, tmp_path / "r", progress=False) as sim:
        sim.run(more_orbits=0.002)
    status = json.loads((tmp_path / "r" / "status.json").read_text())
    good = tmp_path / "r" / status["checkpoint"]
    newer = tmp_path / "r" / f"checkpoint.{status['checkpoint_step'] + 300}.restart"
    newer.write_bytes(good.read_bytes()[: good.stat().st_size // 2])  # cut short, and newer than the good one
    partial = tmp_path / "r" / f"checkpoint.{status['checkpoint_step'] + 600}.restart.partial"
    partial.write_bytes(good.read_bytes()[:100])  # a write a kill cut short: never a checkpoint
    (tmp_path / "r" / "status.json").unlink()
    result = cli("run", "--resume", str(tmp_path / "r"))
    assert result.returncode == 0, result.stderr
    assert "cannot be read" in result.stderr and (tmp_path / "r" / f"{newer.name}.unreadable").is_file()
    assert not partial.exists()
    steps, _ = frames_of(tmp_path / "r" / "trajectory.h5")
    assert status["checkpoint_step"] in steps and np.all(np.diff(steps) > 0)
    assert steps[-1] == config.n_contact_steps


def test_resume_below_progress_with_status_lost_changes_nothing(tmp_path):
    with Simulation(patch(), tmp_path / "r", progress=False) as sim:
        sim.run()
    (tmp_path / "r" / "status.json").unlink()
    names = ("config.toml", "trajectory.h5", "log.lammps")
    before = {name: (tmp_path / "r" / name).read_bytes() for name in names}
    result = cli("run", "--resume", str(tmp_path / "r"), "--orbits", "0.001")
    assert result.returncode == 0 and "nothing to do" in result.stderr, result.stderr
    assert {name: (tmp_path / "r" / name).read_bytes() for name in names} == before


def test_edited_physics_is_refused_even_with_the_trajectory_gone(tmp_path):
    with Simulation(patch(), tmp_path / "r", progress=False) as sim:
        sim.run(more_orbits=0.002)
    (tmp_path / "r" / "trajectory.h5").unlink()
    (tmp_path / "r" / "config.toml").write_text(patch().replace(particles={"density": 2000.0}).to_toml())
    with pytest.raises(RunFolderError, match="edited after the run started.*statepoint"):
        Simulation(None, tmp_path / "r", resume=True, progress=False)
    (tmp_path / "r" / "config.toml").write_text(patch(orbits=0.003).to_toml())  # run control only: accepted
    with Simulation(None, tmp_path / "r", resume=True, progress=False) as sim:
        sim.run()
    assert sim.orbits_done == pytest.approx(0.003, rel=1e-3)


def test_a_nearly_full_disk_stops_the_run_cleanly_and_it_resumes_once_space_is_free(tmp_path, monkeypatch):
    from ringlmp.lifecycle import run_folder
    real = shutil.disk_usage
    calls = {"n": 0}

    def filling(path):
        calls["n"] += 1
        usage = real(path)
        return usage._replace(free=1000) if calls["n"] > 5 else usage  # the disk fills after five chunks

    monkeypatch.setattr(run_folder.shutil, "disk_usage", filling)
    config = patch(orbits=0.004, checkpoint_interval=100)
    with pytest.raises(SimulationError, match=r"nearly full \(0\.00 MiB free.*checkpoint\.\d+\.restart is kept"):
        Simulation(config, tmp_path / "r", progress=False).run()
    status = json.loads((tmp_path / "r" / "status.json").read_text())
    assert status["state"] == "failed" and "resume" in status["error"]
    steps_before, _ = frames_of(tmp_path / "r" / "trajectory.h5")
    assert list(steps_before) == [50 * i for i in range(6)]  # every frame written before the stop is there
    monkeypatch.setattr(run_folder.shutil, "disk_usage", real)
    with Simulation(None, tmp_path / "r", resume=True, progress=False) as sim:
        sim.run()
    steps, _ = frames_of(tmp_path / "r" / "trajectory.h5")
    assert np.all(np.diff(steps) > 0) and steps[-1] == config.n_contact_steps


@contextlib.contextmanager
def small_filesystem(size: str):
    """A tmpfs of `size`, unmounted afterwards; the test is skipped where mounting is not allowed."""
    mount_point = Path("/tmp") / f"ringlmp-full-{uuid.uuid4().hex[:8]}"
    mount_point.mkdir()
    if subprocess.run(["mount", "-t", "tmpfs", "-o", f"size={size}", "tmpfs", str(mount_point)],
                      capture_output=True).returncode != 0:
        mount_point.rmdir()
        pytest.skip("cannot mount a small tmpfs here (needs root)")
    try:
        yield mount_point
    finally:
        subprocess.run(["umount", str(mount_point)], capture_output=True)
        mount_point.rmdir()


def test_a_real_full_disk_gives_one_line_and_a_resumable_folder(tmp_path):
    with small_filesystem("1600k") as mount_point:
        config_path = tmp_path / "c.toml"
        config_path.write_text(patch(orbits=0.01).to_toml())
        out = mount_point / "r"
        result = cli("run", str(config_path), "--out", str(out))
        assert result.returncode == 1 and "Traceback" not in result.stderr and "HDF5" not in result.stderr
        errors = [line for line in result.stderr.splitlines() if "error" in line]
        assert len(errors) == 1 and "nearly full" in errors[0]
        assert json.loads((out / "status.json").read_text())["state"] == "failed"
        subprocess.run(["mount", "-o", "remount,size=20m", str(mount_point)], check=True)
        resumed = cli("run", "--resume", str(out))
        assert resumed.returncode == 0, resumed.stderr
        steps, _ = frames_of(out / "trajectory.h5")
        assert np.all(np.diff(steps) > 0) and steps[-1] == patch(orbits=0.01).n_contact_steps


def test_a_read_only_folder_gives_one_line_and_changes_nothing(tmp_path):
    with small_filesystem("20m") as mount_point:
        config_path = tmp_path / "c.toml"
        config_path.write_text(patch(orbits=0.004).to_toml())
        out = mount_point / "r"
        assert cli("run", str(config_path), "--out", str(out), "--orbits", "0.002").returncode == 0
        before = {path.name: path.read_bytes() for path in out.iterdir()}
        subprocess.run(["mount", "-o", "remount,ro", str(mount_point)], check=True)
        for args in (("run", "--resume", str(out)), ("run", str(config_path), "--out", str(mount_point / "new"))):
            result = cli(*args)
            assert result.returncode != 0 and "Traceback" not in result.stderr
            errors = [line for line in result.stderr.splitlines() if "error" in line]
            assert len(errors) == 1 and "Read-only file system" in errors[0] and "writable" in errors[0]
        assert {path.name: path.read_bytes() for path in out.iterdir()} == before


def _killed_run(tmp_path, name, seed=3, size=30.0, orbits=0.004):
    """A run stopped half-way with a checkpoint (status paused)."""
    config = patch(orbits=orbits).replace(patch={"seed": seed, "size_m": [size, 30.0]})
    with Simulation(config, tmp_path / name, progress=False) as sim:
        sim.run(more_orbits=orbits / 2)
    return tmp_path / name


@pytest.mark.parametrize("other", [dict(seed=4), dict(size=36.0)], ids=["same N, other seed", "other N"])
def test_another_runs_checkpoint_is_refused_before_the_trajectory_is_touched(tmp_path, other):
    run = _killed_run(tmp_path, "r")
    foreign = _killed_run(tmp_path, "other", **other)
    status = json.loads((run / "status.json").read_text())
    foreign_checkpoint = next(foreign.glob("checkpoint.*.restart"))
    (run / status["checkpoint"]).write_bytes(foreign_checkpoint.read_bytes())  # copied in under the run's name
    before = (run / "trajectory.h5").read_bytes()
    result = cli("run", "--resume", str(run))
    assert result.returncode == 1 and "Traceback" not in result.stderr
    assert f"cannot resume {run} from {status['checkpoint']}" in result.stderr
    assert (run / "trajectory.h5").read_bytes() == before


def test_edited_physics_is_refused_with_the_status_lost_and_the_trajectory_cut(tmp_path):
    run = _killed_run(tmp_path, "r")
    (run / "status.json").unlink()
    (run / "config.toml").write_text((run / "config.toml").read_text().replace("restitution_n = 0.8",
                                                                               "restitution_n = 0.5"))
    path = run / "trajectory.h5"
    path.write_bytes(path.read_bytes()[: int(path.stat().st_size * 0.9)])  # its /parameters survive the cut
    result = cli("run", "--resume", str(run))
    assert result.returncode != 0 and "contact.restitution_n" in result.stderr and "edited" in result.stderr


def _processes_running(*words):
    """Pids of the processes whose command line holds every one of `words` (from /proc: no procps needed)."""
    found = []
    for entry in Path("/proc").iterdir():
        if entry.name.isdigit():
            try:
                command = (entry / "cmdline").read_bytes().replace(b"\0", b" ").decode()
            except OSError:
                continue
            if all(word in command for word in words):
                found.append(int(entry.name))
    return found


def _mpiexec_of(run):
    return [pid for pid in _processes_running("mpiexec", "ringlmp.lifecycle.mpi_worker", str(run))]


def _holds(pid, path):
    """Whether process `pid` has `path` open."""
    try:
        return any(Path(f"/proc/{pid}/fd/{fd}").resolve() == path.resolve() for fd in os.listdir(f"/proc/{pid}/fd"))
    except OSError:
        return False


def _workers_of(run):
    return [pid for pid in _processes_running("-m ringlmp.lifecycle.mpi_worker", str(run)) if pid not in _mpiexec_of(run)]


def test_the_workers_of_a_killed_multi_rank_run_stop_and_hold_the_folder_lock_till_then(tmp_path):
    import signal
    import time
    config_path = tmp_path / "mpi.toml"
    config_path.write_text(patch(orbits=0.02, ranks=2, checkpoint_interval=2000).to_toml())
    run = tmp_path / "m"
    parent = subprocess.Popen([sys.executable, "-m", "ringlmp.cli", "run", str(config_path), "--out", str(run)],
                              stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
    deadline = time.time() + 120
    while time.time() < deadline and not (run / "status.json").is_file():
        time.sleep(0.2)
    while time.time() < deadline and json.loads((run / "status.json").read_text()).get("step", 0) < 500:
        time.sleep(0.2)
    lock_holders = [pid for pid in _workers_of(run) + _mpiexec_of(run) if _holds(pid, run / ".lock")]
    assert lock_holders  # the launched MPI processes inherited the folder's lock
    parent.send_signal(signal.SIGKILL)  # the parent only, as the OOM killer would: its workers live on
    parent.wait()
    deadline = time.time() + 60
    while _workers_of(run) and time.time() < deadline:
        time.sleep(0.2)
    assert not _workers_of(run), "the orphaned workers went on"
    status = json.loads((run / "status.json").read_text())
    assert status["state"] == "failed" and "is gone" in status["error"]
    assert status["step"] < patch(orbits=0.02).n_contact_steps  # they stopped, not ran to the end
    resumed = cli("run", "--resume", str(run))
    assert resumed.returncode == 0, resumed.stderr
    steps, _ = frames_of(run / "trajectory.h5")
    assert np.all(np.diff(steps) > 0) and steps[-1] == patch(orbits=0.02).n_contact_steps
