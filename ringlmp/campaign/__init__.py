"""Campaigns: sweeps of statepoints run locally or on Slurm, resumable, with aggregated reports (docs/campaign.md).

Public API: :func:`load_campaign` / :func:`from_mapping` (parse and validate), :class:`Campaign`,
:class:`Statepoint`, :func:`statepoint_id`, :func:`states` (per-run state), :func:`run_local`, :func:`submit`
(Slurm job array), :func:`report` (summary.csv and sweep figures); CLI: ringlmp.cli.sweep.
"""

from ringlmp.campaign.spec import Campaign, CampaignError, Statepoint, from_mapping, load_campaign, statepoint_id
from ringlmp.campaign.run_states import RunState, states
from ringlmp.campaign.local import run_local
from ringlmp.campaign.slurm import scheduler_states, submit


def report(campaign, **options):
    """Analyse finished runs and write summary.csv and the sweep figures (ringlmp.campaign.report.report)."""
    from ringlmp.campaign.report import report as _report
    return _report(campaign, **options)


__all__ = ["Campaign", "CampaignError", "Statepoint", "RunState", "from_mapping", "load_campaign", "statepoint_id",
           "states", "run_local", "submit", "scheduler_states", "report"]
