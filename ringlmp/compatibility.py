"""What ringlmp keeps so that files an earlier ringlmp wrote still read as the physics and runs they record: each
piece, the old files it reads and why it is kept.

Here (this module imports the layers it needs, config, model and lifecycle; only ringlmp.campaign calls it):

- :func:`legacy_statepoint_id`: campaign run directories named by the id that hashed only a statepoint's
  non-default fields (campaign folders made before ids hashed the whole statepoint, docs/campaign.md). That id let a
  changed default alias an old run; it is kept only to find such folders.
- :func:`migrate_legacy_directories`: renames such a folder to the whole-statepoint id when its statepoint.json holds
  exactly the statepoint's physics, so `ringlmp sweep run` resumes the run it holds instead of starting it again
  (ringlmp.campaign.run_states.prepare calls it).

Elsewhere, because the layering of docs/design.md ("Module map", tests/architecture/test_imports.py) lets the
modules that need them import only lower layers, and this module sits above them:

- ringlmp.config.RECORD_DEFAULTS, ``from_record`` and ``load_record``: a run record (a run folder's config.toml, a
  trajectory's /parameters, a campaign's statepoint.json) written before a physics field existed reads with the value
  that reproduces its physics (contact.law "granular", the Gaussian start with Hill-frame spins), not the field's
  default. config is the layer that knows the fields; model.statepoint hashes with them and lifecycle.run_folder
  resumes through them.
- ringlmp.model.statepoint.hashed_physics: a statepoint id leaves out a field at its RECORD_DEFAULTS value, and
  config.Particles.to_dict leaves out unused size-distribution fields, so those records keep their ids (campaign
  run directories stay where they are); model cannot import this module.
- ringlmp.lifecycle.equilibrium_stop.stale_stop: an early-stop record in status.json without ``detector_version``
  is version 1's, and a stop of another detector version is re-examined on resume instead of counting as finished
  (version 1 calls a cooling-then-heating start equilibrated); lifecycle cannot import this module.
- ringlmp.engine.plugin.built_for: None for a ringlmpplugin.so without the version marker (one built before
  plugins/ringlmpplugin.cpp wrote it), so such a plugin is loaded unchecked rather than refused; engine cannot
  import this module.
- ringlmp.io.h5md: a trajectory of an older ringlmp (no image counts, observables missing) reads with NaN for the
  observables it lacks and without image counts (a reader that needs them says so), and a resume creates the
  missing observables, NaN for the earlier frames; io sits below every layer but physics.
- ringlmp.cli.add_renamed: retired option spellings (--out-dir, --output, --frame) are refused with a usage error
  naming the one in use; the command line stays light to import, so it does not import this module.
- ringlmp.campaign.report, report_evolution and runs_table: an analysis.json recording no (or other) diagnostic
  versions is redone, an evolution.csv without BODY_COLUMNS reads without those columns, and a row without a column
  leaves it empty in the table of record; each is how its module reads its own files.
"""

from __future__ import annotations

import dataclasses
import hashlib
import json
import os
from pathlib import Path
from typing import Any, Callable

from ringlmp.config import PHYSICS_SECTIONS, Config
from ringlmp.lifecycle.run_folder import FolderLock, RunFolderError
from ringlmp.model.statepoint import HASH_LENGTH, canonical, hashed_physics, physics_dict, same_physics


def _defaults() -> dict[str, dict[str, Any]]:
    """Each physics field's declared default, in canonical to_dict form."""
    # from a default instance, not the field defaults: particles.radius is None until __post_init__ makes it 1.0
    return {name: {key: canonical(value) for key, value in dataclasses.asdict(cls()).items()}
            for name, cls in PHYSICS_SECTIONS.items()}


def legacy_statepoint_id(config: Config) -> str:
    """The id of a campaign folder named before ids hashed the whole statepoint: sha256 (first 12 hex digits) of the
    fields that differ from their declared defaults only."""
    defaults = _defaults()
    hashed = {}
    for name, values in hashed_physics(physics_dict(config)).items():
        changed = {key: value for key, value in values.items() if defaults.get(name, {}).get(key, object()) != value}
        if changed:
            hashed[name] = changed
    text = json.dumps(hashed, sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:HASH_LENGTH]


def migrate_legacy_directories(campaign, recorded_physics: Callable[[Path], dict | None],
                               in_use: Callable[[Path], bool], log=print) -> None:
    """Rename the run directories of `campaign` (a ringlmp.campaign.Campaign) named by legacy ids to the
    whole-statepoint ids, where their statepoint.json holds
    exactly the statepoint's physics and no process holds the folder. The campaign's readers of a run directory
    come from ringlmp.campaign.run_states, which calls this (so this module does not import it):
    recorded_physics(folder), the physics its statepoint.json records (None without one); in_use(folder), whether
    a process runs the run in it."""
    for sp in campaign.statepoints:
        new, old = campaign.run_directory(sp), campaign.runs_directory / legacy_statepoint_id(sp.config)
        if new.exists() or not old.is_dir() or old == new:
            continue
        recorded = recorded_physics(old)
        if recorded is None or not same_physics(recorded, sp.to_json()["physics"]):
            continue
        lock = FolderLock(old)
        try:
            if in_use(old):
                raise RunFolderError(f"{old} is running")
            lock.acquire()
        except RunFolderError:
            log(f"ringlmp sweep: {old.name} is in use; it keeps its legacy id until it stops")
            continue
        try:
            os.rename(old, new)
        finally:
            lock.release()
        log(f"ringlmp sweep: run directory {old.name} renamed to {new.name} (ids now hash the whole statepoint)")
