"""A campaign's runs: their folders (prepared from the statepoints), the state of each run read from the files it
writes, and the launch of a run with its record (launch.json).

Layout::

    CAMPAIGN_DIR/campaign.json          the expanded campaign (ids, swept values), rewritten on each `sweep run`
    CAMPAIGN_DIR/runs/<id>/statepoint.json   id, swept values and full physics of the run
    CAMPAIGN_DIR/runs/<id>/config.toml       the run's config (physics + run control), input of `ringlmp run`
    CAMPAIGN_DIR/runs/<id>/launch.json       written by the executor: pid, host, command, start/end, return code
    CAMPAIGN_DIR/runs/<id>/status.json, trajectory.h5, ...   written by the run itself (ringlmp.lifecycle.simulation)

State of a run (the guard conditions of the campaign's one operation, "simulate"):

    pending   nothing started yet (no status.json, no failed launch)
    running   status.json says running (or a launch is recorded) and its process is alive
    killed    status.json says running but the process is gone: resumed from its checkpoint on the next `sweep run`
    failed    status.json says failed, or the process exited non-zero; the error is kept
    queued    (Slurm executor) its array task waits in squeue
    done      status.json says done and the run reached the campaign's total steps
"""

from __future__ import annotations

import json
import os
import socket
import subprocess
import time
from dataclasses import dataclass
from pathlib import Path

from ringlmp.campaign.spec import Campaign, Statepoint
from ringlmp.compatibility import migrate_legacy_directories
from ringlmp.config import run_end_step
from ringlmp.lifecycle.run_folder import RunFolder, RunFolderError, write_json_atomic
from ringlmp.lifecycle.equilibrium_stop import still_stopped

STATEPOINT_NAME = "statepoint.json"
LAUNCH_NAME = "launch.json"
STDOUT_NAME = "run.out"
STDERR_NAME = "run.err"
STATES = ("done", "running", "killed", "failed", "queued", "pending")


def read_json(path: Path) -> dict:
    try:
        return json.loads(Path(path).read_text())
    except (OSError, ValueError):
        return {}


def pid_alive(pid, host: str | None = None) -> bool:
    """Whether process `pid` runs on this host and is a ringlmp process (guards against recycled pids)."""
    if not isinstance(pid, int) or pid <= 0:
        return False
    if host is not None and host != socket.gethostname():
        return True  # cannot look at another host: trust the record (the Slurm executor asks squeue instead)
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    cmdline = Path(f"/proc/{pid}/cmdline")
    if cmdline.exists():
        try:
            text = cmdline.read_bytes().replace(b"\0", b" ")
        except OSError:
            return Path(f"/proc/{pid}").exists()  # unreadable: alive unless it exited meanwhile
        if text.strip() and b"ringlmp" not in text:  # empty while the process is between fork and exec
            return False
        try:
            stat = Path(f"/proc/{pid}/stat").read_text().rsplit(")", 1)[-1].split()
        except OSError:
            return False  # it exited while we looked
        return stat[0] != "Z"  # a zombie has exited
    return True


@dataclass(frozen=True)
class RunState:
    """What a run directory says about its run."""

    statepoint: Statepoint
    directory: Path
    state: str  # one of STATES
    orbits_done: float
    orbits_total: float
    error: str | None = None
    has_checkpoint: bool = False

    @property
    def progress(self) -> str:
        return f"{self.orbits_done:.4g}/{self.orbits_total:.4g} orbits"


def _error_text(directory: Path, status: dict, launch: dict) -> str:
    if status.get("error"):
        return status["error"]
    stderr = directory / STDERR_NAME
    lines = []
    if stderr.is_file():
        lines = [line for line in stderr.read_text(errors="replace").splitlines()
                 if line.strip() and "orbit/s]" not in line and "it/s]" not in line]
    tail = " | ".join(lines[-3:]) if lines else ""
    code = launch.get("returncode")
    return (f"exit code {code}" if code is not None else "failed") + (f": {tail}" if tail else "")


def run_state(campaign: Campaign, statepoint: Statepoint) -> RunState:
    """Classify one run of a campaign from its status.json, launch.json and whether its process lives."""
    return directory_state(campaign.run_directory(statepoint), statepoint)


INTERRUPTED_CODES = (130, 143, -2, -15)  # ringlmp's exit on an interrupt; killed by SIGINT/SIGTERM


def directory_state(directory: Path, statepoint: Statepoint) -> RunState:
    """Classify the run in `directory` (whose campaign config is statepoint.config)."""
    directory = Path(directory)
    config = statepoint.config
    total = config.run.orbits
    try:
        status = RunFolder(directory).read_status()
    except RunFolderError as err:
        return RunState(statepoint, directory, "failed", 0.0, total, str(err), False)
    launch = read_json(directory / LAUNCH_NAME)
    orbits_done = float(status.get("orbits_done") or 0.0)
    checkpoint = bool(status.get("checkpoint")) and (directory / str(status.get("checkpoint"))).is_file()

    def make(state, error=None):
        return RunState(statepoint, directory, state, orbits_done, total, error, checkpoint)

    code = launch.get("returncode")
    alive = (code is None and pid_alive(launch.get("pid"), launch.get("host"))) or pid_alive(status.get("pid"))
    state = status.get("state")
    if state == "done":
        # steps are LAMMPS steps (outer steps under rRESPA): compare with the campaign's orbits in those steps
        wanted_steps = run_end_step(total, config.run.output_interval, float(status.get("steps_per_orbit") or 0.0))
        if int(status.get("step", 0)) >= wanted_steps:
            return make("done")
        if still_stopped(status.get("stopped_at_equilibrium"), config.run):  # ended early at equilibrium
            return make("done")
        return make("running" if alive else "killed")  # the campaign asks for more orbits: extend the run
    if state == "running" and pid_alive(status.get("pid")):
        return make("running")  # a live process owns it (e.g. resumed by hand after a failed launch)
    if state == "killed" and (code is None or code in INTERRUPTED_CODES
                              or float(status.get("updated") or 0.0) > float(launch.get("started") or 0.0)):
        # the run itself wrote it on SIGTERM/Ctrl-C, in this launch or in a later one by hand: resumable
        return make("running" if alive else "killed")
    if state == "failed" or (isinstance(code, int) and code > 0):
        return make("failed", _error_text(directory, status, launch))
    if alive:
        return make("running")
    if state in ("running", "killed", "paused") or launch:
        return make("killed")  # its process is gone (signal, node loss, campaign killed): resume it
    return make("pending")


def states(campaign: Campaign) -> list[RunState]:
    return [run_state(campaign, sp) for sp in campaign.statepoints]


def _recorded_physics(directory: Path) -> dict | None:
    """The physics the run directory's statepoint.json records (None without one)."""
    return read_json(directory / STATEPOINT_NAME).get("physics")


def _in_use(directory: Path) -> bool:
    """Whether the process the run directory's status.json names is alive (a run in progress)."""
    return pid_alive(read_json(RunFolder(directory).status_file).get("pid"))


def prepare(campaign: Campaign, log=print) -> None:
    """Create the campaign and run directories, each with statepoint.json and config.toml (the run's input).

    A run that already started keeps its physics (the directory name is its hash); its config.toml is rewritten
    only to carry the campaign's current run control (e.g. more orbits)."""
    campaign.runs_directory.mkdir(parents=True, exist_ok=True)
    migrate_legacy_directories(campaign, _recorded_physics, _in_use, log)
    write_json_atomic(campaign.directory / "campaign.json", {
        "name": campaign.name, "source": str(campaign.source) if campaign.source else None,
        "sweep_keys": list(campaign.sweep_keys),
        "runs": [{"index": sp.index, "id": sp.id, "values": sp.values} for sp in campaign.statepoints]})
    for sp in campaign.statepoints:
        directory = campaign.run_directory(sp)
        directory.mkdir(exist_ok=True)
        write_json_atomic(directory / STATEPOINT_NAME, sp.to_json())
        config_path = RunFolder(directory).config_file
        text = sp.config.to_toml()
        if not config_path.is_file() or config_path.read_text() != text:
            tmp = config_path.with_name(config_path.name + ".tmp")
            tmp.write_text(text)
            os.replace(tmp, config_path)


def record_launch(directory: Path, pid: int, command: list[str], executor: str, **extra) -> None:
    write_json_atomic(directory / LAUNCH_NAME, {"pid": pid, "host": socket.gethostname(), "command": command,
                                                "executor": executor, "started": time.time(),
                                                "returncode": None, **extra})


def record_exit(directory: Path, returncode: int) -> None:
    launch = read_json(directory / LAUNCH_NAME)
    launch.update(returncode=returncode, finished=time.time())
    write_json_atomic(directory / LAUNCH_NAME, launch)


def clear_launch(directory: Path) -> None:
    (directory / LAUNCH_NAME).unlink(missing_ok=True)


def run_command(python: str, directory: Path, run: RunState | None) -> list[str]:
    """`ringlmp run` for a fresh run, `ringlmp run --resume` (to the campaign's orbits and early stop) for a killed
    one and a retried failed one: a resume goes on from the last checkpoint, or, with none, starts at step 0 with
    the old trajectory kept aside, so a retry never deletes what the failed run wrote."""
    if run is not None and run.state in ("killed", "failed") and RunFolder(directory).status_file.is_file():
        control = run.statepoint.config.run
        return [python, "-m", "ringlmp.cli", "run", "--resume", str(directory), "--orbits", repr(control.orbits),
                "--stop-after-equilibrium", "false" if control.stop_after_equilibrium is False
                else repr(control.stop_after_equilibrium)]
    # a fresh start of a campaign's run: the campaign owns the folder, so leftovers of a failed start are replaced
    return [python, "-m", "ringlmp.cli", "run", str(RunFolder(directory).config_file), "--out", str(directory), "--force"]


def launch(run: RunState, python: str, executor: str, **extra) -> subprocess.Popen:
    """Start `ringlmp run` (fresh or --resume) for the run as a subprocess logging to run.out/run.err."""
    directory = run.directory
    if run.state == "failed":  # a retried failure: its launch record goes, its files stay (run_command)
        clear_launch(directory)
    command = run_command(python, directory, run)
    env = dict(os.environ, OMP_NUM_THREADS="1")
    with open(directory / STDOUT_NAME, "ab") as out, open(directory / STDERR_NAME, "ab") as err:
        process = subprocess.Popen(command, stdout=out, stderr=err, stdin=subprocess.DEVNULL, env=env,
                                   cwd=directory)
    record_launch(directory, process.pid, command, executor, ranks=run.statepoint.config.run.ranks, **extra)
    return process


def summary_lines(runs: list[RunState], notes: dict[str, str] | None = None) -> list[str]:
    """A status table: id, state, progress, swept values (and a note per run id, e.g. the time left); then counts
    and the errors of failed runs."""
    lines = []
    for run in runs:
        values = ", ".join(f"{key}={value}" for key, value in run.statepoint.values.items())
        note = (notes or {}).get(run.statepoint.id)
        line = f"{run.statepoint.id}  {run.state:8s} {run.progress:>22s}  {values}"
        lines.append(line + (f"  ({note})" if note else ""))
    counts = {state: sum(run.state == state for run in runs) for state in STATES}
    lines.append(", ".join(f"{count} {state}" for state, count in counts.items() if count) + f" of {len(runs)} runs")
    failed = [run for run in runs if run.state == "failed"]
    if failed:
        lines.append("failures:")
        lines.extend(f"  {run.statepoint.id} ({run.directory}): {run.error}" for run in failed)
    return lines
