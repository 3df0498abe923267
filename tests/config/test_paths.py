"""A relative path in a config is relative to the config file's folder; the run folder records it resolved."""

from __future__ import annotations

import subprocess
import sys

import h5py
import numpy as np
import pytest

import ringlmp
from ringlmp.io.h5md import Trajectory


def write_start(state_file, directory):
    edges = np.diag([30.0, 30.0, 100.0])
    positions = np.array([[-5.0, 0.0, 0.0], [5.0, 3.0, 0.5], [0.0, -8.0, -0.5]])
    return state_file(positions, np.zeros((3, 3)), edges, name="init.h5")


def cli(*args, cwd):
    return subprocess.run([sys.executable, "-m", "ringlmp.cli", *args], capture_output=True, text=True, cwd=cwd)


def test_initial_state_beside_the_config_is_found_from_any_working_directory(tmp_path, state_file):
    start = write_start(state_file, tmp_path)
    config_dir = start.parent
    (config_dir / "cfg.toml").write_text('[patch]\nsize_m = [30.0, 30.0]\ntau_dyn = 0.01\ninitial_state = "init.h5"\n'
                                         '[gravity]\nenabled = false\n[run]\norbits = 0.0005\noutput_interval = 50\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    for cwd in (config_dir, config_dir.parent, elsewhere):
        out = tmp_path / f"run-{cwd.name}"
        result = cli("run", str(config_dir / "cfg.toml"), "--out", str(out), cwd=cwd)
        assert result.returncode == 0, result.stderr
        assert Trajectory(out / "trajectory.h5").n_particles == 3
        with h5py.File(out / "trajectory.h5", "r") as h5file:  # the file's 3 particles, not the config's tau_dyn
            parameters = h5file["parameters"].attrs
            sigma = 3 * 4.0 / 3.0 * np.pi * 1000.0 / 900.0  # three 1 m spheres of 1000 kg m-3 on 30 m x 30 m
            assert parameters["n_particles"] == 3 and parameters["surface_density"] == pytest.approx(sigma)
            assert parameters["toomre_wavelength"] == pytest.approx(
                4 * np.pi**2 * 6.674e-11 * sigma / parameters["omega_orbit"]**2, rel=1e-3)
        recorded = ringlmp.load(out / "config.toml").physics.patch.initial_state
        assert recorded == str(start.resolve())
    rendered = cli("render", str(config_dir / "cfg.toml"), "-o", str(tmp_path / "deck"), cwd=elsewhere)
    assert rendered.returncode == 0, rendered.stderr
    assert "3 atoms" in (tmp_path / "deck" / "initial.data").read_text()
    resumed = cli("run", "--resume", str(tmp_path / "run-elsewhere"), "--orbits", "0.001", cwd=tmp_path)
    assert resumed.returncode == 0, resumed.stderr


CONFIG_WITH_START = ('[patch]\nsize_m = [30.0, 30.0]\ntau_dyn = 0.01\ninitial_state = "init.h5"\n'
                     '[gravity]\nenabled = false\n')


def test_load_refuses_a_missing_or_mismatched_initial_state_before_any_run(tmp_path, state_file):
    (tmp_path / "nostart").mkdir()
    (tmp_path / "nostart" / "missing.toml").write_text(CONFIG_WITH_START)
    with_start = write_start(state_file, tmp_path).parent / "cfg.toml"
    with_start.write_text(CONFIG_WITH_START.replace("[30.0, 30.0]", "[40.0, 40.0]"))  # init.h5 is 30 m x 30 m
    for path, message in ((tmp_path / "nostart" / "missing.toml", "no such file"), (with_start, "30 m x 30 m")):
        try:
            ringlmp.load(path)
        except ringlmp.ConfigError as err:
            assert "patch.initial_state" in str(err) and message in str(err)
        else:
            raise AssertionError(f"{path} loaded")
        rendered = cli("render", str(path), "-o", str(tmp_path / "deck"), cwd=tmp_path)
        assert rendered.returncode != 0 and "patch.initial_state" in rendered.stderr
        assert "Traceback" not in rendered.stderr and not (tmp_path / "deck").exists()


def test_a_campaign_resolves_initial_state_against_the_file_that_names_it(tmp_path, state_file, monkeypatch):
    from ringlmp.campaign.spec import load_campaign
    start = write_start(state_file, tmp_path)
    project = start.parent / "proj"
    project.mkdir()
    start.rename(project / "init.h5")
    (project / "cfg.toml").write_text(CONFIG_WITH_START)  # a base file: relative to its own folder
    (tmp_path / "by_file.toml").write_text('base = "proj/cfg.toml"\n[sweep]\n"patch.seed" = [1, 2]\n')
    (project / "inline.toml").write_text(  # inline base tables: relative to the campaign file
        '[base.patch]\nsize_m = [30.0, 30.0]\ntau_dyn = 0.01\ninitial_state = "init.h5"\n[base.gravity]\n'
        'enabled = false\n[sweep]\n"patch.seed" = [1, 2]\n')
    elsewhere = tmp_path / "elsewhere"
    elsewhere.mkdir()
    for campaign_file in (tmp_path / "by_file.toml", project / "inline.toml"):
        ids = []
        for cwd in (tmp_path, elsewhere):
            monkeypatch.chdir(cwd)
            campaign = load_campaign(campaign_file)
            assert {sp.config.physics.patch.initial_state for sp in campaign.statepoints} == {str(project / "init.h5")}
            ids.append([sp.id for sp in campaign.statepoints])
        assert ids[0] == ids[1]  # the working directory does not change the physics, so not the ids


def test_with_gravity_a_start_file_of_another_surface_density_is_refused_naming_tau_dyn(tmp_path, state_file):
    """Gravity's PPPM and rRESPA step are set from the config's Sigma: a start file whose particles make another
    Sigma is refused with the tau_dyn that matches it; without gravity it is accepted (Sigma is then recorded
    from the particles, not used)."""
    grid = np.stack(np.meshgrid(np.arange(10) * 3.0 - 13.5, np.arange(10) * 3.0 - 13.5), -1).reshape(-1, 2)
    positions = np.column_stack([grid, np.zeros(100)])  # 100 unit spheres on 30 m x 30 m: tau = 100 pi / 900
    state_file(positions, np.zeros((100, 3)), np.diag([30.0, 30.0, 100.0]), name="init.h5")
    tau_file = 100 * np.pi / 900.0
    body = '[patch]\nsize_m = [30.0, 30.0]\ntau_dyn = {tau}\ninitial_state = "init.h5"\n[gravity]\nenabled = {g}\n'
    (tmp_path / "wrong.toml").write_text(body.format(tau=0.5, g="true"))
    with pytest.raises(ringlmp.ConfigError, match=r"patch.tau_dyn = 0.5 .* set patch.tau_dyn = 0.349") as err:
        ringlmp.load(tmp_path / "wrong.toml")
    assert "surface density" in str(err.value)
    (tmp_path / "right.toml").write_text(body.format(tau=round(tau_file, 4), g="true"))
    assert ringlmp.load(tmp_path / "right.toml").physics.surface_density == pytest.approx(100 * 4188.79 / 900, rel=1e-3)
    (tmp_path / "free.toml").write_text(body.format(tau=0.5, g="false"))
    ringlmp.load(tmp_path / "free.toml")


def test_the_run_banner_counts_the_start_files_particles(tmp_path, state_file):
    write_start(state_file, tmp_path)  # 3 particles where the config's tau_dyn = 0.2 would make 57
    (tmp_path / "cfg.toml").write_text(CONFIG_WITH_START.replace("tau_dyn = 0.01", "tau_dyn = 0.2")
                                       + "[run]\norbits = 0.0002\n")
    result = cli("run", "cfg.toml", "--out", "r", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    assert "ringlmp: 3 particles from " in result.stderr
