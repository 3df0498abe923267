"""run.stop_after_equilibrium: a run ends a given number of orbits after its kinetic energy's equilibrium start
(the analysis' MSER detector), keeps a checkpoint there, resumes to nothing and extends on request."""

from __future__ import annotations

import json
import math
import subprocess
import sys

import numpy as np
import pytest

from ring_synthetic import cool_then_heat
from ringlmp import Simulation, from_dict
from ringlmp.analysis.equilibrium import EquilibriumDetector
from ringlmp.config import ConfigError
from ringlmp.io.h5md import Trajectory
from ringlmp.analysis.equilibrium import DETECTOR_VERSION
from ringlmp.lifecycle.equilibrium_stop import EQUILIBRIUM_MIN_FRAMES, EquilibriumStop, still_stopped

OMEGA = 2.0 * math.pi  # s^-1: one orbit per second, so times read as orbits
FRAME = 0.05  # orbits between frames


def relaxing_energy(n_frames, relaxation_orbits=0.3, excess=4.0, noise=0.02, seed=1):
    """A warm-up: 1 + excess exp(-t / relaxation) plus white noise (relative), frames FRAME orbits apart."""
    times = np.arange(n_frames) * FRAME
    rng = np.random.default_rng(seed)
    return times, 1.0 + excess * np.exp(-times / relaxation_orbits) + noise * rng.standard_normal(n_frames)


def first_stop(watch, times, energies):
    for time, energy in zip(times, energies):
        record = watch.add(time, energy)
        if record is not None:
            return record
    return None


def test_a_relaxing_energy_stops_one_orbit_after_its_transient_has_decayed_into_the_noise():
    times, energies = relaxing_energy(120)
    record = first_stop(EquilibriumStop(1.0, OMEGA), times, energies)
    assert record is not None
    transient_at_start = 4.0 * math.exp(-record["equilibrium_orbits"] / 0.3)
    assert transient_at_start < 3 * 0.02  # the detected start is past the warm-up, to within 3 sigma of noise
    assert record["equilibrium_orbits"] < 3.0  # ... and not far past it (the transient is < 1e-4 at 3 orbits)
    assert record["orbits"] - record["equilibrium_orbits"] >= 1.0
    # the transient falls below the noise at ~1.6 orbits; MSER's start wanders later in the plateau as frames come,
    # so the stop is conservative, but within a run of 5 orbits
    assert record["orbits"] < 4.0


def test_a_heating_patch_never_stops():
    times = np.arange(101) * FRAME  # 5 orbits of steady heating: energy doubles, noise 2 %
    energies = (1.0 + times / 5.0) * (1.0 + 0.02 * np.random.default_rng(2).standard_normal(len(times)))
    assert first_stop(EquilibriumStop(1.0, OMEGA), times, energies) is None



def test_a_start_that_cools_and_then_heats_never_stops():
    """The 0.32 Pa layer's first orbit: the settling bump decays by 0.4 orbit, then the wakes heat the layer. The
    detector's version 1 calls it equilibrated at 0 orbits and stops the run at 1.1."""
    times = np.arange(101) * FRAME
    assert first_stop(EquilibriumStop(1.0, OMEGA), times, cool_then_heat(times, 0.01, 7)) is None


def test_a_stop_an_older_detector_decided_is_not_kept():
    times, energies = relaxing_energy(120)
    record = {**first_stop(EquilibriumStop(1.0, OMEGA), times, energies), "orbits_asked": 5.0}
    assert record["detector_version"] == DETECTOR_VERSION
    control = patch(stop_after_equilibrium=1.0, orbits=5.0).run
    assert still_stopped(record, control)
    unversioned = {key: value for key, value in record.items() if key != "detector_version"}  # before versions
    assert not still_stopped(unversioned, control)
    assert not still_stopped({**record, "detector_version": DETECTOR_VERSION - 1}, control)

def test_no_decision_before_enough_frames_for_mser():
    times = np.arange(EQUILIBRIUM_MIN_FRAMES) * FRAME
    flat = np.ones(EQUILIBRIUM_MIN_FRAMES)
    watch = EquilibriumStop(0.0, OMEGA)
    assert [watch.add(t, e) for t, e in zip(times[:-1], flat[:-1])] == [None] * (EQUILIBRIUM_MIN_FRAMES - 1)
    assert watch.add(times[-1], flat[-1]) is not None  # a flat series with margin 0 stops as soon as it may


def test_a_watch_given_the_history_decides_as_one_that_saw_every_frame():
    times, energies = relaxing_energy(120, seed=4)
    whole = first_stop(EquilibriumStop(1.0, OMEGA), times, energies)
    resumed = first_stop(EquilibriumStop(1.0, OMEGA, times[:30], energies[:30]), times[30:], energies[30:])
    assert resumed == whole


@pytest.mark.parametrize("value", [True, -1.0, "soon", float("nan")])
def test_bad_margins_are_refused_with_the_field_named(value):
    with pytest.raises(ConfigError, match="run.stop_after_equilibrium"):
        patch(stop_after_equilibrium=value)


# ---- the driver ------------------------------------------------------------------------------------------------
MARGIN = 0.0005  # orbits: a tiny patch's kinetic energy says "equilibrium" within its first ~10 frames


def patch(**run):
    """A 30 m patch without gravity (~140 particles), frames every 100 steps: 0.02 orbit takes a few seconds."""
    return from_dict({"patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.5, "seed": 3}, "gravity": {"enabled": False},
                      "run": {"orbits": 0.02, "output_interval": 100, "checkpoint_interval": 400, **run}})


def energy_series(path):
    trajectory = Trajectory(path)
    return trajectory.steps, trajectory.times, trajectory.observable("kinetic_energy_per_mass"), trajectory


@pytest.fixture(scope="module")
def reference(tmp_path_factory):
    """The run without the early stop, and the frame where the rule first holds, found in numpy from its file."""
    out = tmp_path_factory.mktemp("reference") / "run"
    with Simulation(patch(), out, progress=False) as sim:
        sim.run()
    steps, times, energies, trajectory = energy_series(out / "trajectory.h5")
    period = 2.0 * math.pi / trajectory.omega_orbit
    for n in range(EQUILIBRIUM_MIN_FRAMES, len(times) + 1):
        start = EquilibriumDetector(times[:n], energies[:n]).run().results
        if start.equilibrated and times[n - 1] - start.time >= MARGIN * period:
            return {"steps": steps, "times": times, "energies": energies, "period": period, "stop_frame": n - 1,
                    "start_orbits": start.time / period}
    raise AssertionError("the reference run never met the stop rule: choose another MARGIN")


def assert_stopped_where_the_reference_says(out, reference):
    steps, _, energies, _ = energy_series(out / "trajectory.h5")
    stop = reference["stop_frame"]
    assert stop < len(reference["steps"]) - 1  # it did stop early
    np.testing.assert_array_equal(steps, reference["steps"][: stop + 1])
    np.testing.assert_allclose(energies, reference["energies"][: stop + 1], rtol=1e-9)
    status = json.loads((out / "status.json").read_text())
    assert status["state"] == "done" and status["step"] == steps[-1]
    assert status["checkpoint"] == f"checkpoint.{steps[-1]}.restart" and (out / status["checkpoint"]).is_file()
    record = status["stopped_at_equilibrium"]
    assert record["equilibrium_orbits"] == pytest.approx(reference["start_orbits"], rel=1e-9)
    assert record["orbits_asked"] == 0.02 and record["margin_orbits"] == MARGIN
    return status


def test_a_run_ends_at_the_first_frame_the_rule_holds_with_a_checkpoint_there(tmp_path, reference):
    with Simulation(patch(stop_after_equilibrium=MARGIN), tmp_path / "run", progress=False) as sim:
        sim.run()
    assert_stopped_where_the_reference_says(tmp_path / "run", reference)


def test_a_resumed_run_counts_the_frames_before_its_checkpoint(tmp_path, reference):
    out = tmp_path / "run"
    with Simulation(patch(stop_after_equilibrium=MARGIN), out, progress=False) as sim:
        half = int(reference["steps"][reference["stop_frame"] // 2])  # interrupted half-way to the stop
        sim.run_to_step(half)
    assert json.loads((out / "status.json").read_text())["step"] == half
    with Simulation(None, out, resume=True, progress=False) as sim:
        sim.run()
    assert_stopped_where_the_reference_says(out, reference)


def cli(*args):
    return subprocess.run([sys.executable, "-m", "ringlmp.cli", *args], capture_output=True, text=True)


def test_a_stopped_run_resumes_to_nothing_and_extends_past_its_orbits_without_stopping(tmp_path, reference):
    config = tmp_path / "cfg.toml"
    config.write_text(patch(stop_after_equilibrium=MARGIN).to_toml())
    out = tmp_path / "run"
    assert cli("run", str(config), "--out", str(out)).returncode == 0
    status = assert_stopped_where_the_reference_says(out, reference)
    again = cli("run", "--resume", str(out))
    assert again.returncode == 0 and "nothing to do" in again.stderr
    assert json.loads((out / "status.json").read_text()) == status  # nothing changed
    longer = cli("run", "--resume", str(out), "--orbits", "0.025")
    assert longer.returncode == 0, longer.stderr
    steps, *_ = energy_series(out / "trajectory.h5")
    ran_on = reference["steps"][:-1]  # every frame of the reference but its end-of-run one: on past the first stop
    np.testing.assert_array_equal(steps[: len(ran_on)], ran_on)
    assert json.loads((out / "status.json").read_text())["orbits_done"] == pytest.approx(0.025, abs=1e-3)


def test_a_stopped_run_resumed_without_the_early_stop_runs_to_its_orbits(tmp_path, reference):
    out = tmp_path / "run"
    with Simulation(patch(stop_after_equilibrium=MARGIN), out, progress=False) as sim:
        sim.run()
    assert_stopped_where_the_reference_says(out, reference)
    off = cli("run", "--resume", str(out), "--stop-after-equilibrium", "false")
    assert off.returncode == 0, off.stderr
    steps, *_ = energy_series(out / "trajectory.h5")
    np.testing.assert_array_equal(steps, reference["steps"])  # the whole reference run, to run.orbits


def test_a_run_an_older_detector_stopped_goes_on_and_its_watch_decides_again(tmp_path, reference):
    """status.json's record without a detector version (version 1's: ringlmp.compatibility): the resumed run is not
    "nothing to do"; its watch re-reads the kept frames and stops at the next frame past the recorded stop where the
    current rule holds (found in numpy from the reference run's energies), recording its version."""
    out = tmp_path / "run"
    with Simulation(patch(stop_after_equilibrium=MARGIN), out, progress=False) as sim:
        sim.run()
    first = assert_stopped_where_the_reference_says(out, reference)
    status_path = out / "status.json"
    status = json.loads(status_path.read_text())
    del status["stopped_at_equilibrium"]["detector_version"]
    status_path.write_text(json.dumps(status))
    with Simulation(None, out, resume=True, progress=False) as sim:
        sim.run()
    steps, *_ = energy_series(out / "trajectory.h5")
    times, energies, period = reference["times"], reference["energies"], reference["period"]
    again = next(n - 1 for n in range(reference["stop_frame"] + 2, len(times) + 1)
                 if (start := EquilibriumDetector(times[:n], energies[:n]).run().results).equilibrated
                 and times[n - 1] - start.time >= MARGIN * period)
    np.testing.assert_array_equal(steps, reference["steps"][: again + 1])
    record = json.loads(status_path.read_text())["stopped_at_equilibrium"]
    assert record["detector_version"] == DETECTOR_VERSION and record["orbits"] > first["orbits_done"]
