"""Slurm executor: one job array per submission, task i running the statepoint at index i of a manifest file.

`submit` writes CAMPAIGN_DIR/slurm/manifest-K.json (task index -> run directory) and array-K.sh (rendered from
templates/slurm/array.sh.j2, which extends base.sh.j2) for the runs still to do, then `sbatch --parsable`s it
unless dry_run. Each task (ringlmp.campaign.task) decides from the run's own files whether to start, resume or skip,
so a requeued or resubmitted task is safe. Status comes from `squeue` (queued/running tasks) and, where accounting
is enabled, `sacct`; otherwise from each run's status.json.
"""

from __future__ import annotations

import dataclasses
import shlex
import shutil
import subprocess
import sys
import time
from pathlib import Path

import jinja2

from ringlmp.campaign import store
from ringlmp.campaign.spec import PLAIN_TOKEN, Campaign, CampaignError

ARRAY_TEMPLATE = "array.sh.j2"
SLURM_DIR = "slurm"
JOBS_NAME = "jobs.json"
ACTIVE_SQUEUE_STATES = {"PENDING", "RUNNING", "CONFIGURING", "COMPLETING", "REQUEUED", "RESIZING", "SUSPENDED"}


def template_directory() -> Path:
    """templates/slurm installed inside the package, or beside it in a source checkout (as ringlmp.deck does)."""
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
    return _environment().get_template(ARRAY_TEMPLATE).render(
        job_name=settings.get("job_name", f"ringlmp-{campaign.name}"[:64].replace(" ", "_")),
        cpus_per_task=campaign.max_ranks, walltime=settings.get("walltime", "01:00:00"),
        partition=settings.get("partition"), account=settings.get("account"), qos=settings.get("qos"),
        mem=settings.get("mem"), extra_directives=settings.get("extra_directives", []),
        setup=settings.get("setup", []), max_parallel=settings.get("max_parallel"), n_tasks=n_tasks,
        log_dir=str(log_dir), manifest=str(manifest), python=python, campaign_name=campaign.name)


def _jobs(campaign: Campaign) -> list[dict]:
    data = store.read_json(campaign.directory / SLURM_DIR / JOBS_NAME)
    return data.get("jobs", [])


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
    manifests = {job["job_id"]: store.read_json(Path(job["manifest"])).get("runs", []) for job in jobs}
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
    manifests = {job["job_id"]: store.read_json(Path(job["manifest"])).get("runs", []) for job in jobs}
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
    store.prepare(campaign)
    queued = squeue_tasks(campaign) or {}
    wanted = {"pending", "killed"} | ({"failed"} if retry_failed else set())
    todo = [run for run in store.states(campaign) if run.state in wanted and run.statepoint.id not in queued]
    slurm_dir = campaign.directory / SLURM_DIR
    slurm_dir.mkdir(parents=True, exist_ok=True)
    if not todo:
        log(f"ringlmp sweep: nothing to submit ({len(queued)} tasks still queued or running)")
        return {"script": None, "manifest": None, "n_tasks": 0, "job_id": None}
    number = len(list(slurm_dir.glob("manifest-*.json")))
    manifest = slurm_dir / f"manifest-{number}.json"
    script = slurm_dir / f"array-{number}.sh"
    store.write_json_atomic(manifest, {"campaign": campaign.name, "retry_failed": retry_failed,
                                       "runs": [{"index": i, "id": run.statepoint.id, "directory": str(run.directory)}
                                                for i, run in enumerate(todo)]})
    script.write_text(render_array_script(campaign, manifest, len(todo), python))
    script.chmod(0o755)
    if dry_run:
        log(f"ringlmp sweep: dry run, wrote {script} ({len(todo)} tasks) and {manifest}; submit with: sbatch {script}")
        return {"script": script, "manifest": manifest, "n_tasks": len(todo), "job_id": None}
    if shutil.which("sbatch") is None:
        raise CampaignError("sbatch not found: is Slurm installed? (use --dry-run to only write the script)")
    result = subprocess.run(["sbatch", "--parsable", str(script)], capture_output=True, text=True, timeout=60,
                            cwd=slurm_dir)
    if result.returncode != 0:
        raise CampaignError(f"sbatch failed (exit code {result.returncode}): {result.stderr.strip()}")
    job_id = result.stdout.strip().split(";")[0]
    jobs = _jobs(campaign) + [{"job_id": job_id, "manifest": str(manifest), "script": str(script),
                               "n_tasks": len(todo), "submitted": time.time()}]
    store.write_json_atomic(slurm_dir / JOBS_NAME, {"jobs": jobs})
    log(f"ringlmp sweep: submitted job array {job_id} ({len(todo)} tasks): {script}")
    return {"script": script, "manifest": manifest, "n_tasks": len(todo), "job_id": job_id}


def scheduler_states(campaign: Campaign, log=print) -> list[store.RunState]:
    """Run states from the files, refined by squeue: a pending or killed run whose task waits is "queued", one whose
    task runs is "running"; a killed run that sacct (if available) saw end gets Slurm's reason as its error."""
    runs = store.states(campaign)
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
