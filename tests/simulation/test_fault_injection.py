"""Faults injected at random moments — SIGKILL and SIGTERM to the driver and its MPI workers, kills in the middle
of a frame write and of a checkpoint write — over many cycles on 1 and 2 ranks: the final trajectory has every
frame once, in order, and equals an uninterrupted run's. RINGLMP_FAULT_CYCLES sets the number of
faulted cycles (default 8 on 1 rank, 5 on 2)."""

from __future__ import annotations

import fcntl
import json
import os
import random
import signal
import subprocess
import sys
import time
from collections import Counter
from pathlib import Path

import numpy as np
import pytest

from ringlmp import Simulation, from_dict
from ringlmp.io import h5md

FAULTS_DIR = Path(__file__).parent / "faults"  # sitecustomize.py: the in-process faults (RINGLMP_FAULT)
KINDS = ("SIGKILL", "SIGTERM", "frame", "checkpoint")
LOCK_WAIT_S = 10.0  # s a killed run's processes may take to free its folder


def patch(ranks: int):
    """A 60 m patch without gravity (~560 particles), 0.012 orbit in 96 frames and 24 checkpoints."""
    return from_dict({"patch": {"size_m": [60.0, 60.0], "tau_dyn": 0.5, "seed": 5},
                      "gravity": {"enabled": False},
                      "run": {"orbits": 0.012, "output_interval": 50, "checkpoint_interval": 200, "ranks": ranks}})


def frames_of(path):
    trajectory = h5md.Trajectory(path)
    return trajectory.steps, np.array([frame.positions_hill for frame in trajectory])


def progress(out: Path) -> int:
    """The step status.json reports (-1 before there is one)."""
    try:
        return int(json.loads((out / "status.json").read_text()).get("step", -1))
    except (OSError, ValueError):
        return -1


def faulted_cycle(command, out: Path, kind: str, rng: random.Random) -> bool:
    """Run `command` with one fault of `kind`: a signal to the whole process group a random moment (0-0.3 s) after
    the run has made progress, or a kill inside the K-th frame or checkpoint write; True if the fault landed (the
    run did not finish first)."""
    env = dict(os.environ, PYTHONPATH=os.pathsep.join([str(FAULTS_DIR), os.environ.get("PYTHONPATH", "")]))
    if kind in ("frame", "checkpoint"):
        env["RINGLMP_FAULT"] = f"{kind}:{rng.randint(1, 3)}"
    before = progress(out)
    process = subprocess.Popen(command, env=env, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                               start_new_session=True)
    try:
        if kind.startswith("SIG"):
            deadline = time.time() + 300
            while progress(out) <= before and process.poll() is None and time.time() < deadline:
                time.sleep(0.01)
            time.sleep(rng.uniform(0.0, 0.3))
            if process.poll() is None:
                os.killpg(process.pid, getattr(signal, kind))
        process.wait(timeout=300)
    finally:
        try:
            os.killpg(process.pid, signal.SIGKILL)  # whatever the fault left of the group
        except ProcessLookupError:
            pass
        released = lock_released(out)
        for pid in processes_of(out):  # MPI ranks run in sessions of their own: no group signal reaches them
            os.kill(pid, signal.SIGKILL)
    assert released, f"processes of {out} outlived their driver by {LOCK_WAIT_S} s"
    return process.returncode != 0


def lock_released(out: Path) -> bool:
    """Wait up to LOCK_WAIT_S for the run folder's lock to be free, as a user resuming it would: the MPI ranks of
    a killed driver end within a second (ringlmp.lifecycle.mpi_worker's watch of its parent)."""
    deadline = time.time() + LOCK_WAIT_S
    while True:
        try:
            with open(out / ".lock", "a") as handle:
                fcntl.flock(handle, fcntl.LOCK_EX | fcntl.LOCK_NB)
            return True
        except FileNotFoundError:
            return True
        except BlockingIOError:
            if time.time() > deadline:
                return False
            time.sleep(0.05)


def processes_of(out: Path) -> list[int]:
    """Pids of the processes whose command line names the run folder."""
    pids = []
    for entry in Path("/proc").iterdir():
        try:
            if entry.name.isdigit() and str(out).encode() in (entry / "cmdline").read_bytes():
                pids.append(int(entry.name))
        except OSError:
            pass
    return pids


@pytest.mark.parametrize("ranks, cycles", [(1, 8), (2, 5)])
def test_random_faults_leave_every_frame_once_and_the_uninterrupted_physics(tmp_path, capsys, ranks, cycles):
    cycles = int(os.environ.get("RINGLMP_FAULT_CYCLES", cycles))
    config = patch(ranks)
    with Simulation(patch(1), tmp_path / "reference", progress=False) as sim:
        sim.run()
    reference = frames_of(tmp_path / "reference" / "trajectory.h5")
    config_path = tmp_path / "config.toml"
    config_path.write_text(config.to_toml())
    out = tmp_path / "faulted"
    rng = random.Random(ranks)
    landed, missed = Counter(), Counter()
    for attempt in range(3 * cycles):
        if sum(landed.values()) >= cycles:
            break
        started = (out / "config.toml").is_file()  # a fault before the run made its folder: start it again
        command = [sys.executable, "-m", "ringlmp.cli", "run",
                   *(["--resume", str(out)] if started else [str(config_path), "--out", str(out)])]
        kind = KINDS[attempt] if attempt < len(KINDS) else rng.choice(KINDS)
        (landed if faulted_cycle(command, out, kind, rng) else missed)[kind] += 1
        if json.loads((out / "status.json").read_text()).get("state") == "done":
            break
    finished = subprocess.run([sys.executable, "-m", "ringlmp.cli", "run", "--resume", str(out)],
                              capture_output=True, text=True)
    assert finished.returncode == 0, finished.stderr
    steps, positions = frames_of(out / "trajectory.h5")
    np.testing.assert_array_equal(steps, reference[0])  # every frame, once, in order
    # 2 ranks and each restart reorder force sums: round-off, which stays far below 1e-6 m in this dilute layer
    np.testing.assert_allclose(positions, reference[1], rtol=0, atol=1e-6)
    with capsys.disabled():
        print(f"\nfault injection, {ranks} rank(s): {sum(landed.values()) + sum(missed.values())} cycles, "
              f"{sum(landed.values())} faults survived {dict(landed)}, {sum(missed.values())} came after the run's "
              f"end {dict(missed)}")
    assert sum(landed.values()) >= cycles - 1  # the faults landed while the run was going
