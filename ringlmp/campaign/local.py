"""Local executor: runs a campaign's runs as `ringlmp run` subprocesses, several at once within a core budget.

Each run uses `run.ranks` cores (its MPI ranks, launched by the run itself through mpiexec). Runs are started in
campaign order whenever their ranks fit into the cores left free by the running ones (later, smaller runs may fill a
gap), so the sum of ranks of concurrently running runs never exceeds the budget. A run's failure is recorded in its
launch.json and never stops the others. Killing the executor leaves its runs "killed"; the next `sweep run` resumes
them from their checkpoints and skips the finished ones. Several executors may share a campaign (one per core, or
one per campaign on a shared budget): each looks at a run again just before it launches it and skips it if another
took it meanwhile (the run folder's lock refuses a second writer in any case).
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import time
from ringlmp.campaign import run_states
from ringlmp.campaign.spec import Campaign, CampaignError

TO_DO_STATES = {"pending", "killed"}
POLL_SECONDS = 0.1  # s between checks of the running processes (a waitpid each: a finished run frees its cores at once)


def core_budget(max_cores: int | None) -> int:
    cores = os.cpu_count() or 1
    if max_cores is None:
        return cores
    if max_cores < 1:
        raise CampaignError(f"--max-cores = {max_cores}: must be at least 1")
    return max_cores


def runs_to_do(campaign: Campaign, retry_failed: bool = False) -> list[run_states.RunState]:
    """Pending and killed runs (and failed ones if asked), in campaign order; done and running ones are skipped."""
    wanted = TO_DO_STATES | ({"failed"} if retry_failed else set())
    return [run for run in run_states.states(campaign) if run.state in wanted]


def run_local(campaign: Campaign, max_cores: int | None = None, retry_failed: bool = False,
              python: str = sys.executable, log=print) -> list[run_states.RunState]:
    """Run every pending or killed run of the campaign; return the final states of all runs."""
    budget = core_budget(max_cores)
    too_big = [sp for sp in campaign.statepoints if sp.config.run.ranks > budget]
    if too_big:
        raise CampaignError(f"run.ranks = {too_big[0].config.run.ranks} exceeds the core budget of {budget} "
                            "(--max-cores or os.cpu_count()); lower [base.run] ranks")
    run_states.prepare(campaign)
    wanted = TO_DO_STATES | ({"failed"} if retry_failed else set())
    queue = runs_to_do(campaign, retry_failed)
    skipped = len(campaign.statepoints) - len(queue)
    log(f"ringlmp sweep: {len(queue)} runs to do ({skipped} done, running or failed skipped), "
        f"{budget} cores")
    running: dict[subprocess.Popen, run_states.RunState] = {}
    used = 0

    def stop_children(signum, _frame):
        for process in running:
            process.send_signal(signal.SIGTERM)
        raise KeyboardInterrupt

    previous = signal.signal(signal.SIGTERM, stop_children)
    try:
        while queue or running:
            for run in list(queue):
                ranks = run.statepoint.config.run.ranks
                if used + ranks <= budget:
                    queue.remove(run)
                    run = run_states.run_state(campaign, run.statepoint)  # another executor may have taken it since
                    if run.state not in wanted:
                        log(f"ringlmp sweep: {run.statepoint.id} is {run.state} now, skipped")
                        continue
                    verb = {"killed": "resuming", "failed": "retrying"}.get(run.state, "starting")
                    log(f"ringlmp sweep: {verb} {run.statepoint.id} ({run.statepoint.values}, {ranks} ranks)")
                    running[run_states.launch(run, python, "local", executor_pid=os.getpid())] = run
                    used += ranks
            time.sleep(POLL_SECONDS)
            for process, run in list(running.items()):
                code = process.poll()
                if code is None:
                    continue
                run_states.record_exit(run.directory, code)
                del running[process]
                used -= run.statepoint.config.run.ranks
                final = run_states.run_state(campaign, run.statepoint)
                message = f": {final.error}" if final.state == "failed" else ""
                log(f"ringlmp sweep: {run.statepoint.id} {final.state}{message}")
    except KeyboardInterrupt:
        for process in running:
            process.send_signal(signal.SIGTERM)
        for process, run in running.items():
            try:
                process.wait(timeout=10)
            except subprocess.TimeoutExpired:
                process.kill()
                process.wait()
            run_states.record_exit(run.directory, process.returncode)
        raise
    finally:
        signal.signal(signal.SIGTERM, previous)
    return run_states.states(campaign)
