"""A statepoint: the physics of one run (every config section but run control, plus a given run.timestep) and its
id, a stable hash of the whole of it in canonical form (numbers as floats, keys sorted), so the same physics
always gets the same id whatever its spelling (1000 vs 1000.0, defaults given or not), and a changed default gives
changed physics a new id. Campaign run directories are named by it; a run folder records it in status.json, so a
resume can tell edited physics even when the trajectory is gone (docs/campaign.md, docs/design.md "Guarantees").
"""

from __future__ import annotations

import hashlib
import json
from typing import Any

from ringlmp.config import RECORD_DEFAULTS, Config

RUN_CONTROL = "run"
HASH_LENGTH = 12


def canonical(value: Any) -> Any:
    """Numbers as floats (1000 and 1000.0 are the same physics), lists and dicts recursively, keys sorted."""
    if isinstance(value, bool) or value is None or isinstance(value, str):
        return value
    if isinstance(value, (int, float)):
        return float(value)
    if isinstance(value, (list, tuple)):
        return [canonical(item) for item in value]
    if isinstance(value, dict):
        return {key: canonical(value[key]) for key in sorted(value)}
    raise TypeError(f"cannot hash {type(value).__name__}")


def physics_dict(config: Config) -> dict[str, dict[str, Any]]:
    """The statepoint: every physics section, and run.timestep when one is given (the automatic timestep follows
    from the hashed physics; a given one is physics a resume keeps frozen, so runs that differ in it differ)."""
    data = {name: values for name, values in config.to_dict().items() if name != RUN_CONTROL}
    if config.run.timestep != "auto":
        data[RUN_CONTROL] = {"timestep": config.run.timestep}
    return data


def hashed_physics(physics: dict[str, dict[str, Any]]) -> dict[str, dict[str, Any]]:
    """What a statepoint id hashes: the canonical physics without each field of config.RECORD_DEFAULTS that holds
    its RECORD_DEFAULTS value, so a record written without the field keeps its id (ringlmp.compatibility)."""
    data = canonical(physics)
    for (section, key), value in RECORD_DEFAULTS.items():
        values = data.get(section)
        if isinstance(values, dict) and key in values and values[key] == canonical(value):
            del values[key]
    return data


def statepoint_id(config: Config) -> str:
    """Stable hash (sha256, first 12 hex digits) of the config's whole physics in canonical JSON."""
    text = json.dumps(hashed_physics(physics_dict(config)), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:HASH_LENGTH]


def same_physics(a: dict, b: dict) -> bool:
    """Whether two physics dicts (to_dict form, e.g. from statepoint.json) describe the same statepoint (a field of
    config.RECORD_DEFAULTS that one lacks counts at its RECORD_DEFAULTS value)."""
    return hashed_physics(a) == hashed_physics(b)
