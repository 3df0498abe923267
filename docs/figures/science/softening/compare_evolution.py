"""The softening trend frame by frame: the evolution.csv of several campaigns' reports in one evolution.png and
equal_time.md (ringlmp.campaign.report_evolution), each run labelled by its cohesion and softening.

Usage: python compare_evolution.py OUT_DIR CAMPAIGN_DIR/evolution.csv[:SOFTENING] ...
(SOFTENING: the campaign's softening where it is not a swept column, e.g. transition/evolution.csv:1)
"""

import csv
import sys
from pathlib import Path

from ringlmp.campaign.report_evolution import COLUMNS, RunEvolution, write_evolution
from ringlmp.physics.constants import B_RING_RADIUS, SATURN_GM
from ringlmp.physics.hill import orbital_frequency

RADIUS = 1.0  # m: the particle radius of every run compared here (the B-ring patch of docs/campaigns)
OMEGA_R = orbital_frequency(SATURN_GM, B_RING_RADIUS) * RADIUS  # m s-1: the speed unit of the tables
TIMES_ORBITS = (0.5, 1.0, 1.1, 1.3, 1.5, 2.0, 2.5, 3.0)


def runs_of(path: Path, softening: str | None) -> list[RunEvolution]:
    """One RunEvolution per run id of an evolution.csv."""
    by_id: dict[str, list[dict]] = {}
    with open(path) as handle:
        for row in csv.DictReader(handle):
            by_id.setdefault(row["id"], []).append(row)
    runs = []
    for rows in by_id.values():
        values = {key: value for key, value in rows[0].items() if key not in COLUMNS}
        s = values.get("contact.softening") or softening
        name = f"c={float(values['cohesion.strength']):g} Pa, s={float(s):g}"
        if values.get("patch.seed") not in (None, "", "1"):
            name += f", seed {values['patch.seed']}"
        parsed = [{key: row[key] if key == "structure" else float(row[key]) for key in COLUMNS} for row in rows]
        runs.append(RunEvolution(name, values, parsed, OMEGA_R))
    return runs


if __name__ == "__main__":
    out_dir = Path(sys.argv[1])
    runs = []
    for argument in sys.argv[2:]:
        path, _, softening = argument.partition(":")
        runs += runs_of(Path(path), softening or None)
    runs.sort(key=lambda run: run.label)
    print(write_evolution(runs, out_dir, TIMES_ORBITS))
