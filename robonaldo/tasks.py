"""Task functions behind the Hydra-dispatched commands (module level so launchers can pickle them)."""

from __future__ import annotations

import logging
import sys
from pathlib import Path
from typing import Optional

from omegaconf import DictConfig

from robonaldo.config import Config, UnknownConfigKeyError, to_object

log = logging.getLogger(__name__)


def _typed(cfg: DictConfig) -> Config:
    try:
        return to_object(cfg)
    except UnknownConfigKeyError as e:
        print(f"Config error: {e.args[0]}", file=sys.stderr)
        raise SystemExit(1) from None


def _run_dir() -> Path:
    from hydra.core.hydra_config import HydraConfig

    return Path(HydraConfig.get().runtime.output_dir)


def compose_config(overrides: list[str]) -> Config:
    """Compose without a run dir (for commands that only read the config)."""
    from hydra import compose, initialize_config_module

    from robonaldo.cli import config_groups, quote_numeric_group_choices

    with initialize_config_module(config_module="robonaldo.conf", version_base="1.3"):
        cfg = compose("config", overrides=quote_numeric_group_choices(overrides, config_groups()))
    return _typed(cfg)


def write_scene(cfg: Config, out: Optional[Path]) -> dict:
    from robonaldo.scene import build_scene

    scene = build_scene(cfg.robot, cfg.scene, cfg.sim)
    if out is not None:
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(scene.spec.to_xml())
    return scene.summary()


def bench_task(cfg: DictConfig) -> None:
    from robonaldo.bench import run_bench

    run_bench(_typed(cfg), _run_dir())


def train_task(cfg: DictConfig) -> None:
    from robonaldo.train import CheckpointMismatch, train

    typed = _typed(cfg)
    try:
        path = train(typed, _run_dir())
    except (CheckpointMismatch, FileNotFoundError) as e:
        print(f"robonaldo train: {e}", file=sys.stderr)
        raise SystemExit(1) from None
    print(f"final checkpoint: {path}")


def eval_task(cfg: DictConfig) -> None:
    from robonaldo.evaluation import EvalError, run_eval
    from robonaldo.motion.format import MotionFormatError
    from robonaldo.train import CheckpointMismatch

    typed = _typed(cfg)
    try:
        run_eval(typed, _run_dir())
    except (EvalError, CheckpointMismatch, MotionFormatError) as e:
        print(f"robonaldo eval: {e}", file=sys.stderr)
        raise SystemExit(1) from None
