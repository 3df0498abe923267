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
    "290f308cfecf": "issue30", "fcf0faef1c53": "issue30", "59e49ceafb5e": "issue30",
    # issue 30, attribution2: all six parts, pkdgrav from the Gaussian start, the parts alone
    "edbf733cd6f1": "issue30", "96d9997ac5e4": "issue30", "a9a553475e21": "issue30",
    "6294126f2696": "issue30", "925e604aaecc": "issue30", "b9bba5494145": "issue30", "ec87134fb498": "issue30",
    # issue 30, the screens at 3.82 and 2.05 Pa
    "9d34f00929c1": "issue30", "b0f4a1b83f47": "issue30",
    # issue 30, the candidates one at a time and the no-cohesion reference (candidates*.toml)
    "d908254dc11b": "issue30", "504f7ad3bda2": "issue30", "03d0db714094": "issue30", "8074c03540ee": "issue30",
    "01d05042ae87": "issue30", "d0c64e3ba219": "issue30", "a5cd511312c6": "issue30",
    # issue 30 item 4, the paper's stiffness (paper_stiffness.toml)
    "2b7cb1365a2a": "issue30", "313cabc9889a": "issue30", "528db7b679d9": "issue30", "25a660c27747": "issue30",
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


def reported_ids(evolution: Path) -> set[str]:
    """The run ids that have rows in an evolution.csv (none if the file does not exist)."""
    if not evolution.is_file():
        return set()
    with open(evolution, newline="") as handle:
        return {row["id"] for row in csv.DictReader(handle)}


def records() -> list[RunRecord]:
    """The runs of SOURCES whose report holds rows of them (runs not started yet have none)."""
    known = configs()
    return [RunRecord(run_id, known[run_id], SCIENCE / report / "evolution.csv",
                      equilibrium_orbit(SCIENCE / report, run_id))
            for run_id, report in SOURCES.items() if run_id in reported_ids(SCIENCE / report / "evolution.csv")]


if __name__ == "__main__":
    rows = write(records(), TABLE)
    print(f"wrote {TABLE} ({len(rows)} runs)")
