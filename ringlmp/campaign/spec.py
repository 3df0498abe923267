"""Campaign files: a base config plus swept keys, expanded into validated statepoints with stable hashes.

A campaign file (TOML)::

    base = "base.toml"           # the base config: a path (relative to this file), or inline tables instead:
                                 # [base.patch] tau_dyn = 1.4 ... (not both)
    [campaign]
    name = "cohesion"            # default: the file's stem
    directory = "cohesion"       # campaign directory, relative to this file (default: the name)

    [sweep]
    mode = "product"             # "product" (every combination, default) or "zip" (lists walked together)
    "cohesion.strength" = [0.05, 0.5, 2.0]
    [sweep.zip]                  # optional: keys walked together, one axis of the product
    "contact.restitution_n" = [0.8, 0.55]
    "contact.restitution_t" = [0.8, 0.55]

    [slurm]                      # only for --executor slurm
    partition = "debug"
    walltime = "02:00:00"
    nodes = 4                    # per run; run.ranks = nodes x ranks_per_node, started by run.launcher = "srun"

A statepoint is the physics of one run and its id a hash of the whole of it (ringlmp.model.statepoint), so the same
physics always maps to the same run directory whatever order or spelling the campaign file used.

Campaign folders named by the legacy id (which hashed only the non-default fields) are migrated by `ringlmp sweep
run`: a run directory under a legacy id whose statepoint.json holds exactly this statepoint's physics is renamed to
the whole-statepoint id (ringlmp.compatibility.migrate_legacy_directories, from ringlmp.campaign.run_states.prepare);
one with other physics is left as it is.
"""

from __future__ import annotations

import dataclasses
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ringlmp.config import Config, ConfigError, from_dict, load, read_toml
from ringlmp.model.plan import make_plan
from ringlmp.model.statepoint import RUN_CONTROL, physics_dict, statepoint_id

SWEEP_MODES = ("product", "zip")
CAMPAIGN_KEYS = ("campaign", "base", "sweep", "slurm")


SLURM_KEYS = {"partition": str, "account": str, "qos": str, "walltime": str, "mem": str, "max_parallel": int,
              "job_name": str, "extra_directives": list, "setup": list, "nodes": int, "ranks_per_node": int,
              "requeue": bool, "walltime_warning": int}
DEFAULT_WALLTIME = "01:00:00"
DEFAULT_WALLTIME_WARNING = 300  # s before the walltime: room for a chunk, its checkpoint and the stop
MAX_NODES = 4096
MAX_RANKS_PER_NODE = 1024
MAX_SIGNAL_SECONDS = 65535  # the largest lead time sbatch --signal takes
_WALLTIME = re.compile(r"^(\d+-)?\d{1,3}(:\d{2}){0,2}$")
PLAIN_TOKEN = re.compile(r"^[A-Za-z0-9_.,:=@%+/-]+$")
_DIRECTIVE = re.compile(r"^--[A-Za-z-]+(=[A-Za-z0-9_.,:=@%+/-]+)?$")


class CampaignError(ConfigError):
    """A campaign file is malformed: names the key and what is allowed (a ConfigError, so `ringlmp` reports it
    like a bad config)."""


@dataclass(frozen=True)
class Statepoint:
    """One run of a campaign: its validated config, swept values and id (the run directory's name)."""

    index: int
    config: Config
    values: dict[str, Any]  # the swept keys and their values for this run, e.g. {"cohesion.strength": 0.5}

    @property
    def id(self) -> str:
        return statepoint_id(self.config)

    def to_json(self) -> dict[str, Any]:
        return {"id": self.id, "values": self.values, "physics": physics_dict(self.config)}


@dataclass(frozen=True)
class Campaign:
    """A parsed campaign: where it lives, its statepoints and its scheduler settings."""

    name: str
    source: Path | None  # the campaign file (None for an in-memory campaign)
    directory: Path  # campaign directory; run directories are directory/runs/<id>
    statepoints: tuple[Statepoint, ...]
    sweep_keys: tuple[str, ...]
    slurm: dict[str, Any] = field(default_factory=dict)

    @property
    def runs_directory(self) -> Path:
        return self.directory / "runs"

    def run_directory(self, statepoint: Statepoint) -> Path:
        return self.runs_directory / statepoint.id

    @property
    def max_ranks(self) -> int:
        return max(sp.config.run.ranks for sp in self.statepoints)

    @property
    def launcher(self) -> str:
        """run.launcher of the runs (run control: one for the whole campaign, [base.run])."""
        return self.statepoints[0].config.run.launcher if self.statepoints else "mpiexec"


def _set_key(data: dict, key: str, value: Any, where: str) -> None:
    parts = key.split(".")
    if len(parts) != 2 or not all(parts):
        raise CampaignError(f"{where}: key {key!r} must be \"section.field\", e.g. \"cohesion.strength\"")
    section, name = parts
    if section == RUN_CONTROL and name != "timestep":
        raise CampaignError(f"{where}: {key!r} is run control, not physics; statepoints differ only in physics "
                            "and run.timestep (set [base.run] once for the whole campaign)")
    data.setdefault(section, {})
    if not isinstance(data[section], dict):
        raise CampaignError(f"{where}: base section [{section}] is not a table")
    if section == "particles" and name in ("radius_min", "radius_max", "size_index"):
        data[section].pop("radius", None)  # a swept size distribution replaces the base's identical radius
    data[section][name] = value


def _value_lists(table: dict, where: str) -> dict[str, list]:
    lists = {}
    for key, values in table.items():
        if not isinstance(values, list) or not values:
            raise CampaignError(f"{where}.\"{key}\" = {values!r}: must be a non-empty list of values")
        lists[key] = values
    return lists


def _zipped(lists: dict[str, list], where: str) -> list[dict[str, Any]]:
    lengths = {key: len(values) for key, values in lists.items()}
    if len(set(lengths.values())) > 1:
        raise CampaignError(f"{where}: zipped lists must have equal lengths, got "
                            + ", ".join(f"{key}: {n}" for key, n in lengths.items()))
    return [dict(zip(lists, combo)) for combo in zip(*lists.values())]


def expand(sweep: dict) -> list[dict[str, Any]]:
    """The swept values of every run, in order: [{"cohesion.strength": 0.05}, ...]."""
    if not isinstance(sweep, dict):
        raise CampaignError("[sweep] must be a table of \"section.field\" = [values]")
    sweep = dict(sweep)
    mode = sweep.pop("mode", "product")
    if mode not in SWEEP_MODES:
        raise CampaignError(f"sweep.mode = {mode!r}: must be one of {', '.join(repr(m) for m in SWEEP_MODES)}")
    zip_table = sweep.pop("zip", {})
    if not isinstance(zip_table, dict):
        raise CampaignError("sweep.zip must be a table of \"section.field\" = [values]")
    axes = [[{key: value} for value in values] for key, values in _value_lists(sweep, "sweep").items()]
    if mode == "zip":
        if zip_table:
            raise CampaignError("sweep.zip: not allowed with sweep.mode = \"zip\" (all keys are zipped already)")
        axes = [_zipped(_value_lists(sweep, "sweep"), "sweep (mode = \"zip\")")] if sweep else []
    elif zip_table:
        axes.append(_zipped(_value_lists(zip_table, "sweep.zip"), "sweep.zip"))
    duplicated = set(sweep) & set(zip_table)
    if duplicated:
        raise CampaignError(f"sweep: {', '.join(sorted(duplicated))} given both in [sweep] and [sweep.zip]")
    combos = [{}]
    for axis in axes:
        combos = [{**combo, **point} for combo in combos for point in axis]
    return combos


def _check_plan(config: Config, index: int, values: dict) -> None:
    """Build the statepoint's run plan (gravity mesh, z images, rRESPA): every setting error before any run."""
    try:
        make_plan(config)
    except ConfigError as err:
        swept = ", ".join(f"{k} = {v!r}" for k, v in values.items()) or "the base config"
        raise CampaignError(f"statepoint {index} ({swept}): {err}") from None


def walltime_seconds(walltime: str) -> int:
    """Seconds of a Slurm time limit: "M", "M:S", "H:M:S", "D-H", "D-H:M" or "D-H:M:S"."""
    days, _, clock = walltime.rpartition("-")
    parts = [int(part) for part in clock.split(":")]
    if days:
        hours, minutes, seconds = (parts + [0, 0])[:3]
        return int(days) * 86400 + hours * 3600 + minutes * 60 + seconds
    if len(parts) < 3:
        return parts[0] * 60 + (parts[1] if len(parts) == 2 else 0)
    return parts[0] * 3600 + parts[1] * 60 + parts[2]


def walltime_warning(slurm: dict[str, Any]) -> int:
    """Seconds before the walltime at which each job is warned (SIGUSR1) to checkpoint and requeue its run:
    slurm.walltime_warning, by default 300 s or half the walltime if that is shorter."""
    if "walltime_warning" in slurm:
        return slurm["walltime_warning"]
    return min(DEFAULT_WALLTIME_WARNING, walltime_seconds(slurm.get("walltime", DEFAULT_WALLTIME)) // 2)


def job_layout(slurm: dict[str, Any], ranks: int, launcher: str) -> tuple[int, int]:
    """(nodes, ranks per node) of each run's job from slurm.nodes and slurm.ranks_per_node (either or both; one
    node by default), which must multiply to the runs' run.ranks; several nodes need a launcher that reaches them."""
    nodes, per_node = slurm.get("nodes"), slurm.get("ranks_per_node")
    if nodes is None:
        nodes = 1 if per_node is None else ranks // per_node
    if per_node is None:
        per_node = ranks // nodes
    if nodes * per_node != ranks:
        given = " x ".join(f"slurm.{key} = {slurm[key]}" for key in ("nodes", "ranks_per_node") if key in slurm)
        raise CampaignError(f"{given}: does not give the runs' run.ranks = {ranks} (run.ranks must be slurm.nodes "
                            "x slurm.ranks_per_node; set run.ranks in [base.run])")
    if nodes > 1 and launcher == "mpiexec":
        raise CampaignError(f"slurm.nodes = {nodes} with run.launcher = 'mpiexec': the mpich wheel's mpiexec starts "
                            "ranks on its own node only; set run.launcher = \"srun\" (or the site's MPI launcher)")
    return nodes, per_node


def validate_slurm_table(table: dict[str, Any]) -> dict[str, Any]:
    """Check the campaign's [slurm] table; values reach a batch script, so only plain tokens are allowed."""
    checked = {}
    for key, value in table.items():
        if key not in SLURM_KEYS:
            raise CampaignError(f"unknown key slurm.{key}: allowed are {', '.join(sorted(SLURM_KEYS))}")
        kind = SLURM_KEYS[key]
        if (isinstance(value, bool) and kind is not bool) or not isinstance(value, kind):
            raise CampaignError(f"slurm.{key} = {value!r}: must be a {kind.__name__}")
        if key == "walltime" and not _WALLTIME.match(value):
            raise CampaignError(f"slurm.walltime = {value!r}: must be Slurm time like \"02:00:00\" or \"1-12:00:00\"")
        elif key == "max_parallel" and value < 1:
            raise CampaignError(f"slurm.max_parallel = {value}: must be at least 1")
        elif key in ("nodes", "ranks_per_node", "walltime_warning"):
            high = {"nodes": MAX_NODES, "ranks_per_node": MAX_RANKS_PER_NODE,
                    "walltime_warning": MAX_SIGNAL_SECONDS}[key]
            if not 1 <= value <= high:
                raise CampaignError(f"slurm.{key} = {value}: allowed range is [1, {high}]")
        elif key == "extra_directives":
            for item in value:
                if not isinstance(item, str) or not _DIRECTIVE.match(item):
                    raise CampaignError(f"slurm.extra_directives item {item!r}: must look like \"--key=value\"")
        elif key == "setup":
            for item in value:
                if not isinstance(item, str) or "\n" in item:
                    raise CampaignError(f"slurm.setup item {item!r}: must be one line of shell (e.g. module load)")
        elif kind is str and not PLAIN_TOKEN.match(value):
            raise CampaignError(f"slurm.{key} = {value!r}: only letters, digits and _ . , : = @ % + / - allowed")
        checked[key] = value
    walltime = walltime_seconds(checked.get("walltime", DEFAULT_WALLTIME))
    if walltime > 0 and walltime_warning(checked) >= walltime:  # 0: no time limit, no warning
        raise CampaignError(f"slurm.walltime_warning = {walltime_warning(checked)}: must be shorter than "
                            f"slurm.walltime ({walltime} s)")
    return checked


def with_slurm(campaign: Campaign, **values: Any) -> Campaign:
    """The campaign with [slurm] keys set (the command line's --nodes), checked as if the file had them."""
    slurm = validate_slurm_table({**campaign.slurm, **values})
    if campaign.statepoints:
        job_layout(slurm, campaign.max_ranks, campaign.launcher)
    return dataclasses.replace(campaign, slurm=slurm)


def _base_data(data: dict, source_dir: Path) -> dict:
    """The base config's tables; a base file's relative paths come resolved against its own folder (inline
    tables and swept values are relative to the campaign file: from_dict's base_dir)."""
    base = data.get("base", {})
    if isinstance(base, str):
        path = (source_dir / base).resolve()
        loaded = load(path)  # validate it with the config's own messages, and resolve its paths
        tables = read_toml(path)
        if loaded.physics.patch.initial_state is not None:
            tables["patch"]["initial_state"] = loaded.physics.patch.initial_state
        return tables
    if not isinstance(base, dict):
        raise CampaignError(f"base = {base!r}: must be a config file path or inline tables [base.patch] ...")
    return json.loads(json.dumps(base))  # a deep copy


def from_mapping(data: dict, source: Path | None = None, directory: Path | None = None,
                 check_plans: bool = True) -> Campaign:
    """Validate a parsed campaign file and expand it; every statepoint's config is validated here, before any run,
    and (check_plans) its run plan built (the PPPM choice, seconds for a large patch; a reader of records that runs
    nothing may skip it)."""
    if not isinstance(data, dict):
        raise CampaignError("a campaign must be a table")
    for key in data:
        if key not in CAMPAIGN_KEYS:
            raise CampaignError(f"unknown top-level key {key!r}: allowed are {', '.join(CAMPAIGN_KEYS)}")
    source_dir = source.parent if source is not None else Path.cwd()
    meta = data.get("campaign", {})
    if not isinstance(meta, dict):
        raise CampaignError("[campaign] must be a table")
    for key in meta:
        if key not in ("name", "directory"):
            raise CampaignError(f"unknown key campaign.{key}: allowed are name, directory")
    name = meta.get("name", source.stem if source is not None else "campaign")
    if not isinstance(name, str) or not name:
        raise CampaignError(f"campaign.name = {name!r}: must be a non-empty string")
    if directory is None:
        dir_value = meta.get("directory", name)
        if not isinstance(dir_value, str) or not dir_value:
            raise CampaignError(f"campaign.directory = {dir_value!r}: must be a path")
        directory = source_dir / dir_value
    slurm = data.get("slurm", {})
    if not isinstance(slurm, dict):
        raise CampaignError("[slurm] must be a table")
    try:
        base = _base_data(data, source_dir)
    except ConfigError as err:
        raise CampaignError(f"base: {err}") from None
    combos = expand(data.get("sweep", {}))
    statepoints = []
    for index, values in enumerate(combos):
        run_data = json.loads(json.dumps(base))
        for key, value in values.items():
            _set_key(run_data, key, value, "sweep")
        if "size_m" in run_data.get("patch", {}) and "patch.size_lambda" in values:
            del run_data["patch"]["size_m"]  # a swept size in Toomre wavelengths replaces a base size in m
        try:
            config = from_dict(run_data, base_dir=source_dir)
        except ConfigError as err:
            swept = ", ".join(f"{key} = {value!r}" for key, value in values.items()) or "the base config"
            raise CampaignError(f"statepoint {index} ({swept}): {err}") from None
        if check_plans:
            _check_plan(config, index, values)
        statepoints.append(Statepoint(index, config, values))
    ids = {}
    for sp in statepoints:
        if sp.id in ids:
            raise CampaignError(f"statepoints {ids[sp.id]} and {sp.index} have the same physics "
                                f"({sp.values} vs {statepoints[ids[sp.id]].values}): a sweep value has no effect")
        ids[sp.id] = sp.index
    sweep_keys = tuple(dict.fromkeys(key for combo in combos for key in combo))
    campaign = Campaign(name=name, source=source, directory=Path(directory).resolve(),
                        statepoints=tuple(statepoints), sweep_keys=sweep_keys, slurm={})
    return with_slurm(campaign, **slurm)


def load_campaign(path: str | Path, directory: str | Path | None = None, check_plans: bool = True) -> Campaign:
    """Read, validate and expand a campaign file (CampaignError naming the key on any problem; check_plans: see
    from_mapping)."""
    path = Path(path).resolve()
    data = read_toml(path, what="campaign file", error=CampaignError)
    return from_mapping(data, source=path, directory=None if directory is None else Path(directory),
                        check_plans=check_plans)
