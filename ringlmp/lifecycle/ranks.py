"""The parent side of a multi-rank run: one segment's ranks started under run.launcher (mpiexec, srun, a site's
command), each `python -m ringlmp.lifecycle.mpi_worker`, with the run plan pickled into the folder and the start
the parent decided (run_folder.ResumePoint). The parent keeps the folder's lock; the launcher inherits its
descriptor, so the folder stays locked until the ranks are gone, even if the parent is SIGKILLed."""

from __future__ import annotations

import os
import pickle
import socket
import subprocess
import sys
import time

from ringlmp.engine.launcher import launch_command
from ringlmp.lifecycle.run_folder import ResumePoint, RunFolder, RunFolderError
from ringlmp.model.plan import RunPlan

WORKER_ENV = "RINGLMP_MPI_WORKER"
PARENT_ENV = "RINGLMP_MPI_PARENT"  # pid of the process that launched the ranks and holds the folder's lock
PARENT_HOST_ENV = "RINGLMP_MPI_PARENT_HOST"  # the host it runs on (its pid means nothing on another node)


class RankLauncher:
    """Starts and waits for the ranks of one segment; `terminate()` (safe from a signal handler) passes a stop
    request on to the launcher as SIGTERM."""

    def __init__(self, folder: RunFolder, plan: RunPlan, quiet: bool):
        self.folder, self.plan, self.quiet = folder, plan, quiet
        self._process: subprocess.Popen | None = None
        self._terminate_asked = False

    def command(self, target_step: int, start: ResumePoint) -> list[str]:
        run = self.plan.config.run
        words = launch_command(run.launcher, run.ranks) + [
            sys.executable, "-m", "ringlmp.lifecycle.mpi_worker", str(self.folder.path), str(self.folder.plan_file),
            str(target_step), *start.worker_arguments()]
        return words + (["--quiet"] if self.quiet else [])

    def run(self, target_step: int, start: ResumePoint) -> str | None:
        """Run the ranks to LAMMPS step `target_step`; None if they finished, else why they failed (the ranks' own
        reason from status.json, or the launcher's exit code). An exception here (an interrupt) kills them."""
        self.folder.plan_file.write_bytes(pickle.dumps(self.plan))
        env = dict(os.environ, **{WORKER_ENV: "1", PARENT_ENV: str(os.getpid()),
                                  PARENT_HOST_ENV: socket.gethostname()})
        started = time.time()
        try:
            self._process = subprocess.Popen(self.command(target_step, start), env=env,
                                             pass_fds=(self.folder.lock.fileno(),))
            if self._terminate_asked:  # asked while the launcher was being started
                self._process.terminate()
            returncode = self._process.wait()
        except BaseException:
            if self._process is not None and self._process.poll() is None:
                self._process.kill()
                self._process.wait()
            raise
        finally:
            self._process = None
        if returncode == 0:
            return None
        try:
            status = self.folder.read_status()
        except RunFolderError:
            status = {}
        fresh = status.get("updated", 0) >= started  # a worker's own reason, not an earlier run's
        if fresh and status.get("error"):
            return status["error"]
        return (f"MPI run in {self.folder.path} failed: run.launcher = {self.plan.config.run.launcher!r} exited "
                f"with code {returncode}; see its output and {self.folder.log_file}")

    def terminate(self) -> None:
        self._terminate_asked = True
        if self._process is not None and self._process.poll() is None:
            self._process.terminate()
