"""One home for loading a trained policy: the checkpoint read once and hashed once (``runs.read_checkpoint``), the
config it was trained with laid over the user's (``POLICY_GROUPS``), its environment, and the rsl-rl runner with
its weights, after the signature check. ``robonaldo eval``, ``play`` and ``export`` open a policy with
``open_policy``; train's ``resume`` and ``init_from`` load the same read into their runner."""

from __future__ import annotations

import contextlib
import io
from dataclasses import dataclass
from pathlib import Path
from typing import Callable, Optional

from robonaldo.core.config import POLICY_GROUPS, Config, TermCfg
from robonaldo.learn.train import RoboNaldoRunner, train_cfg_dict
from robonaldo.lineage import runs


class PolicyConfigError(runs.CheckpointMismatch):
    """A checkpoint that does not record the config its policy needs (a one-line error wherever a mismatch is)."""


def checkpoint_config(ckpt: Path, cfg: Config, infos: Optional[dict] = None) -> Config:
    """The user's config with the checkpoint's ``POLICY_GROUPS`` (what the policy was trained on); the regime,
    episodes, seeds and domain randomization stay the user's. ``infos``: the checkpoint's, when already read."""
    from omegaconf import OmegaConf

    if infos is None:
        if not Path(ckpt).exists():
            raise PolicyConfigError(f"checkpoint {ckpt} does not exist")
        infos = runs.load_infos(ckpt)
    saved = infos.get("config")
    if saved is None:
        raise PolicyConfigError(f"{ckpt} carries no config; it was not written by robonaldo train")
    missing = [g for g in POLICY_GROUPS if g not in saved]
    if missing:
        raise PolicyConfigError(f"{ckpt} records no {missing} config (written by an older robonaldo); retrain it")
    node = OmegaConf.structured(cfg)
    for g in POLICY_GROUPS:  # replaced whole: a table keeps exactly the checkpoint's terms
        if isinstance(getattr(cfg, g), dict):  # a term table (termination)
            node[g] = {k: OmegaConf.merge(OmegaConf.structured(TermCfg), v) for k, v in saved[g].items()}
        else:
            node[g] = OmegaConf.merge(OmegaConf.structured(type(getattr(cfg, g))), saved[g])
    return OmegaConf.to_object(node)


def build_runner(env, cfg: Config, data: dict, path: Path, log_dir: Optional[str] = None) -> RoboNaldoRunner:
    """The rsl-rl runner of a checkpoint's ``data`` (one read), after checking its signature against ``env``."""
    runs.check_compatible(data.get("infos"), runs.checkpoint_signature(cfg, env), path)
    with contextlib.redirect_stdout(io.StringIO()):  # rsl-rl prints the networks
        runner = RoboNaldoRunner(env, train_cfg_dict(cfg), log_dir=log_dir, device=cfg.device)
    runner.load_data(data, path)
    return runner


@dataclass
class TrainedPolicy:
    cfg: Config          # the user's config with the checkpoint's policy groups
    checkpoint: Path
    sha256: str          # of the one read
    infos: dict          # signature, config, lineage, progress
    env: object          # the SoccerEnv the runner acts in (close it: ``close``)
    runner: RoboNaldoRunner

    def inference(self):
        """The deterministic policy (the Gaussian mean) on the config's device."""
        return self.runner.get_inference_policy(self.cfg.device)

    def close(self) -> None:
        self.env.close()


def open_policy(cfg: Config, ckpt: Path, *, num_envs: int, device: Optional[str] = None, evaluation: bool = True,
                adjust: Callable[[Config], Config] = lambda c: c) -> TrainedPolicy:
    """``ckpt`` read and hashed once, its config laid over ``cfg`` (then ``adjust``ed: eval seeds, the alive rule),
    ``num_envs`` worlds of it built and its runner loaded."""
    from robonaldo.task.env import SoccerEnv

    read = runs.read_checkpoint(Path(ckpt))
    cfg = adjust(checkpoint_config(ckpt, cfg, read.data.get("infos") or {}))
    env = SoccerEnv(cfg, num_envs=num_envs, device=device or cfg.device, evaluation=evaluation)
    try:
        runner = build_runner(env, cfg, read.data, Path(ckpt))
    except BaseException:
        env.close()
        raise
    return TrainedPolicy(cfg, Path(ckpt), read.sha256, read.data.get("infos") or {}, env, runner)
