"""Write docs/results/runs.csv, the table of record (ringlmp.campaign.runs_table), from the runs' committed
per-frame rows and the campaign files that define them: python docs/results/make_runs.py."""

from __future__ import annotations

import csv
from pathlib import Path

from ringlmp.campaign import load_campaign
from ringlmp.campaign.runs_table import RunRecord, write

HERE = Path(__file__).resolve().parent
DOCS = HERE.parent
SCIENCE = DOCS / "records" / "science"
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
    "01d05042ae87": "issue30", "d0c64e3ba219": "issue30", "a5cd511312c6": "issue30", "60a00dc82d97": "issue30",
    # issue 30 item 4, the paper's stiffness (paper_stiffness.toml)
    "2b7cb1365a2a": "issue30", "313cabc9889a": "issue30", "528db7b679d9": "issue30", "25a660c27747": "issue30",
    "f33c7cfae5d1": "issue30", "b6e7aa3ffcae": "issue30",  # 5 Pa (session 25), 1.11 Pa (session 26)
    "7ad3eba607eb": "issue30",  # 6 Pa (session 27)
    # issue 30, between 3.82 and 7 Pa at the screens' settings (screens_transition.toml)
    "8c77055eb4a9": "issue30",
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


def reported_orbits(evolution: Path) -> dict[str, float]:
    """Each run id with rows in an evolution.csv and its latest row's time [orbits] (empty if there is no file)."""
    if not evolution.is_file():
        return {}
    latest: dict[str, float] = {}
    with open(evolution, newline="") as handle:
        for row in csv.DictReader(handle):
            latest[row["id"]] = max(latest.get(row["id"], -1.0), float(row["orbits"]))
    return latest


def report_of(run_id: str, named: str, latest: dict[Path, dict[str, float]]) -> Path | None:
    """The report folder holding the run's rows furthest in time: the one SOURCES names or a later one of the
    same issue (a machine without a finished run's trajectory reports into a new folder, named issue30_<date>,
    and the older folder keeps that run's rows); None if no report has rows of it yet. latest: reported_orbits
    of each folder's evolution.csv."""
    candidates = [SCIENCE / named] + sorted(SCIENCE.glob(f"{named}_*"))
    found = [(latest[folder][run_id], folder) for folder in candidates if run_id in latest[folder]]
    return max(found, key=lambda pair: pair[0])[1] if found else None


def records() -> list[RunRecord]:
    """The runs of SOURCES that some report holds rows of (runs not started yet have none)."""
    known = configs()
    folders = {folder for named in set(SOURCES.values())
               for folder in [SCIENCE / named, *SCIENCE.glob(f"{named}_*")]}
    latest = {folder: reported_orbits(folder / "evolution.csv") for folder in folders}  # each file read once
    chosen = {run_id: report_of(run_id, named, latest) for run_id, named in SOURCES.items()}
    return [RunRecord(run_id, known[run_id], folder / "evolution.csv", equilibrium_orbit(folder, run_id))
            for run_id, folder in chosen.items() if folder is not None]


if __name__ == "__main__":
    rows = write(records(), TABLE)
    print(f"wrote {TABLE} ({len(rows)} runs)")
