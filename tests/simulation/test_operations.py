"""The run loop's operations: triggers select the moments they say, a user's operation sees exactly the frames its
trigger selects without changing the run (the trajectory is the one of a run without it), an operation's failure
fails the run with its reason, and the run folder keeps checkpoints as the loop asks."""

from __future__ import annotations

import json

import numpy as np
import pytest

from ringlmp import Simulation, from_dict
from ringlmp.config import ConfigError
from ringlmp.io.h5md import Trajectory
from ringlmp.lifecycle.operations import AfterChunks, AtCheckpoints, AtFrames, Moment, Operation, Trigger
from ringlmp.lifecycle.run_folder import RunFolder
from ringlmp.lifecycle.simulation import SimulationError


def patch(**run):
    """A 30 m patch without gravity (~140 particles): 0.004 orbit, a frame every 200 steps."""
    return from_dict({"patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.5, "seed": 3},
                      "gravity": {"enabled": False},
                      "run": {"orbits": 0.004, "output_interval": 200, "checkpoint_interval": 400, **run}})


def moment(step, *, frame=True, ending=False, first=False):
    return Moment(step=step, time=float(step), orbits=step / 1e4, frame=frame, ending=ending, first=first)


def test_triggers_select_the_moments_they_name():
    every_third = AtFrames(every=3)
    every_third.output_every = 10
    assert [s for s in range(10, 100, 10) if every_third(moment(s))] == [30, 60, 90]
    assert every_third(moment(0, first=True)) and every_third(moment(45, ending=True))
    assert not every_third(moment(30, frame=False))
    checkpoints = AtCheckpoints(40)
    assert [s for s in range(10, 100, 10) if checkpoints(moment(s))] == [40, 80]
    assert checkpoints(moment(50, ending=True)) and not checkpoints(moment(0, first=True))
    assert AfterChunks()(moment(10)) and not AfterChunks()(moment(0, first=True))
    with pytest.raises(TypeError):
        Trigger()  # a trigger says when: the base class alone cannot
    with pytest.raises(ValueError, match="every"):
        AtFrames(every=0)


class FrameLog(Operation):
    """Records the steps and the largest height it is shown."""

    def __init__(self, every=1):
        self.trigger = AtFrames(every=every)
        self.steps, self.heights, self.started, self.finished = [], [], 0, 0

    def start(self, sim):
        self.started += 1

    def act(self, sim, moment):
        self.steps.append(moment.step)
        self.heights.append(float(np.max(np.abs(moment.state.positions[:, 2]))))

    def finish(self, sim):
        self.finished += 1


def test_a_users_operation_sees_its_frames_and_changes_nothing(tmp_path):
    config = patch(orbits=0.012)
    with Simulation(config, tmp_path / "plain", progress=False) as sim:
        sim.run()
    log = FrameLog(every=2)
    with Simulation(config, tmp_path / "watched", progress=False) as sim:
        sim.add_operation(log)
        sim.run()
    plain, watched = Trajectory(tmp_path / "plain" / "trajectory.h5"), Trajectory(tmp_path / "watched" / "trajectory.h5")
    assert np.array_equal(plain.steps, watched.steps)
    last = watched.n_frames - 1
    assert np.array_equal(plain[last].positions_hill, watched[last].positions_hill)  # bitwise: same chunks
    output_every = int(plain.steps[1] - plain.steps[0])
    expected = [int(s) for s in plain.steps if (s // output_every) % 2 == 0 or s == plain.steps[-1]]
    assert log.steps == expected  # the starting frame, every second frame, the last one
    heights = [float(np.max(np.abs(watched[int(i)].positions_hill[:, 2])))
               for i in np.flatnonzero(np.isin(watched.steps, expected))]
    assert log.heights == pytest.approx(heights, rel=0, abs=1e-9)  # it saw the frames the trajectory holds
    assert (log.started, log.finished) == (1, 1)


class Refuses(Operation):
    def act(self, sim, moment):
        if moment.step >= 400:
            raise SimulationError(f"refused at step {moment.step}")


def test_a_failing_operation_fails_the_run_with_its_reason_and_keeps_what_was_written(tmp_path):
    with Simulation(patch(orbits=0.012), tmp_path / "r", progress=False) as sim:
        sim.add_operation(Refuses())
        with pytest.raises(SimulationError, match="refused at step 400"):
            sim.run()
    status = json.loads((tmp_path / "r" / "status.json").read_text())
    assert status["state"] == "failed" and "refused at step 400" in status["error"]
    steps = Trajectory(tmp_path / "r" / "trajectory.h5").steps
    assert list(steps) == [0, 200, 400]  # the frame at 400 was written before the operation acted
    with Simulation(None, tmp_path / "r", resume=True, progress=False) as sim:  # and the run resumes
        sim.run()
    assert json.loads((tmp_path / "r" / "status.json").read_text())["state"] == "done"


def test_operations_of_ones_own_are_refused_where_they_cannot_run(tmp_path):
    with Simulation(patch(ranks=2), tmp_path / "two", progress=False) as sim:
        with pytest.raises(ConfigError, match="run.ranks = 2"):
            sim.add_operation(FrameLog())
    with Simulation(patch(), tmp_path / "one", progress=False) as sim:
        with pytest.raises(TypeError, match="Operation"):
            sim.add_operation(lambda sim, moment: None)


def test_the_run_folder_keeps_the_newest_checkpoint_and_the_retained_ones(tmp_path):
    folder = RunFolder(tmp_path / "r")
    folder.path.mkdir()
    status = {}
    for step in (100, 200, 300, 400, 500):
        folder.checkpoint(step, partial=True).write_bytes(b"restart")
        folder.keep_checkpoint(step, retained_every=200, status=status)
        on_disk = json.loads(folder.status_file.read_text())
        assert on_disk["checkpoint"] == f"checkpoint.{step}.restart" and on_disk["checkpoint_step"] == step
    assert [p.name for p in folder.kept_checkpoints()] == ["checkpoint.200.restart", "checkpoint.400.restart",
                                                          "checkpoint.500.restart"]
    assert not list(folder.path.glob("*.partial"))
