"""Run records written before a physics field existed read as the physics they had (config.RECORD_DEFAULTS): the
contact law of a record without contact.law is the granular law, its statepoint id unchanged, and a resume never
changes a run's law."""

from __future__ import annotations

import pytest

from ringlmp.config import RECORD_DEFAULTS, from_dict, load, load_record
from ringlmp.io import toml_writer
from ringlmp.io.folder_layout import CONFIG_NAME
from ringlmp.lifecycle.run_folder import RunFolder, RunFolderError
from ringlmp.model.statepoint import same_physics, statepoint_id

SECTIONS = {"gravity": {"enabled": False}, "cohesion": {"model": "bridge", "strength": 2.0},
            "patch": {"size_m": [40.0, 40.0]}}


def old_record() -> dict:
    """A granular-law config as ringlmp wrote it before the fields of RECORD_DEFAULTS existed."""
    data = from_dict({**SECTIONS, "contact": {"law": "granular"}}).to_dict()
    for section, key in RECORD_DEFAULTS:
        data[section].pop(key)
    return data


def test_an_old_record_is_the_granular_law_with_its_old_id(tmp_path):
    path = tmp_path / CONFIG_NAME
    path.write_text(toml_writer.dumps(old_record()))
    recorded = load_record(path)
    assert recorded.physics.contact.law == "granular"
    assert statepoint_id(recorded) == statepoint_id(from_dict({**SECTIONS, "contact": {"law": "granular"}}))
    assert load(path).physics.contact.law == "pkdgrav"  # the same text as a new config: the default law
    physics = {section: values for section, values in old_record().items() if section != "run"}
    assert same_physics(physics, {section: values for section, values in recorded.to_dict().items()
                                  if section != "run"})


def test_a_resume_never_changes_the_runs_law(tmp_path):
    (tmp_path / CONFIG_NAME).write_text(toml_writer.dumps(old_record()))
    assert RunFolder(tmp_path).resumed_config(None).physics.contact.law == "granular"
    with pytest.raises(RunFolderError, match="contact.law"):
        RunFolder(tmp_path).resumed_config(from_dict(SECTIONS))  # a config without law: the pkdgrav law, refused
    same = RunFolder(tmp_path).resumed_config(from_dict({**SECTIONS, "contact": {"law": "granular"}, "run": {"orbits": 3.0}}))
    assert same.physics.contact.law == "granular" and same.run.orbits == 3.0
