"""The Hydra job functions behind ``robonaldo train``, ``eval`` and ``bench``: each gets the composed config
of one run (module level, so that launchers can pickle them), validates it and runs in Hydra's run dir."""

from __future__ import annotations

import sys
from pathlib import Path

from omegaconf import DictConfig

from robonaldo.compose import ConfigError, validate
from robonaldo.config import Config


def typed(cfg: DictConfig) -> Config:
    """The validated config; an invalid one exits 1 with the offending key."""
    try:
        return validate(cfg)
    except ConfigError as e:
        print(f"Config error: {e}", file=sys.stderr)
        raise SystemExit(1) from None


def run_dir() -> Path:
    from hydra.core.hydra_config import HydraConfig

    return Path(HydraConfig.get().runtime.output_dir)


def bench_job(cfg: DictConfig) -> None:
    from robonaldo.bench import run_bench
    from robonaldo.features import InvalidCombination, NotImplementedFeature
    from robonaldo.physics import BackendUnavailable

    config = typed(cfg)
    try:
        run_bench(config, run_dir())
    except (BackendUnavailable, InvalidCombination, NotImplementedFeature) as e:
        print(f"robonaldo bench: {e}", file=sys.stderr)
        raise SystemExit(1) from None


def train_job(cfg: DictConfig) -> None:
    from robonaldo.features import InvalidCombination, NotImplementedFeature
    from robonaldo.physics import BackendUnavailable
    from robonaldo.runs import CheckpointMismatch, LineageError, UnsafeCheckpoint
    from robonaldo.train import train

    config = typed(cfg)
    try:
        train(config, run_dir())
    except (BackendUnavailable, CheckpointMismatch, InvalidCombination, LineageError, NotImplementedFeature, UnsafeCheckpoint) as e:
        print(f"robonaldo train: {e}", file=sys.stderr)
        raise SystemExit(1) from None


def eval_job(cfg: DictConfig) -> None:
    from robonaldo.evaluation import EvalError, run_eval
    from robonaldo.features import InvalidCombination, NotImplementedFeature
    from robonaldo.motion.format import MotionFormatError
    from robonaldo.physics import BackendUnavailable
    from robonaldo.runs import CheckpointMismatch, LineageError, UnsafeCheckpoint

    config = typed(cfg)
    try:
        run_eval(config, run_dir())
    except (BackendUnavailable, EvalError, CheckpointMismatch, InvalidCombination, LineageError, MotionFormatError, NotImplementedFeature,
            UnsafeCheckpoint) as e:
        print(f"robonaldo eval: {e}", file=sys.stderr)
        raise SystemExit(1) from None
