"""``robonaldo train``: rsl-rl PPO on ``SoccerEnv`` with the paper's settings, checkpoints, resume and
stage-to-stage initialisation (paper Sec. "Curriculum Design": each stage starts from the previous one)."""

from __future__ import annotations

import contextlib
import io
import json
import os
import signal
import time
from dataclasses import asdict
from pathlib import Path

import torch
import yaml

from robonaldo.config import Config

class CheckpointMismatch(RuntimeError):
    pass


def train_cfg_dict(cfg: Config, run_dir: Path) -> dict:
    p = cfg.method.ppo
    logger = {"wandb": {"class_name": "WandbLogWriter", "project_name": cfg.train.experiment},
              "tensorboard": "tensorboard", "none": "tensorboard"}[cfg.logger.value]
    return {
        "num_steps_per_env": p.num_steps_per_env, "save_interval": cfg.train.save_interval,
        "obs_groups": {"actor": ["actor"], "critic": ["critic"]}, "logger": logger, "check_for_nan": True,
        "algorithm": {"class_name": "PPO", "clip_param": p.clip_param, "entropy_coef": p.entropy_coef,
                      "value_loss_coef": p.value_loss_coef, "use_clipped_value_loss": p.use_clipped_value_loss,
                      "num_learning_epochs": p.num_learning_epochs, "num_mini_batches": p.num_mini_batches,
                      "learning_rate": p.learning_rate, "schedule": p.schedule, "desired_kl": p.desired_kl,
                      "gamma": p.gamma, "lam": p.lam, "max_grad_norm": p.max_grad_norm},
        "actor": {"class_name": "MLPModel", "hidden_dims": list(p.actor_hidden_dims), "activation": p.activation,
                  "obs_normalization": p.obs_normalization,
                  "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": p.init_noise_std}},
        "critic": {"class_name": "MLPModel", "hidden_dims": list(p.critic_hidden_dims), "activation": p.activation,
                   "obs_normalization": p.obs_normalization},
    }


def checkpoint_signature(cfg: Config, env) -> dict:
    return {"actor_obs": int(env.get_observations()["actor"].shape[-1]),
            "critic_obs": int(env.get_observations()["critic"].shape[-1]), "num_actions": env.num_actions,
            "robot": cfg.robot.name, "motion": cfg.motion.name, "hidden": list(cfg.method.ppo.actor_hidden_dims),
            "method": cfg.method.name}


def check_compatible(infos: dict | None, signature: dict, path: Path) -> None:
    saved = (infos or {}).get("signature")
    if saved is None:
        raise CheckpointMismatch(f"{path} carries no RoboNaldo config signature; it was not written by robonaldo train")
    diff = {k: (saved.get(k), v) for k, v in signature.items() if saved.get(k) != v}
    if diff:
        lines = ", ".join(f"{k}: checkpoint {a!r} vs config {b!r}" for k, (a, b) in diff.items())
        raise CheckpointMismatch(f"{path} was trained with another config ({lines}); "
                                 "use a checkpoint of this config or change the overrides")


def latest_checkpoint(root: Path, stage: int | None = None, experiment: str | None = None) -> Path | None:
    """Newest model_*.pt under ``root`` (outputs/train), optionally of a given stage/experiment."""
    found = []
    for ckpt in root.glob("*/*/model_*.pt"):
        meta = ckpt.parent / "run.json"
        if meta.exists():
            info = json.loads(meta.read_text())
            if stage is not None and info.get("stage") != stage:
                continue
            if experiment is not None and info.get("experiment") != experiment:
                continue
        elif stage is not None:
            continue
        found.append((ckpt.stat().st_mtime, int(ckpt.stem.split("_")[1]), ckpt))
    return max(found)[2] if found else None


class Interrupted(Exception):
    pass


def train(cfg: Config, run_dir: Path) -> Path:
    """Train one stage; returns the final checkpoint path."""
    from rsl_rl.runners import OnPolicyRunner

    from robonaldo.env import SoccerEnv

    os.environ.setdefault("WANDB_MODE", "offline")
    os.environ.setdefault("WANDB_DIR", str(run_dir))
    torch.manual_seed(cfg.seed)
    env = SoccerEnv(cfg, device=cfg.device)
    (run_dir / "reward_weights.txt").write_text(env.rewards.table() + "\n")
    (run_dir / "active_terms.json").write_text(json.dumps(env.active_terms(), indent=1))
    train_root = run_dir.parent.parent
    tcfg = train_cfg_dict(cfg, run_dir)
    log_dir = str(run_dir)  # rsl-rl saves checkpoints only with a log dir; logger=none writes TensorBoard only
    runner = OnPolicyRunner(env, tcfg, log_dir=log_dir, device=cfg.device)
    signature = checkpoint_signature(cfg, env)
    infos = {"signature": signature, "config": asdict_safe(cfg)}

    if cfg.resume:
        ckpt = Path(cfg.checkpoint) if cfg.checkpoint else latest_checkpoint(train_root, cfg.stage.id,
                                                                             cfg.train.experiment)
        if ckpt is None:
            raise FileNotFoundError(f"resume=true but no checkpoint of stage {cfg.stage.id} under {train_root}")
        check_compatible(torch.load(ckpt, weights_only=False).get("infos"), signature, ckpt)
        runner.load(str(ckpt))
        runner.current_learning_iteration += 1
        print(f"resumed from {ckpt} at iteration {runner.current_learning_iteration}")
    elif cfg.stage.init_from_stage is not None or cfg.init_from:
        ckpt = Path(cfg.init_from) if cfg.init_from else latest_checkpoint(train_root, cfg.stage.init_from_stage,
                                                                           cfg.train.experiment)
        if ckpt is None:
            raise FileNotFoundError(f"stage {cfg.stage.id} starts from a stage-{cfg.stage.init_from_stage} checkpoint, "
                                    f"but none was found under {train_root}; train stage={cfg.stage.init_from_stage} "
                                    "first or pass init_from=PATH")
        check_compatible(torch.load(ckpt, weights_only=False).get("infos"), signature, ckpt)
        runner.load(str(ckpt), load_cfg={"actor": True, "critic": True, "optimizer": False, "iteration": False},
                    strict=True)
        print(f"initialised from {ckpt}")
    # written only now, so this run's own dir never passes for the checkpoint it starts from
    (run_dir / "run.json").write_text(json.dumps({"stage": cfg.stage.id, "experiment": cfg.train.experiment,
                                                  "seed": cfg.seed}))
    (run_dir / "init.json").write_text(json.dumps({"resume": cfg.resume, "init_from": str(cfg.init_from)}))

    _concise_logging(runner, env, cfg)
    remaining = cfg.train.max_iterations - runner.current_learning_iteration
    original_save = runner.save
    runner.save = lambda path, infos_=None: original_save(path, infos)  # every checkpoint records the config

    def on_signal(signum, frame):
        raise Interrupted(signal.Signals(signum).name)

    old = {s: signal.signal(s, on_signal) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        runner.learn(max(remaining, 0), init_at_random_ep_len=not cfg.resume)  # a resumed run keeps its pace
    except Interrupted as e:
        path = run_dir / f"model_{runner.current_learning_iteration}.pt"
        original_save(str(path), infos)
        print(f"{e}: saved {path}; continue with resume=true")
        raise SystemExit(130) from None
    finally:
        for s, h in old.items():
            signal.signal(s, h)
        env.close()
    return run_dir / f"model_{runner.current_learning_iteration}.pt"


def asdict_safe(cfg: Config) -> dict:
    from omegaconf import OmegaConf

    return OmegaConf.to_container(OmegaConf.structured(cfg), enum_to_str=True)


def _concise_logging(runner, env, cfg: Config) -> None:
    """One progress line per iteration (rsl-rl's block goes to the run's log file only)."""
    logger = runner.logger
    original = logger.log
    start = time.time()
    steps_per_it = env.num_envs * cfg.method.ppo.num_steps_per_env
    history = []

    def log(**kw):
        buf = io.StringIO()
        ep = list(logger.ep_extras)
        with contextlib.redirect_stdout(buf):
            original(**kw)
        it, total = kw["it"], kw["total_it"]
        dt = kw["collect_time"] + kw["learn_time"]
        mean = lambda key: float(torch.stack([torch.as_tensor(e[key], dtype=torch.float) for e in ep if key in e]).mean()) \
            if any(key in e for e in ep) else float("nan")  # noqa: E731
        tracking = sum(mean(f"/Episode_Reward/{t.name}") for t in env.rewards.terms if t.group == "motion")
        ep_len = float(torch.tensor(list(logger.lenbuffer)).mean()) if logger.lenbuffer else float("nan")
        left = (time.time() - start) / max(it - kw["start_it"] + 1, 1) * (total - it - 1)
        row = {"iteration": it, "env_steps_per_s": steps_per_it / dt, "mean_episode_length": ep_len,
               "tracking_reward": tracking, "contact_rate": mean("/Metrics/contact_rate"),
               "action_std": float(kw["action_std"].detach().mean())}
        history.append(row)
        fmt = lambda x, spec: "-" if x != x else format(x, spec)  # noqa: E731  (nan: no episode ended yet)
        print(f"it {it + 1}/{total} | {row['env_steps_per_s']:,.0f} env steps/s | ep len {fmt(ep_len, '.1f')} | "
              f"tracking {fmt(tracking, '.3f')} | contact {fmt(row['contact_rate'], '.2f')} | "
              f"left {left / 60:.1f} min", flush=True)
        if logger.log_dir:
            with open(Path(logger.log_dir) / "progress.jsonl", "a") as f:
                f.write(json.dumps(row) + "\n")

    logger.log = log
