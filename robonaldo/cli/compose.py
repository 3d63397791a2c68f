"""Config composition, the ground floor under every command: Hydra's ``compose`` of the packaged ``conf/``
with numeric group options quoted (``stage=3`` -> ``stage="3"``), then validation to the typed ``Config``.

Only the CLI layer (``cli.py``, ``hydra_jobs.py``) composes; library modules take explicit values.
"""

from __future__ import annotations

from importlib import resources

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
    """The composed (untyped) config of ``overrides``, without a run dir."""
    from hydra import compose, initialize_config_module

    with initialize_config_module(config_module=CONFIG_MODULE, version_base="1.3"):
        return compose("config", overrides=quote_numeric_group_choices(overrides, config_groups()))


def compose_config(overrides: list[str]) -> Config:
    """The typed config of ``overrides`` (for commands that only read the config)."""
    return validate(compose_dict(overrides))
