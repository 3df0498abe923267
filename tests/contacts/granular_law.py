"""Configs of the granular contact law (contact.law = "granular", LAMMPS pair granular's sub-models) for its tests."""

from __future__ import annotations

import ringlmp
from ringlmp.config import Config


def granular_config(sections: dict) -> Config:
    """`ringlmp.from_dict(sections)` with contact.law = "granular" unless the sections say otherwise."""
    data = {name: dict(values) for name, values in sections.items()}
    data.setdefault("contact", {}).setdefault("law", "granular")
    return ringlmp.from_dict(data)
