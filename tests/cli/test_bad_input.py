"""Every subcommand on bad input: one line on stderr, a non-zero exit, no traceback, nothing created."""

from __future__ import annotations

import subprocess
import sys

import h5py
import numpy as np
import pytest


def cli(*args, cwd=None):
    return subprocess.run([sys.executable, "-m", "ringlmp.cli", *args], capture_output=True, text=True, cwd=cwd)


@pytest.fixture
def bad_files(tmp_path):
    files = {"empty": tmp_path / "empty.h5", "random": tmp_path / "random.h5", "not_h5md": tmp_path / "plain.h5",
             "truncated": tmp_path / "truncated.h5", "garbage_dump": tmp_path / "garbage.lammpstrj",
             "empty_dump": tmp_path / "empty.lammpstrj", "bad_toml": tmp_path / "bad.toml"}
    files["empty"].write_bytes(b"")
    files["random"].write_bytes(np.random.default_rng(0).bytes(4096))
    with h5py.File(files["not_h5md"], "w") as handle:
        handle["data"] = np.arange(10)
    with h5py.File(tmp_path / "whole.h5", "w") as handle:
        handle.create_group("particles/ring/position").create_dataset("value", data=np.zeros((3, 5, 3)))
    whole = (tmp_path / "whole.h5").read_bytes()
    files["truncated"].write_bytes(whole[: len(whole) // 3])
    files["garbage_dump"].write_text("ITEM: TIMESTEP\nnot a number\nITEM: stuff\n")
    files["empty_dump"].write_text("")
    files["bad_toml"].write_text("[patch\nsize_m = ")
    return files


def assert_one_line_error(result):
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert result.returncode != 0, result.stdout
    assert "Traceback" not in result.stderr and len(lines) == 1, result.stderr
    assert lines[0].startswith("ringlmp: error:")


@pytest.mark.parametrize("kind", ["empty", "random", "not_h5md", "truncated"])
def test_analyze_bad_files(bad_files, tmp_path, kind):
    out = tmp_path / "never-made"
    result = cli("analyze", str(bad_files[kind]), "--out", str(out))
    assert_one_line_error(result)
    assert str(bad_files[kind].name) in result.stderr
    assert not out.exists()


@pytest.mark.parametrize("kind", ["garbage_dump", "empty_dump", "empty"])
def test_convert_bad_dumps(bad_files, tmp_path, kind):
    result = cli("convert", str(bad_files[kind]), "-o", str(tmp_path / "out.h5"), "--omega", "1e-4",
                 "--timestep", "0.1")
    assert_one_line_error(result)
    assert not (tmp_path / "out.h5").exists()


def test_run_render_and_sweep_on_bad_files(bad_files, tmp_path):
    for args in (("run", str(bad_files["bad_toml"]), "--out", str(tmp_path / "o")),
                 ("render", str(bad_files["bad_toml"]), "-o", str(tmp_path / "o")),
                 ("run", str(tmp_path / "missing.toml")),
                 ("sweep", "status", str(bad_files["bad_toml"])),
                 ("sweep", "run", str(tmp_path / "missing.toml")),
                 ("sweep", "status", str(tmp_path / "a.toml"), str(tmp_path / "b.toml")),
                 ("sweep", "status", str(tmp_path / "a.toml"), "--out", str(tmp_path / "o")),
                 ("analyze", str(tmp_path / "missing-dir")),
                 ("run", "--frobnicate")):
        assert_one_line_error(cli(*args, cwd=tmp_path))
    assert not (tmp_path / "o").exists()
    two_without_out = cli("sweep", "report", str(tmp_path / "a.toml"), str(tmp_path / "b.toml"), cwd=tmp_path)
    assert_one_line_error(two_without_out)
    assert "--out" in two_without_out.stderr


def test_corrupt_status_is_reported_in_one_line(tmp_path):
    run = tmp_path / "r"
    run.mkdir()
    (run / "config.toml").write_text('[patch]\nsize_m = [30.0, 30.0]\n[gravity]\nenabled = false\n')
    (run / "status.json").write_text("{not json")
    result = cli("run", "--resume", str(run))
    assert_one_line_error(result)
    assert "status.json" in result.stderr


@pytest.mark.parametrize("args, option", [
    (["analyze", "X", "--rays", "0"], "--rays"), (["analyze", "X", "--rays", "-5"], "--rays"),
    (["analyze", "X", "--omega", "-1"], "--omega"), (["movie", "X", "--dpi", "0"], "--dpi"),
    (["movie", "X", "--fps", "0"], "--fps"), (["movie", "X", "--fps", "nan"], "--fps"),
    (["convert", "X", "--omega", "0"], "--omega"), (["convert", "X", "--timestep", "-0.1"], "--timestep")])
def test_numeric_options_out_of_range_are_refused_before_anything_runs(tmp_path, args, option):
    run = tmp_path / "run"
    run.mkdir()
    args = [str(run) if a == "X" else a for a in args]
    result = cli(*args, "--out" if args[0] == "analyze" else "-o",
                 str(tmp_path / ("od" if args[0] == "analyze" else "out.gif")))
    assert_one_line_error(result)
    assert option in result.stderr and "> 0" in result.stderr
    assert not (tmp_path / "od").exists() and not (tmp_path / "out.gif").exists()


def test_convert_names_the_frame_range(tmp_path, state_file):
    start = state_file(np.array([[0.0, 0.0, 0.0]]), np.zeros((1, 3)), np.diag([30.0, 30.0, 100.0]))
    result = cli("convert", str(start), "-o", str(tmp_path / "out.bin"), "--frames", "999", "--omega", "1e-4")
    assert_one_line_error(result)
    assert "frames [999] out of range 0..0" in result.stderr
    assert not (tmp_path / "out.bin").exists()
    renamed = cli("convert", str(start), "-o", str(tmp_path / "out.bin"), "--frame", "0", "--omega", "1e-4")
    assert_one_line_error(renamed)
    assert "--frame is now --frames" in renamed.stderr


@pytest.mark.parametrize("status", ['{"step": "abc"}', '{"checkpoint": 5, "step": 10}', '{"step": true}'])
def test_status_fields_of_the_wrong_type_are_reported_naming_the_file(tmp_path, status):
    run = tmp_path / "r"
    run.mkdir()
    (run / "config.toml").write_text('[patch]\nsize_m = [30.0, 30.0]\n[gravity]\nenabled = false\n')
    (run / "status.json").write_text(status)
    result = cli("run", "--resume", str(run))
    assert_one_line_error(result)
    assert "status.json" in result.stderr and "corrupt" in result.stderr


def test_a_binary_file_given_as_config_is_named(tmp_path):
    config = tmp_path / "cfg.toml"
    config.write_bytes(bytes(range(256)) * 4)
    for args in (["run", str(config), "--out", str(tmp_path / "out")],
                 ["render", str(config), "-o", str(tmp_path / "d")]):
        result = cli(*args)
        assert_one_line_error(result)
        assert "cfg.toml" in result.stderr and "UTF-8" in result.stderr
    assert not (tmp_path / "out").exists() and not (tmp_path / "d").exists()
