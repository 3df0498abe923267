"""Campaign files: statepoint expansion (product, zip, zip groups), stable hashes, errors naming the key."""

from __future__ import annotations

import json
import math

import pytest

from ringlmp.campaign import from_mapping, load_campaign, statepoint_id
from ringlmp.campaign.spec import CampaignError, expand
from ringlmp.config import from_dict
from ringlmp.compatibility import legacy_statepoint_id

BASE = {"patch": {"size_m": [30.0, 30.0], "tau_dyn": 0.5}, "gravity": {"enabled": False},
        "cohesion": {"model": "bridge"}, "run": {"orbits": 0.002}}


def campaign(sweep, **extra):
    return from_mapping({"base": BASE, "sweep": sweep, **extra}, directory="/tmp/unused-campaign")


def test_product_and_zip_expansion():
    product = expand({"cohesion.strength": [0.05, 0.5, 2.0], "patch.tau_dyn": [0.5, 0.8]})
    assert len(product) == 6 and product[1] == {"cohesion.strength": 0.05, "patch.tau_dyn": 0.8}
    zipped = expand({"mode": "zip", "cohesion.strength": [0.05, 0.5], "patch.tau_dyn": [0.5, 0.8]})
    assert zipped == [{"cohesion.strength": 0.05, "patch.tau_dyn": 0.5}, {"cohesion.strength": 0.5, "patch.tau_dyn": 0.8}]
    grouped = expand({"cohesion.strength": [0.05, 0.5],
                      "zip": {"contact.restitution_n": [0.8, 0.55], "contact.restitution_t": [0.8, 0.55]}})
    assert len(grouped) == 4
    assert all(point["contact.restitution_n"] == point["contact.restitution_t"] for point in grouped)
    assert expand({}) == [{}]


def test_statepoints_carry_swept_values_and_share_run_control():
    result = campaign({"cohesion.strength": [0.05, 0.5]})
    assert [sp.config.physics.cohesion.strength for sp in result.statepoints] == [0.05, 0.5]
    assert all(sp.config.run.orbits == 0.002 for sp in result.statepoints)
    assert result.sweep_keys == ("cohesion.strength",)
    assert len({sp.id for sp in result.statepoints}) == 2


def test_hash_is_stable_and_ignores_run_control_and_spelling():
    config = from_dict(BASE)
    assert statepoint_id(config) == statepoint_id(from_dict(BASE))
    assert statepoint_id(config) == statepoint_id(config.replace(run={"orbits": 5.0, "ranks": 2}))
    spelled = from_dict({**BASE, "particles": {"density": 1000, "radius": 1}})  # ints, defaults given
    assert statepoint_id(spelled) == statepoint_id(config)
    assert statepoint_id(config.replace(cohesion={"strength": 0.5})) != statepoint_id(config)
    assert len(statepoint_id(config)) == 12
    assert statepoint_id(config) == campaign({}).statepoints[0].id
    # Pinned: the id hashes the whole statepoint (docs/campaign.md); a change of it (a new physics field or a
    # changed default) gives new run directories, which is intended for changed physics.
    assert statepoint_id(config) == "9b2c6b541cfa"
    # the granular contact law's statepoints keep the ids of records without contact.law (config.RECORD_DEFAULTS)
    assert statepoint_id(from_dict({**BASE, "contact": {"law": "granular"}})) == "1071cea2e306"
    # the legacy id (non-default fields only) stays computable, for migrating folders named by it
    assert legacy_statepoint_id(config) == "df89b7a42dc1"


def test_changing_a_default_changes_the_id():
    config = from_dict(BASE)
    changed_default = config.replace(contact={"mu_s": 0.9})
    assert statepoint_id(changed_default) != statepoint_id(config)
    # the legacy id cannot see a default's value: the same physics spelled with a default it lacked collides
    other_default = config.replace(planet={"gm": 3.7931187e16})
    assert statepoint_id(other_default) != statepoint_id(config)


def test_legacy_run_directory_is_migrated_to_the_new_id(tmp_path):
    from ringlmp.campaign import run_states
    data = {"campaign": {"name": "m"}, "base": BASE, "sweep": {"cohesion.strength": [0.0, 0.5]}}
    result = from_mapping(data, directory=tmp_path)
    first, second = result.statepoints
    legacy = result.runs_directory / legacy_statepoint_id(first.config)
    legacy.mkdir(parents=True)
    (legacy / "statepoint.json").write_text(json.dumps(first.to_json()))
    (legacy / "status.json").write_text(json.dumps({"state": "running", "step": 5}))
    other = result.runs_directory / legacy_statepoint_id(second.config)  # a legacy folder of other physics
    other.mkdir()
    (other / "statepoint.json").write_text(json.dumps(first.to_json()))
    run_states.prepare(result, log=lambda *_: None)
    assert not legacy.exists()
    assert json.loads((result.run_directory(first) / "status.json").read_text())["step"] == 5
    assert other.exists() and not result.run_directory(second).joinpath("status.json").exists()


def test_base_from_file_relative_to_campaign(tmp_path):
    (tmp_path / "base.toml").write_text('[patch]\nsize_m = [30.0, 30.0]\ntau_dyn = 0.5\n[gravity]\nenabled = false\n'
                                        '[cohesion]\nmodel = "bridge"\n')
    (tmp_path / "c.toml").write_text('base = "base.toml"\n[sweep]\n"cohesion.strength" = [0.1, 0.2]\n')
    result = load_campaign(tmp_path / "c.toml")
    assert result.name == "c" and result.directory == tmp_path / "c"
    assert [sp.config.physics.cohesion.strength for sp in result.statepoints] == [0.1, 0.2]


@pytest.mark.parametrize("sweep, extra, message", [
    ({"cohesion.strenght": [0.1]}, {}, "cohesion.strenght"),
    ({"cohesion.strength": [0.1, -1.0]}, {}, r"statepoint 1 \(cohesion.strength = -1.0\).*cohesion.strength"),
    ({"cohesion.strength": 0.1}, {}, r"sweep.\"cohesion.strength\" = 0.1: must be a non-empty list"),
    ({"cohesion.strength": []}, {}, "non-empty list"),
    ({"run.orbits": [1, 2]}, {}, "run control"),
    ({"strength": [1]}, {}, "section.field"),
    ({"mode": "cartesian", "cohesion.strength": [1]}, {}, "sweep.mode"),
    ({"mode": "zip", "cohesion.strength": [0.1, 0.2], "patch.tau_dyn": [0.5]}, {}, "equal lengths"),
    ({"cohesion.strength": [0.1, 0.1]}, {}, "same physics"),
    ({"patch.tau_dyn": [3.0]}, {}, "patch.tau_dyn"),
    ({}, {"sweeps": {}}, "unknown top-level key 'sweeps'"),
    ({}, {"campaign": {"nmae": "x"}}, "campaign.nmae"),
])
def test_bad_campaigns_name_the_key(sweep, extra, message):
    with pytest.raises(CampaignError, match=message):
        campaign(sweep, **extra)


def test_bad_files(tmp_path):
    with pytest.raises(CampaignError, match="cannot read campaign file"):
        load_campaign(tmp_path / "missing.toml")
    (tmp_path / "bad.toml").write_text("[sweep\n")
    with pytest.raises(CampaignError, match="not valid TOML"):
        load_campaign(tmp_path / "bad.toml")
    (tmp_path / "nobase.toml").write_text('base = "nothere.toml"\n')
    with pytest.raises(CampaignError, match="base: cannot read config"):
        load_campaign(tmp_path / "nobase.toml")


def test_deck_checks_run_up_front():
    """Gravity's z-image check lives in the deck, not Config: a campaign still refuses it before any run."""
    with pytest.raises(CampaignError, match="statepoint 0.*height_factor"):
        from_mapping({"base": {**BASE, "gravity": {"enabled": True}, "patch": {**BASE["patch"],
                                                                              "height_factor": 0.2}}},
                     directory="/tmp/unused-campaign")


def test_shipped_presets_validate_and_mini_keeps_the_papers_escape_speeds(tmp_path):
    """Both shipped campaigns load (every statepoint validated, decks checked); `mini` softens the springs only within
    the range docs/performance.md validates and keeps each paper cohesion value's escape speed: the c LAMMPS uses is
    c / s while k_n falls by s^2, so F_C / sqrt(k_n) is the unsoftened one."""
    from ringlmp.model import contacts
    from ringlmp.campaign.presets import preset_names, preset_path

    assert {"mini", "paper"} <= set(preset_names())
    for name in preset_names():
        loaded = load_campaign(preset_path(name), directory=tmp_path / name)
        assert loaded.statepoints
    mini = load_campaign(preset_path("mini"), directory=tmp_path / "mini-again")
    for point in mini.statepoints:
        config = point.config
        assert 1.0 <= config.physics.contact.softening <= 4.0
        stiff = config.replace(contact={"softening": 1.0})
        soft, unsoftened = contacts.contact_parameters(config), contacts.contact_parameters(stiff)
        assert soft.k_n == pytest.approx(unsoftened.k_n / config.physics.contact.softening**2, rel=1e-12)
        assert soft.cohesion_force > 0.0
        assert soft.cohesion_force / math.sqrt(soft.k_n) == pytest.approx(
            unsoftened.cohesion_force / math.sqrt(unsoftened.k_n), rel=1e-12)


def test_a_given_timestep_is_part_of_the_statepoint():
    config = from_dict(BASE)
    given = config.replace(run={"timestep": 0.01})
    assert statepoint_id(given) != statepoint_id(config)
    assert statepoint_id(given) != statepoint_id(config.replace(run={"timestep": 0.005}))
    assert statepoint_id(config.replace(run={"timestep": "auto"})) == statepoint_id(config)
    study = campaign({"run.timestep": [0.01, 0.005]})
    assert [sp.config.run.timestep for sp in study.statepoints] == [0.01, 0.005]
    assert len({sp.id for sp in study.statepoints}) == 2
    assert study.statepoints[0].to_json()["physics"]["run"] == {"timestep": 0.01}
