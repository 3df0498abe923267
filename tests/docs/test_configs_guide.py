"""The configs guide's table lists every field of every config section (a new field must be documented)."""

from __future__ import annotations

import dataclasses
import re
from pathlib import Path

from ringlmp.config import PHYSICS_SECTIONS, Run

GUIDE = Path(__file__).resolve().parents[2] / "docs" / "guide" / "configs.md"


def test_every_config_field_is_in_the_guides_table():
    rows = {}
    for line in GUIDE.read_text().splitlines():
        match = re.match(r"\| `\[(\w+)\]` \|(.*)\|\s*$", line)
        if match:
            rows[match.group(1)] = set(re.findall(r"`(\w+)`", match.group(2)))
    sections = {**PHYSICS_SECTIONS, "run": Run}
    assert set(rows) == set(sections)
    missing = {name: sorted(f.name for f in dataclasses.fields(cls) if f.name not in rows[name])
               for name, cls in sections.items()}
    assert all(not fields for fields in missing.values()), missing
