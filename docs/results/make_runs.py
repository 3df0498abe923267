"""Write docs/results/runs.csv, the table of record (ringlmp.campaign.runs_table), from the runs' committed
per-frame rows and the campaign files that define them: python docs/results/make_runs.py."""

from __future__ import annotations

import csv
from pathlib import Path

from ringlmp.campaign import load_campaign
from ringlmp.campaign.runs_table import RunRecord, write

HERE = Path(__file__).resolve().parent
DOCS = HERE.parent
SCIENCE = DOCS / "figures" / "science"
TABLE = HERE / "runs.csv"
# run id -> the report whose evolution.csv (and summary.csv, for the equilibrium start) hold its rows
SOURCES = {
    # issue 13, the granular law, Gaussian start
    "e5d85a06445c": "transition_0.32Pa_2026-12-20", "307c741d0196": "transition_1.11Pa_2026-12-20",
    "7668a42076f9": "transition_2.05Pa_2026-12-20", "690be7eb6463": "c7Pa_s1_s2_s4", "98c85cae90aa": "c7Pa_s1_s2_s4",
    "3a6ff90b8cf2": "c7Pa_s1_s2_s4", "10bc2c49cdb5": "softening_2026-12-22", "282be79af255": "softening_2026-12-22",
    # issue 30, pkdgrav's start: the pkdgrav law (screens), the granular law alone and with pkdgrav's sliding rule
    "290f308cfecf": "issue30_2026-12-23", "fcf0faef1c53": "issue30_2026-12-23", "59e49ceafb5e": "issue30_2026-12-23",
    # issue 30, attribution2: all six parts, pkdgrav from the Gaussian start, the parts alone
    "edbf733cd6f1": "issue30_2026-12-23", "96d9997ac5e4": "issue30_2026-12-23", "a9a553475e21": "issue30_2026-12-23",
    "6294126f2696": "issue30_2026-12-23", "925e604aaecc": "issue30_2026-12-23",
}


def configs() -> dict:
    """Every statepoint of the campaign files in docs/campaigns, by id."""
    found = {}
    for path in sorted((DOCS / "campaigns").glob("*.toml")):
        for statepoint in load_campaign(path, check_plans=False).statepoints:  # the records run nothing
            found.setdefault(statepoint.id, statepoint.config)
    return found


def equilibrium_orbit(report: Path, run_id: str) -> float | None:
    """The run's equilibrium start [orbits] from its report's summary.csv (None if none was found)."""
    summary = report / "summary.csv"
    if not summary.is_file():
        return None
    with open(summary, newline="") as handle:
        for row in csv.DictReader(handle):
            if row["id"] == run_id and row.get("equilibrated") == "True" and row.get("equilibrium_orbits"):
                return float(row["equilibrium_orbits"])
    return None


def records() -> list[RunRecord]:
    known = configs()
    return [RunRecord(run_id, known[run_id], SCIENCE / report / "evolution.csv",
                      equilibrium_orbit(SCIENCE / report, run_id))
            for run_id, report in SOURCES.items() if (SCIENCE / report / "evolution.csv").is_file()]


if __name__ == "__main__":
    rows = write(records(), TABLE)
    print(f"wrote {TABLE} ({len(rows)} runs)")
