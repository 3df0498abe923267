"""The campaign cost estimate counts contact steps on both sides and never reads the working directory."""

from __future__ import annotations

import os

import pytest

from ringlmp.campaign import presets
from ringlmp.campaign.presets import cost_per_particle_step, estimate_cost, preset_path
from ringlmp.campaign.spec import load_campaign


def test_measured_cost_is_per_contact_step_and_independent_of_the_working_directory(tmp_path, monkeypatch):
    monkeypatch.setattr(presets, "CACHE_PATH", tmp_path / "cache" / "cost.json")
    (tmp_path / "benchmarks").mkdir()
    (tmp_path / "benchmarks" / "RESULTS.json").write_text('{"cost_per_particle_step_us": 1000.0}')  # a decoy
    monkeypatch.chdir(tmp_path)
    value, source = cost_per_particle_step()
    assert "RESULTS" not in source
    # full physics costs 0.05-0.5 core-us per particle per contact step on any recent core (benchmarks/RESULTS.md);
    # dividing by LAMMPS steps (167 contact steps each) instead would give ~10-15 us
    assert 0.01 < value < 1.0
    cached, cached_source = cost_per_particle_step()
    assert cached == value and "cached" in cached_source
    campaign = load_campaign(preset_path("paper"), directory=tmp_path / "paper")
    estimate = estimate_cost(campaign, cost_us=value)
    expected = sum(sp.config.physics.n_particles * sp.config.n_contact_steps for sp in campaign.statepoints) * value / 3.6e9
    assert estimate["core_hours"] == pytest.approx(expected, rel=1e-12)
    assert os.getcwd() == str(tmp_path)


def test_softer_springs_cost_more_gravity_per_contact_step():
    # softening lowers rRESPA's M (167 -> 41 at s = 4): gravity is evaluated 4x as often per contact step
    from ringlmp import from_dict
    stiff = from_dict({"patch": {"size_lambda": [1.5, 1.5]}})
    soft = stiff.replace(contact={"softening": 4.0})
    assert presets.run_cost_us(soft, 0.1, stiff) > presets.run_cost_us(stiff, 0.1, stiff) == pytest.approx(0.1)


# ---- structure and progress (ringlmp.campaign.cost) ------------------------------------------------------------
TRANSITION = """[campaign]
name = "transition"
[base.patch]
tau_dyn = 1.4
size_lambda = [2.0, 2.0]
[base.particles]
radius = 1.0
density = 1000.0
[base.cohesion]
model = "bridge"
[base.gravity]
enabled = true
[base.run]
orbits = 5.0
[sweep]
"cohesion.strength" = [0.32, 7.0]
"""


def _loop_lines(seconds: list[float], steps: int, atoms: int) -> str:
    return "".join(f"run {steps} post no\nLoop time of {s} on 1 procs for {steps} steps with {atoms} atoms\n\n"
                   for s in seconds)


def test_regimes_follow_the_hill_parameter_and_the_escape_speed():
    from ringlmp import from_dict
    from ringlmp.campaign import cost
    base = {"patch": {"tau_dyn": 1.4, "size_lambda": [1.0, 1.0]}, "particles": {"density": 1000.0},
            "gravity": {"enabled": True}, "cohesion": {"model": "bridge", "strength": 0.32}}
    wakes = from_dict(base)
    assert cost.regime(wakes) == "wakes"  # r_h = 0.85 at rho 1000, a = 1e8 m
    assert cost.regime(wakes.replace(gravity={"enabled": False})) == "dilute"
    assert cost.regime(wakes.replace(particles={"density": 250.0})) == "dilute"  # r_h = 0.54
    weak = wakes.replace(particles={"density": 500.0})  # r_h = 0.67: weaker wakes, a smaller factor
    assert 1.0 < cost.structure_factor(weak) < cost.structure_factor(wakes)
    clumps = wakes.replace(cohesion={"strength": 7.0})
    assert cost.regime(clumps) == "clumps"
    # softening divides c by s and keeps v_esc: the same regime, the same escape ratio
    soft = clumps.replace(contact={"softening": 4.0})
    assert cost.regime(soft) == "clumps"
    assert cost.escape_ratio(soft) == pytest.approx(cost.escape_ratio(clumps), rel=1e-12)
    # structure costs more than a dilute layer (by how much each is measured: benchmarks/RESULTS.md)
    assert min(cost.structure_factor(clumps), cost.structure_factor(wakes)) > cost.structure_factor(
        wakes.replace(gravity={"enabled": False})) == 1.0


def test_logged_cost_counts_every_chunk_and_prices_the_rest_at_the_recent_fastest_chunk(tmp_path):
    from ringlmp.campaign import cost
    # 10 chunks of 100 LAMMPS steps (M = 10, 1000 particles) at an orbit of 400 LAMMPS steps: the last half orbit
    # is the last 2 chunks; the structure formed after chunk 4 (1 s -> 3 s per chunk), one chunk slowed by load
    seconds = [1.0] * 4 + [3.0] * 4 + [9.0, 3.0]
    (tmp_path / "log.lammps").write_text("LAMMPS (22 Jul 2025)\n" + _loop_lines(seconds, 100, 1000))
    logged = cost.logged_cost(tmp_path, 10, 400.0)
    assert logged.core_seconds == pytest.approx(sum(seconds))
    assert logged.contact_steps == 10 * 100 * 10
    assert logged.recent_us == pytest.approx(1e6 * 3.0 / (100 * 1000 * 10))  # not the loaded 9 s chunk
    total, spent = cost.run_core_hours(1000, 20000, 123.0, logged)
    assert spent == pytest.approx(sum(seconds) / 3600)
    assert total == pytest.approx(spent + 1000 * 10000 * logged.recent_us / 3.6e9)
    assert cost.logged_cost(tmp_path / "missing", 10, 400.0) is None


def test_estimate_uses_the_structure_and_a_started_runs_own_log(tmp_path, monkeypatch):
    from ringlmp.campaign import cost
    from ringlmp.model.plan import make_plan
    monkeypatch.setattr(presets, "cost_per_particle_step", lambda: (0.05, "test value"))
    path = tmp_path / "transition.toml"
    path.write_text(TRANSITION)
    campaign = load_campaign(path, directory=tmp_path / "transition")
    fresh = estimate_cost(campaign)
    wakes, clumps = fresh["runs"]
    assert (wakes["regime"], clumps["regime"]) == ("wakes", "clumps")
    assert wakes["model_us"] == pytest.approx(wakes["dilute_us"] * cost.STRUCTURE_FACTORS["wakes"])
    assert clumps["model_us"] == pytest.approx(clumps["dilute_us"] * cost.STRUCTURE_FACTORS["clumps"])
    assert fresh["core_hours"] > 2.5 * fresh["dilute_core_hours"]
    assert fresh["core_hours_spent"] == 0.0 and fresh["runs_from_log"] == 0
    # the first run has done 1 orbit at 100 s per chunk of 130 LAMMPS steps (the c = 0.32 Pa run's ~0.18 us)
    statepoint = campaign.statepoints[0]
    plan = make_plan(statepoint.config)
    chunks = round(plan.schedule.lammps_steps_per_orbit / 130)
    directory = campaign.run_directory(statepoint)
    directory.mkdir(parents=True)
    (directory / "log.lammps").write_text(_loop_lines([100.0] * chunks, 130, statepoint.config.physics.n_particles))
    started = estimate_cost(campaign)
    run = started["runs"][0]
    rate = 1e6 * 100.0 / (130 * plan.respa_inner * statepoint.config.physics.n_particles)
    assert run["logged_us"] == pytest.approx(rate)
    assert run["core_hours_spent"] == pytest.approx(100.0 * chunks / 3600)
    done_steps = chunks * 130 * plan.respa_inner
    assert run["core_hours"] == pytest.approx(
        run["core_hours_spent"] + statepoint.config.physics.n_particles * (statepoint.config.n_contact_steps - done_steps)
        * rate / 3.6e9)
    assert started["runs_from_log"] == 1 and started["runs"][1] == fresh["runs"][1]
    line = presets.describe_estimate(campaign, started)
    assert "1 run from its own log" in line and "1 from the dilute cost (test value)" in line


def test_time_left_is_the_remaining_orbits_at_the_recent_cost_over_the_ranks(tmp_path):
    from ringlmp.campaign import cost
    from ringlmp.campaign.run_states import RunState
    from ringlmp.model.plan import make_plan
    path = tmp_path / "transition.toml"
    path.write_text(TRANSITION)
    campaign = load_campaign(path, directory=tmp_path / "transition")
    sp = campaign.statepoints[0]
    plan = make_plan(sp.config)
    directory = campaign.run_directory(sp)
    directory.mkdir(parents=True)
    atoms = sp.config.physics.n_particles
    (directory / "log.lammps").write_text(_loop_lines([50.0, 20.0, 20.0], 100, atoms))
    run = RunState(sp, directory, "killed", 1.5, 5.0)
    per_contact_step = 20.0 / (100 * plan.respa_inner)  # s, the fastest recent chunk
    contact_steps_left = 3.5 * plan.schedule.lammps_steps_per_orbit * plan.respa_inner
    assert cost.hours_left(run, plan) == pytest.approx(contact_steps_left * per_contact_step / 3600, rel=1e-9)
    assert cost.hours_left(RunState(sp, tmp_path / "none", "killed", 0.0, 5.0), plan) is None


def test_a_pending_runs_expected_wall_time_is_the_cached_cost_times_its_structure_over_its_ranks(tmp_path,
                                                                                                  monkeypatch):
    """`sweep status` and the `ringlmp run` banner: this machine's cached measurement carried to the run's PPPM and
    M, times the regime's structure factor, over run.ranks; nothing is measured when no measurement is cached."""
    import json
    import subprocess
    import sys

    from ringlmp.campaign import cost
    monkeypatch.setattr(presets, "CACHE_PATH", tmp_path / "none.json")
    path = tmp_path / "transition.toml"
    path.write_text(TRANSITION)
    campaign = load_campaign(path, directory=tmp_path / "transition")
    config = campaign.statepoints[1].config
    assert presets.cached_cost_per_particle_step() is None
    cache = tmp_path / "cost.json"
    cache.write_text(json.dumps({presets.COST_KEY: 0.05, "time": 0.0, "unit": "contact step"}))
    monkeypatch.setattr(presets, "CACHE_PATH", cache)
    assert presets.cached_cost_per_particle_step() == 0.05
    us = presets.run_cost_us(config, 0.05, presets.measurement_config()) * cost.STRUCTURE_FACTORS[cost.regime(config)]
    expected = config.physics.n_particles * config.n_contact_steps * us / 3.6e9 / config.run.ranks
    assert presets.expected_wall_hours(config, 0.05) == pytest.approx(expected, rel=1e-12)
    two = config.replace(run={"ranks": 2})
    assert presets.expected_wall_hours(two, 0.05) == pytest.approx(expected / 2, rel=1e-12)
    # the status line of a pending run says it (the CLI in a process whose cache is this file)
    script = (f"import ringlmp.campaign.presets as p; from pathlib import Path; p.CACHE_PATH = Path({str(cache)!r}); "
              f"from ringlmp.cli import main; raise SystemExit(main(['sweep', 'status', {str(path)!r}, '--dir', "
              f"{str(tmp_path / 'transition')!r}]))")
    result = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True, timeout=120)
    assert result.returncode == 0, result.stderr
    line = next(line for line in result.stdout.splitlines() if line.startswith(campaign.statepoints[1].id))
    hours = expected
    text = f"{hours:.2g} h" if hours >= 1 else f"{60 * hours:.2g} min"
    assert f"~{text} expected on {config.run.ranks} free cores" in line
