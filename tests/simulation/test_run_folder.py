"""A run folder is safe: one writer, live readers, no silent overwrite, physics frozen on resume, blow-ups stopped,
damaged trajectories rebuilt, every failure recorded (docs/design.md, "Guarantees")."""

from __future__ import annotations

import json
import subprocess
import sys
import time

import h5py
import numpy as np
import pytest

from ringlmp import Simulation, from_dict
from ringlmp.io.h5md import Trajectory
from ringlmp.lifecycle.operations import Operation
from ringlmp.lifecycle.run_folder import RunFolderError
from ringlmp.lifecycle.simulation import SimulationError


def patch(**run):
    """A 30 m patch without gravity (~140 particles): a run of 0.01 orbit takes a few seconds."""
    return from_dict({"patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.5, "seed": 3},
                      "gravity": {"enabled": False},
                      "run": {"orbits": 0.004, "output_interval": 200, "checkpoint_interval": 400, **run}})


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ringlmp.cli", *args], capture_output=True, text=True, cwd=cwd)


def start_cli_run(config_path, out):
    return subprocess.Popen([sys.executable, "-m", "ringlmp.cli", "run", str(config_path), "--out", str(out)],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True)


def wait_for_frames(path, count, timeout=120.0):
    deadline = time.time() + timeout
    while time.time() < deadline:
        try:
            if Trajectory(path).n_frames >= count:
                return
        except Exception:  # noqa: BLE001 - not created yet
            pass
        time.sleep(0.2)
    raise AssertionError(f"{path} never reached {count} frames")


def steps_of(path):
    with h5py.File(path, "r", locking=False) as h5file:
        return h5file["particles/ring/position/step"][:]


def test_a_second_run_into_a_running_folder_is_refused_and_the_first_finishes_clean(tmp_path):
    config_path = tmp_path / "a.toml"
    config_path.write_text(patch(orbits=0.03).to_toml())
    other = tmp_path / "b.toml"
    other.write_text(patch(orbits=0.01).replace(patch={"seed": 9}).to_toml())
    first = start_cli_run(config_path, tmp_path / "same")
    wait_for_frames(tmp_path / "same" / "trajectory.h5", 2)
    second = cli("run", str(other), "--out", str(tmp_path / "same"), "--force")
    assert second.returncode != 0 and "in use" in second.stderr and "Traceback" not in second.stderr
    assert first.wait(timeout=300) == 0, first.stderr
    steps = steps_of(tmp_path / "same" / "trajectory.h5")
    assert np.all(np.diff(steps) > 0) and steps[-1] == patch(orbits=0.03).n_contact_steps
    assert json.loads((tmp_path / "same" / "status.json").read_text())["state"] == "done"


def open_between_frame_writes(path, attempts: int = 50) -> h5py.File:
    """Plain h5py.File(path, "r"), opened again while it lands in a frame write: the writer holds the file for the
    frame's few milliseconds, and HDF5 refuses the file while it is open for writing (docs/h5md_layout.md)."""
    for _ in range(attempts - 1):
        try:
            return h5py.File(path, "r")
        except OSError as err:
            assert "already open for write" in str(err) or "addr overflow" in str(err), err
            time.sleep(0.05)
    return h5py.File(path, "r")


def test_a_reader_holding_the_file_open_does_not_stop_the_run(tmp_path):
    config_path = tmp_path / "c.toml"
    config_path.write_text(patch(orbits=0.03, output_interval=100).to_toml())
    run = start_cli_run(config_path, tmp_path / "live")
    path = tmp_path / "live" / "trajectory.h5"
    wait_for_frames(path, 2)
    seen = []
    with open_between_frame_writes(path) as held:  # plain h5py, default locking, held while the run appends
        for _ in range(10):
            try:
                seen.append(held["particles/ring/position/value"].shape[0])
            except (OSError, KeyError):  # without SWMR a held handle may meet metadata in flux: the run goes on
                pass
            time.sleep(0.3)
    live = Trajectory(path)  # ringlmp's reader sees the published frames of a live run
    assert live.n_frames >= 2 and np.all(np.isfinite(live[live.n_frames - 1].positions_hill))
    assert run.wait(timeout=300) == 0, run.stderr
    assert json.loads((tmp_path / "live" / "status.json").read_text())["state"] == "done"
    assert Trajectory(path).n_frames > max(seen)


def test_a_finished_run_is_not_overwritten_without_force(tmp_path):
    config = patch()
    Simulation(config, tmp_path / "old", progress=False).run().close()
    before = steps_of(tmp_path / "old" / "trajectory.h5")
    with pytest.raises(RunFolderError, match="--force"):
        Simulation(config.replace(patch={"seed": 4}), tmp_path / "old", progress=False)
    refused = cli("run", "--out", str(tmp_path / "old"))
    assert refused.returncode != 0 and "--force" in refused.stderr
    np.testing.assert_array_equal(steps_of(tmp_path / "old" / "trajectory.h5"), before)
    with Simulation(config.replace(patch={"seed": 4}), tmp_path / "old", force=True, progress=False) as sim:
        sim.run()
    assert "seed = 4" in (tmp_path / "old" / "config.toml").read_text()


def test_resume_without_status_uses_the_newest_checkpoint(tmp_path):
    config = patch(orbits=0.004)
    with Simulation(config, tmp_path / "r", progress=False) as sim:
        sim.run(more_orbits=0.002)
    checkpoint = json.loads((tmp_path / "r" / "status.json").read_text())["checkpoint"]
    (tmp_path / "r" / "status.json").unlink()
    with Simulation(None, tmp_path / "r", resume=True, progress=False) as sim:
        assert sim.lammps_step == int(checkpoint.split(".")[1])  # its progress is the checkpoint's
        sim.run()
    steps = steps_of(tmp_path / "r" / "trajectory.h5")
    assert steps[0] == 0 and np.all(np.diff(steps) > 0) and steps[-1] == config.n_contact_steps
    assert int(checkpoint.split(".")[1]) in steps  # continued from it, not from step 0


@pytest.mark.parametrize("field, value", [("particles.density", 2000.0), ("contact.restitution_n", 0.5),
                                          ("run.timestep", 0.05)])
def test_resume_refuses_edited_physics_naming_the_field(tmp_path, field, value):
    with Simulation(patch(), tmp_path / "r", progress=False) as sim:
        sim.run(more_orbits=0.002)
    section, key = field.split(".")
    edited = patch().replace(**{section: {key: value}})
    (tmp_path / "r" / "config.toml").write_text(edited.to_toml())
    with pytest.raises(RunFolderError, match=field.replace(".", r"\.")):
        Simulation(None, tmp_path / "r", resume=True, progress=False)
    result = cli("run", "--resume", str(tmp_path / "r"))
    assert result.returncode != 0 and field in result.stderr


def test_resume_accepts_new_run_control(tmp_path):
    with Simulation(patch(), tmp_path / "r", progress=False) as sim:
        sim.run()
    result = cli("run", "--resume", str(tmp_path / "r"), "--orbits", "0.006")
    assert result.returncode == 0, result.stderr
    assert steps_of(tmp_path / "r" / "trajectory.h5")[-1] == patch(orbits=0.006).n_contact_steps


def test_a_resume_with_a_larger_neighbor_skin_follows_the_same_physics(tmp_path):
    """run.neighbor_skin is run control (a hot layer's resume needs a larger one, benchmarks/RESULTS.md issue 30):
    the resumed segment's LAMMPS has the new skin, and the run ends where an uninterrupted one with the default skin
    does (the same pairs interact: round-off only)."""
    with Simulation(patch(orbits=0.008), tmp_path / "straight", progress=False) as sim:
        sim.run()
    with Simulation(patch(), tmp_path / "r", progress=False) as sim:
        sim.run()
    result = cli("run", "--resume", str(tmp_path / "r"), "--orbits", "0.008", "--set", "run.neighbor_skin=0.8")
    assert result.returncode == 0, result.stderr
    skins = [line.split()[1] for line in (tmp_path / "r" / "log.lammps").read_text().splitlines()
             if line.startswith("neighbor ")]
    assert skins[0] == "0.5" and skins[-1] == "0.8"  # the first segment's, then the resumed one's
    with h5py.File(tmp_path / "straight" / "trajectory.h5", "r") as a, h5py.File(tmp_path / "r" / "trajectory.h5") as b:
        assert a["particles/ring/position/step"][-1] == b["particles/ring/position/step"][-1]
        np.testing.assert_allclose(b["particles/ring/position/value"][-1], a["particles/ring/position/value"][-1],
                                   rtol=0, atol=1e-9)


def test_resume_below_progress_or_of_a_finished_run_changes_nothing(tmp_path):
    with Simulation(patch(), tmp_path / "r", progress=False) as sim:
        sim.run()
    before = {name: (tmp_path / "r" / name).read_bytes() for name in ("config.toml", "status.json", "trajectory.h5")}
    for args in (("--orbits", "0.001"), ()):
        result = cli("run", "--resume", str(tmp_path / "r"), *args)
        assert result.returncode == 0 and "nothing to do" in result.stderr and "Traceback" not in result.stderr
    after = {name: (tmp_path / "r" / name).read_bytes() for name in before}
    assert after == before


@pytest.mark.parametrize("bad, field", [("[run]\ntimestep = 2.0", "run.timestep"),
                                        ("[contact]\nk_n = 1e-3", "contact.k_n")])
def test_settings_that_cannot_be_integrated_are_refused_before_lammps(tmp_path, bad, field):
    path = tmp_path / "bad.toml"
    path.write_text(f"[patch]\nsize_m = [30.0, 30.0]\ntau_dyn = 0.5\n[gravity]\nenabled = false\n{bad}\n")
    result = cli("run", str(path), "--out", str(tmp_path / "out"))
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode == 2 and len(lines) == 1 and field in lines[0] and "range" in lines[0]
    assert not (tmp_path / "out").exists()


def test_a_blow_up_stops_the_run_failed_and_keeps_the_last_good_checkpoint(tmp_path, state_file):
    # two particles flying into each other at 5 m/s: the spring (peak overlap 0.7 m/s per m/s) cannot stop them
    edges = np.diag([30.0, 30.0, 100.0])
    start = state_file(np.array([[-3.0, 0.0, 0.0], [3.0, 0.0, 0.0], [10.0, 10.0, 0.0]]),
                       np.array([[2.5, 0.0, 0.0], [-2.5, 0.0, 0.0], [0.0, 0.0, 0.0]]), edges)
    config = from_dict({"patch": {"size_m": [30.0, 30.0], "initial_state": str(start), "tau_dyn": 0.01},
                        "gravity": {"enabled": False},
                        "run": {"orbits": 0.001, "output_interval": 5, "checkpoint_interval": 5}})
    with pytest.raises(SimulationError, match="blow-up .* overlap"):
        Simulation(config, tmp_path / "run", progress=False).run()
    status = json.loads((tmp_path / "run" / "status.json").read_text())
    assert status["state"] == "failed" and "overlap" in status["error"] and "\n" not in status["error"]
    kept = sorted(p.name for p in (tmp_path / "run").glob("checkpoint.*.restart"))
    assert kept == [status["checkpoint"]]  # the last good one, from before the blow-up
    assert status["checkpoint_step"] == status["step"] and status["step"] > 0
    assert not list((tmp_path / "run").glob("*.tmp"))


def test_a_truncated_trajectory_is_rebuilt_on_resume(tmp_path):
    config = patch(orbits=0.004)
    with Simulation(config, tmp_path / "r", progress=False) as sim:
        sim.run(more_orbits=0.002)
    path = tmp_path / "r" / "trajectory.h5"
    data = path.read_bytes()
    path.write_bytes(data[: len(data) // 2])  # a crash mid-write or a full disk
    result = cli("run", "--resume", str(tmp_path / "r"))
    assert result.returncode == 0, result.stderr
    assert "damaged" in result.stderr and (tmp_path / "r" / "trajectory.damaged-0.h5").is_file()
    steps = Trajectory(path).steps
    assert np.all(np.diff(steps) > 0) and steps[-1] == config.n_contact_steps


def test_a_failed_write_sets_failed_with_its_reason_and_leaves_no_temporary_file(tmp_path, monkeypatch):
    from ringlmp.io import h5md
    calls = {"n": 0}
    original = h5md.append_frame

    def full_disk(*args, **kwargs):
        calls["n"] += 1
        if calls["n"] == 3:
            raise OSError(28, "No space left on device")
        return original(*args, **kwargs)

    monkeypatch.setattr(h5md, "append_frame", full_disk)
    with pytest.raises(OSError, match="No space"):
        Simulation(patch(), tmp_path / "r", progress=False).run()
    status = json.loads((tmp_path / "r" / "status.json").read_text())
    assert status["state"] == "failed" and "No space left" in status["error"]
    assert not list((tmp_path / "r").glob("*.tmp"))
    assert Simulation(None, tmp_path / "r", resume=True, progress=False).run().orbits_done == pytest.approx(
        0.004, rel=1e-3)


def test_a_resume_without_any_checkpoint_keeps_the_old_frames_and_recomputes_from_the_start(tmp_path):
    with Simulation(patch(output_interval=50, checkpoint_interval=100000), tmp_path / "r", progress=False) as sim:
        sim.run(more_orbits=0.0005)  # ends with a checkpoint of its last step: remove it and the status
    for path in (tmp_path / "r").glob("checkpoint.*.restart"):
        path.unlink()
    (tmp_path / "r" / "status.json").unlink()
    before = steps_of(tmp_path / "r" / "trajectory.h5")
    with h5py.File(tmp_path / "r" / "trajectory.h5", "r") as h5file:
        positions_before = h5file["particles/ring/position/value"][:]
    result = cli("run", "--resume", str(tmp_path / "r"))
    assert result.returncode == 0, result.stderr
    steps = steps_of(tmp_path / "r" / "trajectory.h5")  # recomputed from step 0, its frames kept as written
    np.testing.assert_array_equal(steps[:len(before)], before)
    with h5py.File(tmp_path / "r" / "trajectory.h5", "r") as h5file:
        np.testing.assert_array_equal(h5file["particles/ring/position/value"][:len(before)], positions_before)
    assert steps[-1] == patch().n_contact_steps and np.all(np.diff(steps) > 0)
    assert not list((tmp_path / "r").glob("trajectory.before-restart-*.h5"))


def test_sigterm_stops_the_run_as_killed_and_it_resumes(tmp_path):
    import signal
    config_path = tmp_path / "c.toml"
    config_path.write_text(patch(orbits=0.02, output_interval=50, checkpoint_interval=100).to_toml())
    run = start_cli_run(config_path, tmp_path / "t")
    deadline = time.time() + 120
    while time.time() < deadline:  # status.json is replaced atomically: safe to poll
        status_path = tmp_path / "t" / "status.json"
        if status_path.is_file() and json.loads(status_path.read_text()).get("step", 0) >= 150:
            break
        time.sleep(0.1)
    run.send_signal(signal.SIGTERM)
    assert run.wait(timeout=120) != 0
    status = json.loads((tmp_path / "t" / "status.json").read_text())
    assert status["state"] == "killed" and "signal" in status["error"]
    result = cli("run", "--resume", str(tmp_path / "t"))
    assert result.returncode == 0, result.stderr
    steps = steps_of(tmp_path / "t" / "trajectory.h5")
    assert np.all(np.diff(steps) > 0) and steps[-1] == patch(orbits=0.02).n_contact_steps


def test_request_stop_ends_the_run_after_its_chunk_with_everything_written(tmp_path):
    import threading
    from ringlmp.lifecycle.simulation import Stopped
    config = patch(orbits=0.2, output_interval=50, checkpoint_interval=100)
    with Simulation(config, tmp_path / "s", progress=False) as sim:
        timer = threading.Timer(3.0, sim.request_stop, args=("asked to stop",))
        timer.start()
        with pytest.raises(Stopped):
            sim.run()
        step = sim.lammps_step
    status = json.loads((tmp_path / "s" / "status.json").read_text())
    assert status["state"] == "killed" and status["error"] == "asked to stop"
    assert 0 < step < config.n_contact_steps and status["step"] == step
    assert steps_of(tmp_path / "s" / "trajectory.h5")[-1] == step  # the chunk's frame is there
    assert status["checkpoint_step"] == step and (tmp_path / "s" / status["checkpoint"]).is_file()  # and its work


class StopsAt(Operation):
    """Asks the run to stop at the frame of step `step` (as SIGTERM would arrive during that chunk)."""

    def __init__(self, step):
        self.step = step

    def act(self, sim, moment):
        if moment.step == self.step:
            sim.request_stop("asked to stop")


def test_a_stop_asked_for_in_the_last_chunk_ends_the_run_done(tmp_path):
    """The last chunk's frame, checkpoint and progress are written whether or not a stop was asked for during
    it: the run is complete, so it is done (not killed at its end with nothing left to resume)."""
    config = patch()
    with Simulation(config, tmp_path / "s", progress=False) as sim:
        sim.add_operation(StopsAt(config.n_contact_steps))
        sim.run()
    status = json.loads((tmp_path / "s" / "status.json").read_text())
    assert status["state"] == "done" and "error" not in status and status["step"] == config.n_contact_steps
    assert (tmp_path / "s" / "snapshot.png").is_file()
    from ringlmp.lifecycle.simulation import Stopped
    with Simulation(config, tmp_path / "early", progress=False) as sim:  # one chunk earlier it does stop
        sim.add_operation(StopsAt(1600))  # the frame before the last (output every 200 of 1743 steps)
        with pytest.raises(Stopped):
            sim.run()
    assert json.loads((tmp_path / "early" / "status.json").read_text())["state"] == "killed"


def test_a_run_killed_after_its_last_step_was_written_resumes_to_done_without_stepping(tmp_path):
    """SIGKILL between the last chunk's writes and "done" leaves status "running" at the last step with a dead pid
    (and a stop before the fix above left "killed" there): resuming marks it done and draws its snapshot; it does
    not say "nothing to do" and leave it unfinished for ever."""
    config = patch()
    with Simulation(config, tmp_path / "r", progress=False) as sim:
        sim.run()
    status_file = tmp_path / "r" / "status.json"
    frames = steps_of(tmp_path / "r" / "trajectory.h5")
    for left in ({"state": "running", "pid": 2 ** 22 + 12345}, {"state": "killed", "error": "terminated by signal 15"}):
        status = {**json.loads(status_file.read_text()), **left}
        status_file.write_text(json.dumps(status))
        (tmp_path / "r" / "snapshot.png").unlink()
        result = cli("run", "--resume", str(tmp_path / "r"))
        assert result.returncode == 0, result.stderr
        assert "marked done" in result.stderr
        after = json.loads(status_file.read_text())
        assert after["state"] == "done" and "error" not in after and after["step"] == config.n_contact_steps
        assert (tmp_path / "r" / "snapshot.png").is_file()
        np.testing.assert_array_equal(steps_of(tmp_path / "r" / "trajectory.h5"), frames)  # nothing re-stepped
    again = cli("run", "--resume", str(tmp_path / "r"))  # and a done run is left as it is
    assert again.returncode == 0 and "nothing to do" in again.stderr


def test_a_closed_simulation_refuses_to_run_and_changes_nothing(tmp_path):
    with Simulation(patch(), tmp_path / "r", progress=False) as sim:
        sim.run()
    before = steps_of(tmp_path / "r" / "trajectory.h5")
    files = sorted(p.name for p in (tmp_path / "r").iterdir())
    for call in (lambda: sim.run(more_orbits=0.002), sim.run, sim.state):
        with pytest.raises(RuntimeError, match="closed"):
            call()
    np.testing.assert_array_equal(steps_of(tmp_path / "r" / "trajectory.h5"), before)
    assert sorted(p.name for p in (tmp_path / "r").iterdir()) == files
    with Simulation(None, tmp_path / "r", resume=True, progress=False) as again:  # the way to go on
        again.run(more_orbits=0.002)
    assert steps_of(tmp_path / "r" / "trajectory.h5")[-1] > before[-1]


def test_resume_with_a_config_file_takes_its_run_control_and_refuses_its_physics(tmp_path):
    with Simulation(patch(), tmp_path / "r", progress=False) as sim:
        sim.run()
    longer = tmp_path / "longer.toml"
    longer.write_text(patch(orbits=0.006).to_toml())
    result = cli("run", str(longer), "--resume", "--out", str(tmp_path / "r"))
    assert result.returncode == 0, result.stderr
    assert steps_of(tmp_path / "r" / "trajectory.h5")[-1] == patch(orbits=0.006).n_contact_steps
    denser = tmp_path / "denser.toml"
    denser.write_text(patch(orbits=0.008).replace(particles={"density": 2000.0}).to_toml())
    before = (tmp_path / "r" / "trajectory.h5").read_bytes()
    refused = cli("run", str(denser), "--resume", "--out", str(tmp_path / "r"))
    assert refused.returncode != 0 and "particles.density" in refused.stderr
    assert (tmp_path / "r" / "trajectory.h5").read_bytes() == before


def test_render_into_a_running_folder_is_refused_even_with_force(tmp_path):
    config_path = tmp_path / "a.toml"
    config_path.write_text(patch(orbits=0.03).to_toml())
    run = start_cli_run(config_path, tmp_path / "live")
    wait_for_frames(tmp_path / "live" / "trajectory.h5", 2)
    deck_before = (tmp_path / "live" / "in.lmp").read_text()
    other = tmp_path / "b.toml"
    other.write_text(patch(orbits=0.01).replace(patch={"seed": 9}).to_toml())
    rendered = cli("render", str(other), "-o", str(tmp_path / "live"), "--force")
    assert rendered.returncode != 0 and "in use" in rendered.stderr
    assert (tmp_path / "live" / "in.lmp").read_text() == deck_before
    assert run.wait(timeout=300) == 0, run.stderr
    assert json.loads((tmp_path / "live" / "status.json").read_text())["state"] == "done"


def test_render_force_into_a_finished_run_replaces_the_run_not_half_of_it(tmp_path):
    with Simulation(patch(), tmp_path / "r", progress=False) as sim:
        sim.run()
    other = tmp_path / "b.toml"
    other.write_text(patch().replace(patch={"seed": 9}).to_toml())
    refused = cli("render", str(other), "-o", str(tmp_path / "r"))
    assert refused.returncode != 0 and "--force" in refused.stderr
    assert cli("render", str(other), "-o", str(tmp_path / "r"), "--force").returncode == 0
    left = sorted(p.name for p in (tmp_path / "r").iterdir() if p.name != ".lock")
    assert left == ["config.toml", "in.lmp", "initial.data"] and "seed = 9" in (tmp_path / "r" / "config.toml").read_text()


def test_a_resume_of_no_run_makes_no_folder_and_nothing_to_do_writes_nothing(tmp_path):
    config_path = tmp_path / "c.toml"
    config_path.write_text(patch().to_toml())
    result = cli("run", str(config_path), "--resume", "--out", str(tmp_path / "never"))
    assert result.returncode != 0 and "does not exist" in result.stderr and not (tmp_path / "never").exists()
    assert cli("run", "--resume", str(tmp_path / "never")).returncode != 0 and not (tmp_path / "never").exists()
    with Simulation(patch(), tmp_path / "r", progress=False) as sim:
        sim.run()
    again = cli("run", "--resume", str(tmp_path / "r"))
    assert again.returncode == 0 and "nothing to do" in again.stderr and "wrote" not in again.stdout
