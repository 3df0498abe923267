"""Campaign test helpers: tiny campaign files, and a real single-node Slurm (docs/campaign.md, "Executors") for the
session."""

from __future__ import annotations

import os
import random
import shutil
import socket
import subprocess
import tempfile
import time
from pathlib import Path

import pytest

TINY_BASE = """
[base.patch]
size_m = [30.0, 30.0]
tau_dyn = 0.5
[base.gravity]
enabled = false
[base.cohesion]
model = "bridge"
[base.run]
orbits = {orbits}
output_interval = "0.0005 orbits"
checkpoint_interval = "0.001 orbits"
"""


@pytest.fixture
def tiny_campaign(tmp_path):
    """Factory: tiny_campaign(sweep_toml, orbits=0.002, extra="", name="tiny") -> path of a campaign file whose
    runs (143 particles, no gravity) take about a second each."""
    def make(sweep: str, orbits: float = 0.002, extra: str = "", name: str = "tiny") -> Path:
        path = tmp_path / f"{name}.toml"
        path.write_text(f"[campaign]\nname = \"{name}\"\n" + TINY_BASE.format(orbits=orbits) + extra + "\n" + sweep)
        return path
    return make


SLURM_BINARIES = ("munged", "slurmctld", "slurmd", "sbatch", "squeue", "sinfo")


def _free_port() -> int:
    with socket.socket() as sock:
        sock.bind(("127.0.0.1", 0))
        return sock.getsockname()[1]


def _wait(predicate, timeout: float, what: str, logs=()):
    deadline = time.monotonic() + timeout
    while time.monotonic() < deadline:
        if predicate():
            return
        time.sleep(0.2)
    text = "\n".join(f"--- {log}:\n{Path(log).read_text()[-2000:]}" for log in logs if Path(log).is_file())
    raise RuntimeError(f"single-node Slurm: timed out after {timeout:g} s waiting for {what}\n{text}")


class SingleNodeSlurm:
    """munged + slurmctld + slurmd on this host, configured in a private directory with their own ports and munge
    socket, so they do not clash with a system Slurm or another test session. Clients find it via SLURM_CONF."""

    def __init__(self):
        self.root = Path(tempfile.mkdtemp(prefix="ringlmp-slurm-"))
        self.root.chmod(0o755)  # munged runs as user munge and must reach its directory
        self.host = socket.gethostname().split(".")[0]
        self.processes: list[subprocess.Popen] = []
        self.conf = self.root / "slurm.conf"
        self.env = dict(os.environ, SLURM_CONF=str(self.conf))

    def start(self) -> "SingleNodeSlurm":
        import pwd
        munge_dir = self.root / "munge"
        munge_dir.mkdir(mode=0o700)
        key = munge_dir / "munge.key"
        key.write_bytes(os.urandom(1024))
        key.chmod(0o400)
        munge = pwd.getpwnam("munge")
        for path in (munge_dir, key):
            os.chown(path, munge.pw_uid, munge.pw_gid)
        self.socket = munge_dir / "munge.socket"
        self.processes.append(subprocess.Popen(
            ["munged", "--foreground", "--force", f"--key-file={key}", f"--socket={self.socket}",
             f"--pid-file={munge_dir / 'munged.pid'}", f"--log-file={munge_dir / 'munged.log'}",
             f"--seed-file={munge_dir / 'munged.seed'}"], user="munge", group="munge",
            stdout=subprocess.DEVNULL, stderr=open(self.root / "munged.stderr", "wb")))
        _wait(self.socket.exists, 15, "munged's socket", [self.root / "munged.stderr", munge_dir / "munged.log"])
        for name in ("state", "spool"):
            (self.root / name).mkdir()
        cpus = os.cpu_count() or 1
        # job ids of their own: mpich names a node's shared memory after the srun step ("JOBID.STEP"), and a
        # killed step's segment outlives it in /dev/shm, where a later session's job 1 would find it and fail
        self.conf.write_text(f"""ClusterName=ringlmptest
FirstJobId={random.randint(10_000, 60_000_000)}
SlurmctldHost={self.host}
SlurmUser=root
SlurmdUser=root
SlurmctldPort={_free_port()}
SlurmdPort={_free_port()}
AuthType=auth/munge
CredType=cred/munge
AuthInfo=socket={self.socket}
StateSaveLocation={self.root / 'state'}
SlurmdSpoolDir={self.root / 'spool'}
SlurmctldPidFile={self.root / 'slurmctld.pid'}
SlurmdPidFile={self.root / 'slurmd.pid'}
SlurmctldLogFile={self.root / 'slurmctld.log'}
SlurmdLogFile={self.root / 'slurmd.log'}
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
AccountingStorageType=accounting_storage/none
JobAcctGatherType=jobacct_gather/none
JobCompType=jobcomp/none
MpiDefault=none
ReturnToService=2
SlurmctldTimeout=30
SlurmdTimeout=30
MinJobAge=300
NodeName={self.host} CPUs={cpus} State=UNKNOWN
PartitionName=debug Nodes={self.host} Default=YES MaxTime=INFINITE State=UP
""")
        logs = [self.root / "slurmctld.log", self.root / "slurmd.log", self.root / "slurmctld.stderr",
                self.root / "slurmd.stderr"]
        self.processes.append(subprocess.Popen(["slurmctld", "-D", "-i", "-f", str(self.conf)], env=self.env,
                                               stdout=subprocess.DEVNULL,
                                               stderr=open(self.root / "slurmctld.stderr", "wb")))
        self.processes.append(subprocess.Popen(["slurmd", "-D", "-f", str(self.conf), "-N", self.host],
                                               env=self.env, stdout=subprocess.DEVNULL,
                                               stderr=open(self.root / "slurmd.stderr", "wb")))
        _wait(self._node_idle, 40, f"sinfo to show node {self.host} idle", logs)
        return self

    def _node_idle(self) -> bool:
        for process in self.processes:
            if process.poll() is not None:
                raise RuntimeError(f"single-node Slurm: {process.args[0]} exited with {process.returncode}; logs in "
                                   f"{self.root}: " + "".join(
                                       (self.root / f"{process.args[0]}.stderr").read_text()[-1500:]
                                       for _ in [0] if (self.root / f"{process.args[0]}.stderr").is_file()))
        result = subprocess.run(["sinfo", "-h", "-N", "-o", "%N %t"], env=self.env, capture_output=True, text=True,
                                timeout=10)
        return result.returncode == 0 and any(line.split()[1:] == ["idle"] for line in result.stdout.splitlines())

    def stop(self) -> None:
        for process in reversed(self.processes):
            if process.poll() is None:
                process.terminate()
        for process in reversed(self.processes):
            try:
                process.wait(timeout=15)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
        shutil.rmtree(self.root, ignore_errors=True)


@pytest.fixture(scope="session")
def slurm():
    """A running single-node Slurm; SLURM_CONF points clients (sbatch, squeue, sinfo) at it during the session."""
    missing = [name for name in SLURM_BINARIES if shutil.which(name) is None
               and not Path("/usr/sbin", name).is_file()]
    if missing:
        pytest.skip(f"Slurm not installed (missing {', '.join(missing)}): apt-get install slurm-wlm munge")
    if os.geteuid() != 0:
        pytest.skip("the single-node Slurm runs SlurmUser=root and munged as user munge: needs root")
    cluster = SingleNodeSlurm()
    previous = os.environ.get("SLURM_CONF")
    try:
        cluster.start()
        os.environ["SLURM_CONF"] = str(cluster.conf)
        yield cluster
    finally:
        if previous is None:
            os.environ.pop("SLURM_CONF", None)
        else:
            os.environ["SLURM_CONF"] = previous
        cluster.stop()
