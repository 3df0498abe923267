"""Slurm executor: one job array per submission, task i running the statepoint at index i of a manifest file.

`submit` writes CAMPAIGN_DIR/slurm/manifest-K.json (task index -> run directory) and array-K.sh (rendered from
templates/slurm/array.sh.j2, which extends base.sh.j2) for the runs still to do, then `sbatch --parsable`s it
unless dry_run. Each task (ringlmp.campaign.task) decides from the run's own files whether to start, resume or skip,
so a requeued or resubmitted task is safe. Each run's job has slurm.nodes x slurm.ranks_per_node = run.ranks ranks,
started by run.launcher. With slurm.requeue (the default) Slurm warns the task slurm.walltime_warning seconds before
the walltime (SIGUSR1); the task stops its run at a checkpoint and submits its own index of the array script again
(`resubmit_task`, ringlmp.campaign.task). A new job, not `scontrol requeue`: a requeued job keeps its id, so its
first srun step has the same PMI name as the killed one ("JOBID.0"), from which mpich names its node's shared memory
(/dev/shm/mpich_shm_<hash of the name>_<node>); the killed step's segment is still there and the new ranks fail
in MPI_Init (found on this project's single-node Slurm).
Status comes from `squeue` (queued/running tasks) and, where accounting is enabled, `sacct`; otherwise from each
run's status.json.
"""

from __future__ import annotations

import dataclasses
import fcntl
import os
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import jinja2

from ringlmp.campaign import run_states
from ringlmp.campaign.spec import (DEFAULT_WALLTIME, PLAIN_TOKEN, Campaign, CampaignError, job_layout,
                                   walltime_seconds, walltime_warning)
from ringlmp.engine.launcher import launch_words

ARRAY_TEMPLATE = "array.sh.j2"
SLURM_DIR = "slurm"
JOBS_NAME = "jobs.json"
ACTIVE_SQUEUE_STATES = {"PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "REQUEUED", "RESIZING", "SUSPENDED"}


def template_directory() -> Path:
    """templates/slurm installed inside the package, or beside it in a source checkout (as ringlmp.engine.deck does)."""
    package = Path(__file__).resolve().parent.parent
    for candidate in (package / "templates" / "slurm", package.parent / "templates" / "slurm"):
        if (candidate / ARRAY_TEMPLATE).is_file():
            return candidate
    raise FileNotFoundError(f"{ARRAY_TEMPLATE} not found in {package / 'templates/slurm'} or "
                            f"{package.parent / 'templates/slurm'}")


def _environment() -> jinja2.Environment:
    env = jinja2.Environment(loader=jinja2.FileSystemLoader(str(template_directory())),
                             undefined=jinja2.StrictUndefined, trim_blocks=True, lstrip_blocks=True,
                             keep_trailing_newline=True, autoescape=False)
    env.filters["shquote"] = lambda value: shlex.quote(str(value))
    return env


def render_array_script(campaign: Campaign, manifest: Path, n_tasks: int, python: str = sys.executable) -> str:
    """The job-array batch script for `n_tasks` runs listed in `manifest`."""
    settings = campaign.slurm
    log_dir = campaign.directory / SLURM_DIR
    if not PLAIN_TOKEN.match(str(log_dir)):
        raise CampaignError(f"campaign directory {campaign.directory}: Slurm #SBATCH lines need a path of plain "
                            "characters (no spaces)")
    ranks, launcher = campaign.max_ranks, campaign.launcher
    walltime = settings.get("walltime", DEFAULT_WALLTIME)
    nodes, ranks_per_node = job_layout(settings, ranks, launcher)
    return _environment().get_template(ARRAY_TEMPLATE).render(
        job_name=settings.get("job_name", f"ringlmp-{campaign.name}"[:64].replace(" ", "_")),
        ranks=ranks, forked=launcher == "mpiexec" or ranks == 1, nodes=nodes, ranks_per_node=ranks_per_node,
        launcher=launcher, launch_words=launch_words(launcher, ranks),
        requeue=settings.get("requeue", True) and walltime_seconds(walltime) > 0,
        walltime_warning=walltime_warning(settings), walltime=walltime,
        partition=settings.get("partition"), account=settings.get("account"), qos=settings.get("qos"),
        mem=settings.get("mem"), extra_directives=settings.get("extra_directives", []),
        setup=settings.get("setup", []), max_parallel=settings.get("max_parallel"), n_tasks=n_tasks,
        log_dir=str(log_dir), manifest=str(manifest), python=python, campaign_name=campaign.name)


def _jobs(campaign: Campaign) -> list[dict]:
    data = run_states.read_json(campaign.directory / SLURM_DIR / JOBS_NAME)
    return data.get("jobs", [])


def _sbatch(script: Path, *options: str) -> str:
    """`sbatch --parsable [options] script` from the script's folder; the job id (CampaignError if refused)."""
    if shutil.which("sbatch") is None:
        raise CampaignError("sbatch not found: is Slurm installed? (use --dry-run to only write the script)")
    result = subprocess.run(["sbatch", "--parsable", *options, str(script)], capture_output=True, text=True,
                            timeout=60, cwd=script.parent)
    if result.returncode != 0:
        raise CampaignError(f"sbatch failed (exit code {result.returncode}): {result.stderr.strip()}")
    return result.stdout.strip().split(";")[0]


def _record_job(slurm_dir: Path, job: dict) -> None:
    """Add a submitted job to jobs.json, under a lock: the tasks of an array resubmit themselves at once."""
    with open(slurm_dir / f".{JOBS_NAME}.lock", "w") as lock:
        fcntl.flock(lock, fcntl.LOCK_EX)
        jobs = run_states.read_json(slurm_dir / JOBS_NAME).get("jobs", [])
        run_states.write_json_atomic(slurm_dir / JOBS_NAME, {"jobs": jobs + [job]})


def resubmit_task(manifest: Path, index: int) -> str:
    """Submit task `index` of the array script written with `manifest` again, alone, as a new job (squeue then
    shows it as NEWID_index, which jobs.json maps to the manifest's run); returns the new job id."""
    script = manifest.with_name(manifest.name.replace("manifest-", "array-")).with_suffix(".sh")
    job_id = _sbatch(script, f"--array={index}")
    _record_job(manifest.parent, {"job_id": job_id, "manifest": str(manifest), "script": str(script), "n_tasks": 1,
                                  "submitted": time.time(), "resubmits": os.environ.get("SLURM_JOB_ID")})
    return job_id


def squeue_tasks(campaign: Campaign) -> dict[str, str] | None:
    """{run id: squeue state} of this campaign's array tasks still known to Slurm; None if squeue is unavailable."""
    jobs = [job for job in _jobs(campaign) if job.get("job_id")]
    if not jobs:
        return {}
    if shutil.which("squeue") is None:
        return None
    ids = ",".join(job["job_id"] for job in jobs)
    result = subprocess.run(["squeue", "-h", "-r", "-j", ids, "-o", "%i %T"], capture_output=True, text=True,
                            timeout=30)
    if result.returncode != 0:
        if "Invalid job id" in result.stderr:
            return {}  # every job has left the queue
        return None
    manifests = {job["job_id"]: run_states.read_json(Path(job["manifest"])).get("runs", []) for job in jobs}
    tasks = {}
    for line in result.stdout.split("\n"):
        fields = line.split()
        if len(fields) != 2 or "_" not in fields[0]:
            continue
        job_id, _, index = fields[0].partition("_")
        runs = manifests.get(job_id, [])
        if index.isdigit() and int(index) < len(runs) and fields[1] in ACTIVE_SQUEUE_STATES:
            tasks[runs[int(index)]["id"]] = fields[1]
    return tasks


def sacct_states(campaign: Campaign) -> dict[str, str]:
    """{run id: final Slurm state} from sacct where accounting is enabled; {} otherwise (the usual single node)."""
    jobs = _jobs(campaign)
    if not jobs or shutil.which("sacct") is None:
        return {}
    result = subprocess.run(["sacct", "-n", "-P", "-X", "-o", "JobID,State", "-j",
                             ",".join(job["job_id"] for job in jobs)], capture_output=True, text=True, timeout=30)
    if result.returncode != 0:
        return {}  # "Slurm accounting storage is disabled"
    manifests = {job["job_id"]: run_states.read_json(Path(job["manifest"])).get("runs", []) for job in jobs}
    found = {}
    for line in result.stdout.splitlines():
        task, _, state = line.partition("|")
        job_id, _, index = task.partition("_")
        runs = manifests.get(job_id, [])
        if index.isdigit() and int(index) < len(runs):
            found[runs[int(index)]["id"]] = state.split()[0] if state else ""
    return found


def submit(campaign: Campaign, dry_run: bool = False, retry_failed: bool = False, python: str = sys.executable,
           log=print) -> dict:
    """Write the manifest and array script for the runs still to do and sbatch it (unless dry_run).

    Returns {"script", "manifest", "n_tasks", "job_id"} (job_id None for a dry run or when nothing is to do)."""
    run_states.prepare(campaign)
    queued = squeue_tasks(campaign) or {}
    wanted = {"pending", "killed"} | ({"failed"} if retry_failed else set())
    todo = [run for run in run_states.states(campaign) if run.state in wanted and run.statepoint.id not in queued]
    slurm_dir = campaign.directory / SLURM_DIR
    slurm_dir.mkdir(parents=True, exist_ok=True)
    if not todo:
        log(f"ringlmp sweep: nothing to submit ({len(queued)} tasks still queued or running)")
        return {"script": None, "manifest": None, "n_tasks": 0, "job_id": None}
    number = len(list(slurm_dir.glob("manifest-*.json")))
    manifest = slurm_dir / f"manifest-{number}.json"
    script = slurm_dir / f"array-{number}.sh"
    run_states.write_json_atomic(manifest, {"campaign": campaign.name, "retry_failed": retry_failed,
                                       "runs": [{"index": i, "id": run.statepoint.id, "directory": str(run.directory)}
                                                for i, run in enumerate(todo)]})
    script.write_text(render_array_script(campaign, manifest, len(todo), python))
    script.chmod(0o755)
    if dry_run:
        log(f"ringlmp sweep: dry run, wrote {script} ({len(todo)} tasks) and {manifest}; submit with: sbatch {script}")
        return {"script": script, "manifest": manifest, "n_tasks": len(todo), "job_id": None}
    job_id = _sbatch(script)
    _record_job(slurm_dir, {"job_id": job_id, "manifest": str(manifest), "script": str(script),
                            "n_tasks": len(todo), "submitted": time.time()})
    log(f"ringlmp sweep: submitted job array {job_id} ({len(todo)} tasks): {script}")
    return {"script": script, "manifest": manifest, "n_tasks": len(todo), "job_id": job_id}


def scheduler_states(campaign: Campaign, log=print) -> list[run_states.RunState]:
    """Run states from the files, refined by squeue: a pending or killed run whose task waits is "queued", one whose
    task runs is "running"; a killed run that sacct (if available) saw end gets Slurm's reason as its error."""
    runs = run_states.states(campaign)
    tasks = squeue_tasks(campaign)
    if tasks is None:
        log("ringlmp sweep: squeue unavailable; states from the runs' status files only")
        tasks = {}
    final = sacct_states(campaign)
    refined = []
    for run in runs:
        task_state = tasks.get(run.statepoint.id)
        if task_state and run.state in ("pending", "killed"):
            run = dataclasses.replace(run, state="queued" if task_state == "PENDING" else "running")
        elif run.state == "killed" and final.get(run.statepoint.id) not in (None, "", "COMPLETED", "RUNNING"):
            run = dataclasses.replace(run, error=f"Slurm: {final[run.statepoint.id]}")
        refined.append(run)
    return refined
