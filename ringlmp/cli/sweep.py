"""`ringlmp sweep [run|status|report|park] CAMPAIGN.toml | --preset NAME`; `sweep report A.toml B.toml --out DIR`
reports several campaigns together (status imports neither MDAnalysis nor matplotlib); `sweep park` stops the
campaign's runs at their checkpoints and writes their resume states where git keeps them, `sweep run` takes them
back first (ringlmp.campaign.parking)."""

from __future__ import annotations

import argparse
from pathlib import Path

from ringlmp.cli import subcommand

ACTIONS = ("run", "status", "report", "park")


def _campaign(args):
    from ringlmp.campaign import presets
    from ringlmp.campaign.spec import CampaignError, load_campaign
    if args.preset and args.campaign:
        raise CampaignError("give either CAMPAIGN.toml or --preset, not both")
    if args.preset:
        path = presets.preset_path(args.preset)
        return load_campaign(path, directory=Path(args.dir or args.preset).resolve())
    if not args.campaign:
        raise CampaignError("ringlmp sweep needs CAMPAIGN.toml or --preset NAME "
                            f"(presets: {', '.join(presets.preset_names())})")
    return load_campaign(args.campaign, directory=None if args.dir is None else Path(args.dir).resolve())


def _status(campaign, executor, parked: Path | None) -> int:
    from ringlmp.campaign import parking, run_states
    from ringlmp.campaign.slurm import scheduler_states
    runs = scheduler_states(campaign) if executor == "slurm" or \
        (campaign.directory / "slurm" / "jobs.json").is_file() else run_states.states(campaign)
    print(f"campaign {campaign.name}: {campaign.directory}")
    notes = {}
    for found in (_time_left(campaign, runs), parking.parked_notes(campaign, runs, parked),
                  parking.unparked_notes(campaign, runs, parked)):
        for run_id, note in found.items():
            notes[run_id] = f"{notes[run_id]}; {note}" if run_id in notes else note
    print("\n".join(run_states.summary_lines(runs, notes)))
    return 1 if any(run.state == "failed" for run in runs) else 0


def _time_left(campaign, runs) -> dict[str, str]:
    """Per unfinished run: the wall time it still needs on free cores, from its own log once it has started, else
    the cost model's expectation for this machine (if its cost is measured and cached)."""
    from ringlmp.campaign.cost import hours_left
    from ringlmp.campaign.presets import cached_cost_per_particle_step, expected_wall_hours
    from ringlmp.model.plan import make_plan
    from ringlmp.lifecycle.progress import duration_text
    measured = cached_cost_per_particle_step()
    notes = {}
    for run in runs:
        if run.state in ("pending", "queued"):
            if measured is not None:
                hours = expected_wall_hours(run.statepoint.config, measured)
                notes[run.statepoint.id] = (f"~{duration_text(hours)} expected on {run.statepoint.config.run.ranks} "
                                            "free cores of this machine (cost model)")
            continue
        if run.state in ("running", "killed", "paused"):
            hours = hours_left(run, make_plan(run.statepoint.config))
            if hours is not None:
                # the recent speed is the fastest recent chunk's (free cores): a layer still forming structure
                # slows, so this is the least it needs; an early stop at equilibrium can end it sooner
                early = ", less if it stops at equilibrium" \
                    if run.statepoint.config.run.stop_after_equilibrium is not False else ""
                notes[run.statepoint.id] = f"~{duration_text(hours)} left at its recent speed on free cores{early}"
    return notes


def _cmd_sweep(args) -> int:
    from ringlmp.campaign import presets, run_states
    from ringlmp.campaign.spec import CampaignError
    words = list(args.words)
    action = words.pop(0) if words and words[0] in ACTIONS else "run"
    if len(words) > 1 and action != "report":
        raise CampaignError(f"unexpected arguments {' '.join(words[1:])!r}: "
                            f"ringlmp sweep {action} takes one CAMPAIGN.toml (report takes several)")
    if args.out is not None and action != "report":
        raise CampaignError("--out is an option of `ringlmp sweep report`")
    if args.parked is not None and action == "report":
        raise CampaignError("--parked is an option of `ringlmp sweep run`, `status` and `park`")
    if action == "report":
        return _report(args, words)
    args.campaign = words[0] if words else None
    campaign = _campaign(args)
    if args.nodes is not None:
        if args.executor != "slurm":
            raise CampaignError("--nodes is an option of --executor slurm (slurm.nodes: the nodes of each run's job)")
        from ringlmp.campaign.spec import with_slurm
        campaign = with_slurm(campaign, nodes=args.nodes)
    parked = None if args.parked is None else Path(args.parked).resolve()
    if action == "status":
        return _status(campaign, args.executor, parked)
    from ringlmp.campaign import parking
    if action == "park":
        parking.park(campaign, parked)
        return 0
    run_states.prepare(campaign)
    parking.unpark(campaign, parked)
    print(presets.describe_estimate(campaign, presets.estimate_cost(campaign)))
    if args.executor == "slurm":
        from ringlmp.campaign.slurm import submit
        submit(campaign, dry_run=args.dry_run, retry_failed=args.retry_failed)
        return 0
    if args.dry_run:
        run_states.prepare(campaign)
        print("\n".join(run_states.summary_lines(run_states.states(campaign))))
        print(f"ringlmp sweep: dry run, prepared {campaign.runs_directory}; nothing started")
        return 0
    from ringlmp.campaign.local import run_local
    runs = run_local(campaign, max_cores=args.max_cores, retry_failed=args.retry_failed)
    print("\n".join(run_states.summary_lines(runs)))
    return 1 if any(run.state == "failed" for run in runs) else 0


def _report(args, words) -> int:
    """`sweep report A.toml [B.toml ...] [--out DIR]`: one report of the runs of every campaign given."""
    from ringlmp.campaign.report import report
    from ringlmp.campaign.report_evolution import DEFAULT_TIMES_ORBITS
    from ringlmp.campaign.spec import CampaignError
    if len(words) > 1 and (args.preset or args.dir):
        raise CampaignError("a report of several campaign files takes neither --preset nor --dir")
    if len(words) > 1 and args.out is None:
        raise CampaignError(f"a report of {len(words)} campaigns needs --out DIR (where its figures and tables go)")
    campaigns = []
    for word in words or [None]:
        args.campaign = word
        campaigns.append(_campaign(args))
    out_dir = Path(args.out).resolve() if args.out else campaigns[0].directory
    paths = report(campaigns, partial=args.partial, times_orbits=args.at_orbits or DEFAULT_TIMES_ORBITS,
                   out_dir=out_dir, window=args.window)
    print(f"ringlmp sweep: wrote {paths['summary']}, {paths['tables'].name} and {len(paths['figures'])} figures in "
          f"{out_dir}")
    return 0


@subcommand("sweep", help="run a campaign of statepoints (sweep [run|status|report|park] CAMPAIGN.toml)")
def _configure_sweep(sweep) -> None:
    sweep.description = ("Expand a campaign file (base config + swept keys) into one run directory per statepoint; run "
                    "them locally or as a Slurm job array; re-running the same command resumes (finished runs are "
                    "skipped, killed ones resumed from their checkpoints); `park` stops the runs at their checkpoints and "
                    "writes their resume states to commit, which `run` takes back on another machine. See "
                    "docs/campaign.md.")
    sweep.add_argument("words", nargs="*", metavar="[run|status|report|park] CAMPAIGN.toml",
                       help="action (default run) and the campaign file (report: one or more)")
    sweep.add_argument("--preset", help="a shipped campaign instead of a file: paper or mini")
    sweep.add_argument("--dir", help="campaign directory (default: campaign.directory of the file, or ./PRESET)")
    sweep.add_argument("--parked", metavar="DIR",
                       help="where the campaign's parked resume states are (park: written; run: taken back first; "
                            "status: named for runs not here yet); "
                            "default: parked/<campaign name> beside the campaign file")
    sweep.add_argument("--executor", choices=("local", "slurm"), default="local",
                       help="local subprocesses (default) or a Slurm job array")
    sweep.add_argument("--max-cores", type=int, help="local core budget (default: os.cpu_count())")
    sweep.add_argument("--nodes", type=int, help="slurm: nodes of each run's job, slurm.nodes (run.ranks = nodes x "
                       "slurm.ranks_per_node, started by run.launcher = srun or a site's launcher)")
    sweep.add_argument("--dry-run", action="store_true",
                       help="validate and prepare run directories (slurm: write the array script) without running")
    sweep.add_argument("--retry-failed", action="store_true",
                       help="also retry failed runs: each resumes from its last checkpoint (from step 0 with its "
                       "old trajectory kept aside if it has none); nothing it wrote is deleted")
    sweep.add_argument("--partial", action="store_true",
                       help="report: also runs still running, paused, killed or failed, from the frames written so far")
    sweep.add_argument("--out", metavar="DIR",
                       help="report: where summary, tables and figures go (default: the campaign directory; "
                            "needed for several campaigns)")
    sweep.add_argument("--at-orbits", type=_orbit_list, metavar="T1,T2,...",
                       help="report: the times of equal_time.md (default 0.5,1,1.5,2,3,4,5)")
    sweep.add_argument("--window", type=_orbit_window, metavar="T0,T1",
                       help="report: also average every run over the same orbits T0 to T1 (window.md, window.csv, "
                            "window_*.png), so runs of different lengths compare at equal times")
    sweep.set_defaults(func=_cmd_sweep)


def _orbit_list(text: str) -> tuple[float, ...]:
    """--at-orbits: comma-separated times in orbits, each >= 0."""
    try:
        times = tuple(float(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--at-orbits {text!r}: comma-separated numbers of orbits, e.g. 0.5,1,2")
    if any(not t >= 0 for t in times):
        raise argparse.ArgumentTypeError(f"--at-orbits {text!r}: times must be >= 0 orbits")
    return times


def _orbit_window(text: str) -> tuple[float, float]:
    """--window: two times in orbits, 0 <= T0 < T1."""
    try:
        start, stop = (float(part) for part in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(f"--window {text!r}: two comma-separated numbers of orbits T0,T1, e.g. 1.5,3")
    if not 0 <= start < stop:
        raise argparse.ArgumentTypeError(f"--window {text!r}: needs 0 <= T0 < T1 orbits")
    return start, stop
