"""Config composition, the ground floor under every command: Hydra's ``compose`` of the packaged ``conf/``
with numeric group options quoted (``stage=3`` -> ``stage="3"``), then validation to the typed ``Config``.

Only the CLI layer (``cli.py``, ``hydra_jobs.py``) composes; library modules take explicit values.
"""

from __future__ import annotations

import math
from importlib import resources
from typing import Callable

from omegaconf import DictConfig

from robonaldo.core.config import Config, UnknownConfigKeyError, to_object, value_problems

CONFIG_MODULE = "robonaldo.conf"


class ConfigError(ValueError):
    """A composed config does not validate against the schema (unknown key, missing value)."""


def config_groups() -> set[str]:
    """Names of the config groups (sub-directories of the packaged conf/)."""
    root = resources.files(CONFIG_MODULE)
    return {p.name for p in root.iterdir() if p.is_dir() and not p.name.startswith("_")}


def _is_number(text: str) -> bool:
    return text.strip().lstrip("-").replace(".", "", 1).isdigit()


def quote_numeric_group_choices(overrides: list[str], groups: set[str]) -> list[str]:
    """``stage=3`` -> ``stage="3"`` (Hydra rejects a bare number as a group option)."""
    out = []
    for ov in overrides:
        key, sep, value = ov.partition("=")
        if sep and key.lstrip("+~") in groups and value:
            parts = value.split(",")
            if any(_is_number(p) for p in parts):
                ov = f"{key}=" + ",".join(f'"{p}"' if _is_number(p) else p for p in parts)
        out.append(ov)
    return out


def validate(cfg: DictConfig) -> Config:
    """The typed ``Config`` of a composed config; ``ConfigError`` names the offending key."""
    try:
        typed = to_object(cfg)
    except UnknownConfigKeyError as e:
        raise ConfigError(e.args[0]) from None
    problems = value_problems(typed)
    if problems:
        raise ConfigError("; ".join(problems))
    return typed


def compose_dict(overrides: list[str]) -> DictConfig:
    """The composed (untyped) config of ``overrides``, without a run dir (inside a Hydra job too)."""
    from hydra import compose, initialize_config_module
    from hydra.core.global_hydra import GlobalHydra

    overrides = quote_numeric_group_choices(overrides, config_groups())
    if GlobalHydra.instance().is_initialized():   # a job of the CLI's Hydra app: the same packaged conf/
        return compose("config", overrides=overrides)
    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        return compose("config", overrides=overrides)


def compose_config(overrides: list[str]) -> Config:
    """The typed config of ``overrides`` (for commands that only read the config)."""
    return validate(compose_dict(overrides))


def stage_terminations(overrides: list[str], composed: Config) -> Callable[[int], dict]:
    """conf/'s terminations by which eval and play judge a checkpoint of stage N (``eval.terminations``): those of
    the stage the command names (``stage=2`` judges a Stage-1 policy by Stage 2's), else those of the checkpoint's
    own stage, composed with the command's other ``overrides`` (``composed`` is their config)."""
    if any(o.partition("=")[0].lstrip("+~") == "stage" for o in overrides):
        return lambda _stage: dict(composed.termination)
    by_stage = {composed.stage.id: dict(composed.termination)}

    def for_stage(stage: int) -> dict:
        if stage not in by_stage:
            by_stage[stage] = dict(compose_config([*overrides, f"stage={stage}"]).termination)
        return dict(by_stage[stage])
    return for_stage


# How and where a run computes, not what it learns: left out of ``paper_deviations`` (the number of worlds is the
# run's scale, which the lineage and the report's scale footnote give).
NOT_TRAINED = ("seed", "device", "logger", "checkpoint", "resume", "init_from", "train", "scale", "eval", "play",
               "bench", "report", "deploy", "experiment", "regime", "env.num_envs", "env.paper_num_envs",
               "env.mib_per_world", "env.max_qvel", "sim.backend", "sim.nthread", "sim.torch_threads", "sim.warp",
               "motion.name", "motion.file")


def _same(a: object, b: object) -> bool:
    if isinstance(a, (int, float)) and isinstance(b, (int, float)) and not isinstance(a, bool):
        return math.isclose(a, b, rel_tol=1e-12, abs_tol=0.0)
    return a == b


def _plain(node: object) -> object:
    from omegaconf import OmegaConf

    return OmegaConf.to_container(node, resolve=True, enum_to_str=True) if OmegaConf.is_config(node) else node


def _diff(saved: object, default: object, key: str, out: dict) -> None:
    """``out[key] = {"value", "default"}`` for each leaf of ``default`` (a composed node) that ``saved`` sets
    otherwise. In a table (a plain dict node: reward terms, DR events, joint poses) an entry only one side has is a
    difference (value or default None); a schema field only one side has is another version's, and skipped."""
    from omegaconf import DictConfig, OmegaConf

    if key in NOT_TRAINED:
        return
    if not isinstance(default, DictConfig) or not isinstance(saved, dict):
        if not isinstance(default, DictConfig) and _same(saved, _plain(default)):
            return
        out[key] = {"value": saved, "default": _plain(default)}
        return
    table = OmegaConf.get_type(default) is dict
    for name in sorted(set(default) | (set(saved) if table else set())):
        sub = f"{key}.{name}" if key else str(name)
        if name in default and name in saved:
            _diff(saved[name], default[name], sub, out)
        elif table:
            out[sub] = {"value": saved.get(name), "default": _plain(default.get(name))}


def paper_deviations(saved: dict) -> dict[str, dict]:
    """What a training config (a checkpoint's ``infos["config"]``) sets otherwise than the packaged defaults of its
    stage, method, ablation and motion, which hold the paper's values (``conf/``): ``{dotted key: {"value",
    "default"}}``, compute settings (``NOT_TRAINED``) left out."""
    identity = [f"stage={saved['stage']['id']}", f"method={saved['method']['name']}",
                f"ablation={saved['ablation']['name']}"]
    try:
        default = compose_dict([*identity, f"motion={saved['motion']['name']}"])
    except Exception:  # noqa: BLE001 - a motion of the user's (motion.file=...) has no group option: the default's
        default = compose_dict(identity)
    out: dict[str, dict] = {}
    _diff(saved, default, "", out)
    return out
