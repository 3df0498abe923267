"""Run states from status.json: a finished rRESPA run (steps counted in outer steps) is done, not to be resumed."""

from __future__ import annotations

import json

from ringlmp.analysis.equilibrium import DETECTOR_VERSION
from ringlmp.campaign import from_mapping
from ringlmp.campaign.run_states import directory_state
from ringlmp.model.plan import schedule


def one_run_campaign(tmp_path):
    """A one-statepoint campaign without gravity in tmp_path, and an empty run folder for its run."""
    campaign = from_mapping({"campaign": {"name": "t"}, "base": {"patch": {"size_m": [30.0, 30.0]},
                                                                "gravity": {"enabled": False}},
                             "sweep": {"cohesion.strength": [0.0]}}, directory=tmp_path)
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    return campaign, run_dir


def test_finished_respa_run_is_done_and_a_longer_campaign_extends_it(tmp_path):
    data = {"campaign": {"name": "t"}, "base": {"patch": {"size_m": [30.0, 30.0]},
                                               "gravity": {"enabled": False, "respa_inner": 8},
                                               "run": {"orbits": 0.5}},
            "sweep": {"cohesion.strength": [0.0]}}
    campaign = from_mapping(data, directory=tmp_path)
    statepoint = campaign.statepoints[0]
    plan = schedule(statepoint.config, respa_inner=8)  # the LAMMPS steps the driver counts
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    (run_dir / "status.json").write_text(json.dumps({
        "state": "done", "step": plan.n_lammps_steps, "total_steps": plan.n_lammps_steps,
        "steps_per_orbit": plan.lammps_steps_per_orbit, "orbits_done": plan.n_lammps_steps / plan.lammps_steps_per_orbit}))
    assert plan.n_lammps_steps < statepoint.config.n_contact_steps  # outer steps are fewer than contact steps
    assert directory_state(run_dir, statepoint).state == "done"
    longer = from_mapping({**data, "base": {**data["base"], "run": {"orbits": 1.0}}}, directory=tmp_path)
    assert directory_state(run_dir, longer.statepoints[0]).state == "killed"  # to be extended by resuming


def test_a_failed_launch_resumed_by_hand_is_running_while_its_process_lives(tmp_path):
    import subprocess
    import sys
    campaign, run_dir = one_run_campaign(tmp_path)
    (run_dir / "launch.json").write_text(json.dumps({"pid": 999999999, "returncode": 1}))  # the launch that failed
    # a stand-in for `ringlmp run --resume run` (pid_alive wants a ringlmp command line)
    process = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(60)", "ringlmp-run-resume"])
    try:
        (run_dir / "status.json").write_text(json.dumps({"state": "running", "step": 10, "pid": process.pid}))
        assert directory_state(run_dir, campaign.statepoints[0]).state == "running"
    finally:
        process.kill()
        process.wait()
    assert directory_state(run_dir, campaign.statepoints[0]).state == "failed"  # its process gone: the failure shows


def test_a_run_stopped_at_equilibrium_is_done_until_the_campaign_asks_for_more_orbits(tmp_path):
    data = {"campaign": {"name": "t"}, "base": {"patch": {"size_m": [30.0, 30.0]}, "gravity": {"enabled": False},
                                               "run": {"orbits": 5.0, "stop_after_equilibrium": 1.0}},
            "sweep": {"cohesion.strength": [0.0]}}
    statepoint = from_mapping(data, directory=tmp_path).statepoints[0]
    plan = schedule(statepoint.config, respa_inner=1)
    run_dir = tmp_path / "run"
    run_dir.mkdir()
    step = plan.lammps_steps_per_orbit * 3  # stopped at 3 of 5 orbits
    (run_dir / "status.json").write_text(json.dumps({
        "state": "done", "step": step, "steps_per_orbit": plan.lammps_steps_per_orbit, "orbits_done": 3.0,
        "stopped_at_equilibrium": {"equilibrium_orbits": 2.0, "orbits": 3.0, "orbits_asked": 5.0,
                                   "margin_orbits": 1.0, "detector_version": DETECTOR_VERSION}}))
    assert directory_state(run_dir, statepoint).state == "done"

    def with_run(**run):
        changed = {**data, "base": {**data["base"], "run": {**data["base"]["run"], **run}}}
        return from_mapping(changed, directory=tmp_path).statepoints[0]

    assert directory_state(run_dir, with_run(orbits=8.0)).state == "killed"  # asked for more orbits: extend it
    assert directory_state(run_dir, with_run(stop_after_equilibrium=2.0)).state == "killed"  # a longer margin
    assert directory_state(run_dir, with_run(stop_after_equilibrium=False)).state == "killed"  # to run.orbits
    assert directory_state(run_dir, with_run(stop_after_equilibrium=0.5)).state == "done"  # already past it
    status = json.loads((run_dir / "status.json").read_text())
    del status["stopped_at_equilibrium"]["detector_version"]  # a stop an older detector decided: re-examined
    (run_dir / "status.json").write_text(json.dumps(status))
    assert directory_state(run_dir, statepoint).state == "killed"


def test_a_campaign_resume_passes_its_early_stop_on(tmp_path):
    from ringlmp.campaign.run_states import RunState, run_command
    data = {"campaign": {"name": "t"}, "base": {"patch": {"size_m": [30.0, 30.0]}, "gravity": {"enabled": False},
                                               "run": {"orbits": 5.0, "stop_after_equilibrium": 1.5}},
            "sweep": {"cohesion.strength": [0.0]}}
    statepoint = from_mapping(data, directory=tmp_path).statepoints[0]
    (tmp_path / "status.json").write_text("{}")
    command = run_command("python", tmp_path, RunState(statepoint, tmp_path, "killed", 1.0, 5.0))
    assert command[command.index("--stop-after-equilibrium") + 1] == "1.5"
    assert command[command.index("--orbits") + 1] == "5.0"


def test_a_run_stopped_by_a_signal_is_killed_not_failed_though_its_launch_exited_nonzero(tmp_path):
    campaign, run_dir = one_run_campaign(tmp_path)
    (run_dir / "launch.json").write_text(json.dumps({"pid": 999999999, "returncode": 130}))  # ringlmp's interrupt
    (run_dir / "status.json").write_text(json.dumps({"state": "killed", "step": 10, "pid": 999999999,
                                                     "checkpoint": "checkpoint.10.restart",
                                                     "error": "terminated by signal 15"}))
    (run_dir / "checkpoint.10.restart").write_text("")
    assert directory_state(run_dir, campaign.statepoints[0]).state == "killed"  # the next sweep resumes it
    (run_dir / "status.json").write_text(json.dumps({"state": "running", "step": 10, "pid": 999999999}))
    assert directory_state(run_dir, campaign.statepoints[0]).state == "failed"  # died without a word: a failure
    # a later launch (a resume) that failed before it wrote a word: the old "killed" must not hide its failure
    (run_dir / "status.json").write_text(json.dumps({"state": "killed", "step": 10, "updated": 1000.0,
                                                     "checkpoint": "checkpoint.10.restart"}))
    (run_dir / "launch.json").write_text(json.dumps({"pid": 999999999, "started": 2000.0, "returncode": 1}))
    assert directory_state(run_dir, campaign.statepoints[0]).state == "failed"
    (run_dir / "launch.json").write_text(json.dumps({"pid": 999999999, "started": 500.0, "returncode": 1}))
    assert directory_state(run_dir, campaign.statepoints[0]).state == "killed"  # resumed by hand after it


def test_an_exited_unreaped_ringlmp_process_is_not_alive():
    """A zombie (exited, not yet waited for) has an empty command line: pid_alive must look at its state."""
    import subprocess
    import sys
    import time
    from ringlmp.campaign.run_states import pid_alive
    process = subprocess.Popen([sys.executable, "-c", "import time; time.sleep(0.5)", "ringlmp-run-resume"])
    deadline = time.monotonic() + 10
    while not pid_alive(process.pid) and time.monotonic() < deadline:  # until its exec shows
        time.sleep(0.01)
    assert pid_alive(process.pid)
    time.sleep(1.5)  # it has exited; not reaped yet, so a zombie
    assert not pid_alive(process.pid)
    process.wait()
    assert not pid_alive(process.pid)


def test_a_campaign_edited_between_its_runs_keeps_each_runs_physics(tmp_path):
    """Physics edited in the campaign file makes new statepoints (new run folders), the old runs stay as they were;
    a run's config.toml edited by hand is put back to its statepoint's at the next sweep."""
    from ringlmp.campaign import run_states
    data = {"campaign": {"name": "t"}, "base": {"patch": {"size_m": [30.0, 30.0]}, "gravity": {"enabled": False}},
            "sweep": {"particles.density": [900.0, 1000.0]}}
    campaign = from_mapping(data, directory=tmp_path)
    run_states.prepare(campaign, log=lambda _line: None)
    first = [campaign.run_directory(sp) for sp in campaign.statepoints]
    texts = [(directory / "config.toml").read_text() for directory in first]
    edited = first[0] / "config.toml"
    edited.write_text(texts[0].replace("restitution_n = 0.8", "restitution_n = 0.3"))
    run_states.prepare(campaign, log=lambda _line: None)
    assert edited.read_text() == texts[0]  # the statepoint's physics, not the hand edit
    changed = from_mapping({**data, "base": {**data["base"], "contact": {"restitution_n": 0.5}}}, directory=tmp_path)
    run_states.prepare(changed, log=lambda _line: None)
    second = [changed.run_directory(sp) for sp in changed.statepoints]
    assert not set(first) & set(second)  # new physics, new folders
    assert [(directory / "config.toml").read_text() for directory in first] == texts  # the old runs untouched
