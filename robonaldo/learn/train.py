"""``robonaldo train``: rsl-rl PPO on ``SoccerEnv`` with the paper's settings, checkpoints, resume and
stage-to-stage initialisation (paper Sec. "Curriculum Design": each stage starts from the previous one).

Under ``torchrun --nproc_per_node=N`` (WORLD_SIZE, RANK, LOCAL_RANK) every rank steps its own ``env.num_envs``
worlds with seed ``seed + rank`` on ``cuda:LOCAL_RANK`` and rsl-rl averages the gradients; rank 0 alone writes
the run (checkpoints, logs, run.json).

The parent of a stage, the run a ``resume=true`` continues and the record every run and checkpoint carries
are ``robonaldo.lineage.runs``'s; this module only trains.
"""

from __future__ import annotations

import contextlib
import dataclasses
import io
import math
import os
import signal
import time
from pathlib import Path
from typing import Optional

import torch
from rsl_rl.runners import OnPolicyRunner
from rsl_rl.utils.logger import Logger

from robonaldo.core import jsonio, threads
from robonaldo.lineage import runs
from robonaldo.core.config import Config
from robonaldo.core.threads import resolve as thread_count
from robonaldo.task.implemented import require_implemented


def distributed() -> tuple[int, int, int]:
    """(world size, global rank, local rank) from torchrun's environment; (1, 0, 0) without it."""
    size = int(os.getenv("WORLD_SIZE", "1"))
    return (size, int(os.getenv("RANK", "0")), int(os.getenv("LOCAL_RANK", "0"))) if size > 1 else (1, 0, 0)


def follower_overrides() -> list[str]:
    """Hydra overrides of a rank other than 0: no run dir, config copy or log of its own (rank 0 writes them)."""
    size, rank, _ = distributed()
    if size == 1 or rank == 0:
        return []
    import tempfile

    return ["hydra.output_subdir=null", "hydra/job_logging=disabled", "hydra/hydra_logging=disabled",
            f"hydra.run.dir={tempfile.gettempdir()}/robonaldo-rank{rank}"]


def train_cfg_dict(cfg: Config) -> dict:
    """rsl-rl's train config of the method's PPO settings (``method.ppo``; AMP: ``method.amp``)."""
    p = cfg.method.ppo
    logger = {"wandb": {"class_name": "WandbLogWriter", "project_name": cfg.train.experiment},
              "tensorboard": "tensorboard", "none": "tensorboard"}[cfg.logger.value]
    # a recurrent actor-critic (PAiD's LSTM) is rsl-rl's RNNModel: the cells, then the MLP
    model = {"class_name": "MLPModel"} if p.rnn is None else {
        "class_name": "RNNModel", "rnn_type": p.rnn.type, "rnn_hidden_dim": p.rnn.hidden_dim,
        "rnn_num_layers": p.rnn.num_layers}
    algorithm = {"class_name": "PPO"}
    if cfg.method.amp is not None:   # AMP on rsl-rl's PPO (robonaldo.learn.amp); its style reward is x dt as the task's
        a = cfg.method.amp
        algorithm = {"class_name": "robonaldo.learn.amp:AMPPPO", "amp_cfg": {
            "task_weight": a.task_weight, "style_weight": a.style_weight, "grad_penalty": a.grad_penalty,
            "hidden_dims": list(a.hidden_dims), "learning_rate": a.learning_rate, "weight_decay": a.weight_decay,
            "replay_size": a.replay_size, "obs_normalization": a.obs_normalization,
            "reward_dt": cfg.sim.timestep * cfg.sim.decimation if cfg.reward.scale_by_dt else 1.0}}
    return {
        "num_steps_per_env": p.num_steps_per_env, "save_interval": cfg.train.save_interval,
        "obs_groups": {"actor": ["actor"], "critic": ["critic"]}, "logger": logger, "check_for_nan": True,
        "algorithm": {**algorithm, "clip_param": p.clip_param, "entropy_coef": p.entropy_coef,
                      "value_loss_coef": p.value_loss_coef, "use_clipped_value_loss": p.use_clipped_value_loss,
                      "num_learning_epochs": p.num_learning_epochs, "num_mini_batches": p.num_mini_batches,
                      "learning_rate": p.learning_rate, "schedule": p.schedule, "desired_kl": p.desired_kl,
                      "gamma": p.gamma, "lam": p.lam, "max_grad_norm": p.max_grad_norm},
        "actor": {**model, "hidden_dims": list(p.actor_hidden_dims), "activation": p.activation,
                  "obs_normalization": p.obs_normalization,
                  "distribution_cfg": {"class_name": "GaussianDistribution", "init_std": p.init_noise_std}},
        "critic": {**model, "hidden_dims": list(p.critic_hidden_dims), "activation": p.activation,
                   "obs_normalization": p.obs_normalization},
    }


LOG_FILE = "train.log"      # Hydra's job log of the run: rsl-rl's detailed blocks and the network go there too
ETA_WINDOW = 20             # iterations: the ETA is the median iteration time of the latest ones x iterations left


class ProgressLogger(Logger):
    """rsl-rl's logger, printing one progress line per iteration; rsl-rl's own block goes to
    ``<run dir>/train.log`` and each line's numbers to ``<run dir>/progress.jsonl`` (rank 0 only; env steps count
    all ranks)."""

    def __init__(self, *args, tracking_terms: list[str], steps_per_iteration: int, max_episode_length: int,
                 **kwargs):
        super().__init__(*args, **kwargs)
        self.prior = runs.NO_PROGRESS   # what earlier pieces of this training did (runs.prior_progress, set by train)
        self.first, self.started = 0, runs.now()  # this piece's first iteration and start (set by train)
        self.deviations: Optional[dict] = None   # what this piece's config sets otherwise than conf/ (None: not recorded)
        self.tracking_keys = [f"Episode_Reward/{name}" for name in tracking_terms]
        self.kl_means: list[torch.Tensor] = []   # filled by the runner during the update
        self.steps_per_iteration = steps_per_iteration
        self.max_episode_length = max_episode_length
        self.history: list[dict] = []
        self.iteration_s: list[float] = []
        self.start = time.time()

    def init_logging_writer(self) -> None:
        super().init_logging_writer()
        self.start = time.time()

    def log(self, **kw) -> None:
        episodes = list(self.ep_extras)  # rsl-rl clears them
        block = io.StringIO()
        with contextlib.redirect_stdout(block):
            super().log(**kw)
        if self.disable_logs:   # a rank other than 0 under torchrun: rank 0 reports
            return
        it, total = kw["it"], kw["total_it"]

        def mean(key: str) -> float:  # nan: no episode ended yet
            values = [torch.as_tensor(e[key], dtype=torch.float) for e in episodes if key in e]
            return float(torch.stack(values).mean()) if values else math.nan

        tracking = sum(mean(key) for key in self.tracking_keys)
        ep_len = float(torch.tensor(list(self.lenbuffer)).mean()) if self.lenbuffer else math.nan
        self.iteration_s.append(kw["collect_time"] + kw["learn_time"])
        recent = sorted(self.iteration_s[-ETA_WINDOW:])
        left = recent[len(recent) // 2] * (total - it - 1)
        kl = float(torch.stack(self.kl_means).mean()) if self.kl_means else math.nan
        self.kl_means.clear()
        losses = {f"loss_{k}": float(v) for k, v in kw["loss_dict"].items()}
        keys = sorted({k for e in episodes for k in e})
        terms = {k.removeprefix("Episode_Reward/"): mean(k) for k in keys if k.startswith("Episode_Reward/")}
        # episodes each termination ended in this iteration (instability included)
        ended = {k.removeprefix("Terminations/"): int(sum(float(e[k].sum()) for e in episodes if k in e))
                 for k in keys if k.startswith("Terminations/")}
        # the adaptive start-frame sampler (motion.sampling=adaptive only): entropy / ln B, top-1 prob., top-1 bin / B
        sampling = {f"motion/{k.removeprefix('Motion/')}": mean(k) for k in keys if k.startswith("Motion/")}
        row = {"iteration": it, "env_steps_per_s": self.steps_per_iteration / (kw["collect_time"] + kw["learn_time"]),
               "mean_episode_length": ep_len, "tracking_reward": tracking, "contact_rate": mean("Metrics/contact_rate"),
               "action_std": float(kw["action_std"].detach().mean()), "learning_rate": float(kw["learning_rate"]),
               "mean_kl": kl, "elapsed_s": time.time() - self.start, **self.cumulative(), **losses, **{f"reward/{k}": v for k, v in terms.items()},
               **{f"terminations/{k}": v for k, v in ended.items()}, **sampling}
        self.history.append(row)
        print(f"it {it + 1}/{total} | {row['env_steps_per_s']:,.0f} steps/s | ep len {_fmt(ep_len, '.0f')}"
              f"/{self.max_episode_length} | tracking {_fmt(tracking, '.3f')} | "
              f"value {_fmt(losses.get('loss_value', math.nan), '.3g')} | "
              f"surrogate {_fmt(losses.get('loss_surrogate', math.nan), '.3g')} | kl {_fmt(kl, '.4f')} | "
              f"lr {row['learning_rate']:.1e} | std {row['action_std']:.2f} | ETA {_duration(left)}", flush=True)
        if self.log_dir:
            append_log(Path(self.log_dir), block.getvalue())
            jsonio.append_line(Path(self.log_dir) / "progress.jsonl", row)

    def piece(self, run: str | None) -> dict:
        """This piece of the training so far (``runs.with_piece``)."""
        return {"run": run, "machine": runs.machine(self.device, self.gpu_world_size),
                "device": runs.device_kind(self.device), "started": self.started, "first_iteration": self.first,
                "iterations": len(self.history), "env_steps": len(self.history) * self.steps_per_iteration,
                "hours": (time.time() - self.start) / 3600, "deviations": self.deviations}

    def cumulative(self) -> dict:
        """progress.jsonl's totals over every piece of the training, this one's latest iteration included."""
        done = runs.with_piece(self.prior, {**self.piece(None), "iterations": len(self.history) + 1,
                                            "env_steps": (len(self.history) + 1) * self.steps_per_iteration})
        return {"piece": len(done["pieces"]), "cumulative_env_steps": done["env_steps"],
                "cumulative_hours": done["hours"]}


def _fmt(x: float, spec: str) -> str:
    return "-" if x != x else format(x, spec)


def _duration(seconds: float) -> str:
    m, s = divmod(int(round(seconds)), 60)
    h, m = divmod(m, 60)
    return f"{h}h{m:02d}m" if h else f"{m}m{s:02d}s"


def append_log(run_dir: Path, text: str) -> None:
    with open(run_dir / LOG_FILE, "a") as f:
        f.write(text)


def _with_threads(fn, threads: int):
    def threaded(*args, **kwargs):
        before = torch.get_num_threads()
        torch.set_num_threads(threads)
        try:
            return fn(*args, **kwargs)
        finally:
            torch.set_num_threads(before)

    return threaded


class RoboNaldoRunner(OnPolicyRunner):
    """rsl-rl's on-policy runner whose every checkpoint carries ``infos`` (config signature, config, lineage),
    is written atomically with its hash and read back as tensors and plain data only (``runs.save_checkpoint``,
    ``runs.load_checkpoint``), and whose progress is one line per iteration (``ProgressLogger``)."""

    def __init__(self, env, train_cfg: dict, log_dir: Optional[str], device: str, *, infos: dict | None = None,
                 tracking_terms: tuple[str, ...] = (), update_threads: int = 0, dist_backend: str = "auto"):
        self.dist_backend = dist_backend
        network = io.StringIO()
        with contextlib.redirect_stdout(network):  # rsl-rl prints the networks: they go to the log
            super().__init__(env, train_cfg, log_dir=log_dir, device=device)
        if log_dir:
            append_log(Path(log_dir), network.getvalue())
        self.infos = infos or {}
        self._record_kl()
        if torch.device(device).type == "cpu":
            self._update_with_threads(thread_count(update_threads))
        self.logger = ProgressLogger(
            log_dir=log_dir, cfg=self.cfg, env_cfg=self.env.cfg, num_envs=self.env.num_envs,
            is_distributed=self.is_distributed, gpu_world_size=self.gpu_world_size,
            gpu_global_rank=self.gpu_global_rank, device=self.device, tracking_terms=list(tracking_terms),
            steps_per_iteration=self.env.num_envs * self.cfg["num_steps_per_env"] * self.gpu_world_size,
            max_episode_length=self.env.max_episode_length)

    def _configure_multi_gpu(self) -> None:
        """rsl-rl's multi-GPU set-up with a configurable backend (rsl-rl fixes nccl and cuda): ``dist_backend``
        auto is nccl on cuda (the device must be cuda:LOCAL_RANK) and gloo on the CPU."""
        size, rank, local = distributed()
        self.gpu_world_size, self.gpu_global_rank, self.gpu_local_rank = size, rank, local
        self.is_distributed = size > 1
        if not self.is_distributed:
            self.cfg["multi_gpu"] = None
            return
        self.cfg["multi_gpu"] = {"global_rank": rank, "local_rank": local, "world_size": size}
        cuda = torch.device(self.device).type == "cuda"
        if cuda and torch.device(self.device) != torch.device(f"cuda:{local}"):
            raise ValueError(f"device {self.device} is not cuda:{local}, the device of local rank {local}")
        backend = self.dist_backend if self.dist_backend != "auto" else ("nccl" if cuda else "gloo")
        if not torch.distributed.is_initialized():
            torch.distributed.init_process_group(backend=backend, rank=rank, world_size=size)
        if cuda:
            torch.cuda.set_device(local)

    def save(self, path: str, infos: dict | None = None) -> None:
        saved = self.alg.save()
        saved["iter"] = self.current_learning_iteration
        saved["infos"] = {**self.infos, **(infos or {}),
                          "progress": runs.with_piece(self.logger.prior, self.logger.piece(self.infos.get("lineage", {}).get("run")))}
        runs.save_checkpoint(saved, Path(path))
        self.logger.save_model(path, self.current_learning_iteration)

    def load(self, path: str, load_cfg: dict | None = None, strict: bool = True,
             map_location: str | None = None) -> dict:
        return self.load_data(runs.load_checkpoint(Path(path)), path, load_cfg, strict)

    def load_data(self, loaded: dict, path, load_cfg: dict | None = None, strict: bool = True) -> dict:
        """Load a checkpoint's data (``runs.read_checkpoint``); a weight that does not fit is one line."""
        try:
            if self.alg.load(loaded, load_cfg, strict):
                self.current_learning_iteration = loaded["iter"]
        except (KeyError, RuntimeError, ValueError) as e:  # torch's size mismatch / missing keys, a broken state
            first = next((ln.strip() for ln in str(e).splitlines() if "size mismatch" in ln), str(e).splitlines()[0]
                         if str(e) else type(e).__name__)
            raise runs.CheckpointMismatch(f"{path}: its weights do not fit this config's networks ({first}); its "
                                          "signature says otherwise, so the file was edited or damaged") from None
        return loaded.get("infos", {})

    def _update_with_threads(self, threads: int) -> None:
        """The PPO update and the policy's inference run with ``threads`` torch threads (matmuls, while the
        rollout pool idles); the env step keeps its own (``sim.torch_threads``)."""
        for name in ("update", "act"):
            setattr(self.alg, name, _with_threads(getattr(self.alg, name), threads))

    def _record_kl(self) -> None:
        """The mean KL of each minibatch that PPO's adaptive learning rate sees (rsl-rl does not report it)."""
        actor = self.alg.actor
        kl_of = actor.get_kl_divergence

        def recorded(*args, **kwargs):
            kl = kl_of(*args, **kwargs)
            self.logger.kl_means.append(kl.detach().mean())
            return kl

        actor.get_kl_divergence = recorded


class Interrupted(BaseException):
    """SIGINT or SIGTERM during training: the run saves a checkpoint and exits 130. A BaseException, as
    KeyboardInterrupt is: a library's ``except Exception`` (rsl-rl storing the git state, a logger) cannot swallow
    it, which would leave a run that ignores every later signal."""


def train(cfg: Config, run_dir: Path, deviations: Optional[dict] = None) -> Optional[Path]:
    """Train one stage in ``run_dir``; returns the final checkpoint path (None when there is nothing to train).
    ``deviations``: what ``cfg`` sets otherwise than the packaged (paper) defaults (``cli.compose.paper_deviations``),
    recorded with this piece of the training and printed; None: not recorded."""
    from robonaldo.task.env import SoccerEnv

    require_implemented(cfg)  # before anything is resolved or written
    if cfg.train.max_iterations <= 0:
        print(f"train.max_iterations={cfg.train.max_iterations}: nothing to train; no run is written", flush=True)
        return None
    started = time.time()
    size, rank, local = distributed()
    writer = rank == 0   # the one writer of checkpoints, logs and records
    if size > 1:  # per-rank worlds: their own seed and GPU; rank 0 keeps the run's seed (its lineage)
        device = f"cuda:{local}" if cfg.device.startswith("cuda") else cfg.device
        cfg = dataclasses.replace(cfg, seed=cfg.seed + rank, device=device)
    root = Path(cfg.train.runs_root)
    rid = runs.run_id(run_dir, root)
    print(f"run {rid} in {run_dir}", flush=True)
    # resolved before anything is written, so this run never passes for its own parent
    resumed, others = runs.resolve_resume(cfg, root) if cfg.resume else (None, [])
    parent = None if cfg.resume else runs.resolve_parent(cfg, root)
    new_std = cfg.method.ppo.init_from_noise_std
    if new_std is not None and parent is None and not cfg.resume:
        raise ValueError(f"method.ppo.init_from_noise_std={new_std} sets the noise of a run initialised from its "
                         "parent (init_from); this run starts from a random policy, whose noise is "
                         "method.ppo.init_noise_std")

    os.environ.setdefault("WANDB_MODE", "offline")
    os.environ.setdefault("WANDB_SILENT", "true")   # no summary block before the one-line done:, no per-save warnings
    os.environ.setdefault("WANDB_DIR", str(run_dir))
    torch.manual_seed(cfg.seed)
    print(f"building {cfg.env.num_envs} worlds on {cfg.sim.backend} ({cfg.device}), motion {cfg.motion.name} ...",
          flush=True)
    if torch.device(cfg.device).type == "cpu":
        print(threads.describe_config(cfg), flush=True)
    env = SoccerEnv(cfg, device=cfg.device)
    if writer:
        jsonio.write_text(run_dir / "reward_weights.txt", env.rewards.table() + "\n")
        jsonio.write(run_dir / "active_terms.json", env.active_terms())
    signature = runs.checkpoint_signature(cfg, env)
    record = runs.lineage(cfg, rid, parent=parent, resumed=resumed)
    record["deviations"] = deviations   # this piece's (robonaldo runs); the checkpoints carry every piece's
    infos = {"signature": signature, "config": asdict_safe(cfg), "lineage": record}
    tracking = [t.name for t in env.rewards.terms if t.group == "motion"]
    p = cfg.method.ppo
    print(f"building PPO ({p.actor_hidden_dims} actor, {p.critic_hidden_dims} critic; the networks are in "
          f"{run_dir / LOG_FILE}) ...", flush=True)
    # rsl-rl saves checkpoints only with a log dir; logger=none writes TensorBoard only
    runner = RoboNaldoRunner(env, train_cfg_dict(cfg), str(run_dir) if writer else None, cfg.device, infos=infos,
                             tracking_terms=tracking, update_threads=cfg.train.update_threads,
                             dist_backend=cfg.train.dist_backend)

    print(f"{f'rank {rank}/{size}: ' if size > 1 else ''}training stage {cfg.stage.id}, seed {cfg.seed}, method "
          f"{cfg.method.name}, ablation {cfg.ablation.name}, {cfg.train.max_iterations} iterations of {env.num_envs} x "
          f"{p.num_steps_per_env} steps", flush=True)
    if resumed is not None:
        for torn in runs.remove_partial_writes(Path(resumed["checkpoint"]).parent):
            print(f"removed {torn}, a write cut short when the run was killed", flush=True)
        read = runs.read_checkpoint(Path(resumed["checkpoint"]))   # one read and one hash (learn/policy.py)
        runs.check_compatible(read.data.get("infos"), signature, resumed["checkpoint"])
        runner.load_data(read.data, resumed["checkpoint"])
        runner.current_learning_iteration += 1
        changed = resumed_learning_rate(runner.alg, read.data.get("infos", {}).get("config", {}), cfg)
        if changed:
            print(changed, flush=True)
        if new_std is not None:
            print(f"method.ppo.init_from_noise_std={new_std} is not applied: a resumed run keeps its checkpoint's "
                  f"noise (std {noise_std(runner.alg.get_policy()):.3f})", flush=True)
        runner.logger.prior = runs.prior_progress(resumed["checkpoint"], runner.logger.steps_per_iteration)
        print(f"resumed from {resumed['checkpoint']} (run {resumed['run']}) at iteration "
              f"{runner.current_learning_iteration}" + (f"; other candidates, older: {', '.join(r.id for r in others)}"
                                                        if others else "") + runs.describe_skipped(resumed))
    elif parent is not None:
        read = runs.read_checkpoint(Path(parent["checkpoint"]))
        runs.check_compatible(read.data.get("infos"), signature, parent["checkpoint"])
        runner.load_data(read.data, parent["checkpoint"], load_cfg={"actor": True, "critic": True,
                                                                    "optimizer": False, "iteration": False})
        print(f"initialised from {parent['checkpoint']} (run {parent['run']})" + runs.describe_skipped(parent))
        if new_std is not None:
            was = set_noise_std(runner.alg.get_policy(), new_std)
            print(f"action noise std {was:.3f} (the parent's) -> {new_std} (method.ppo.init_from_noise_std)",
                  flush=True)
    else:
        print("initialised from a random policy")
    first = runner.current_learning_iteration
    runner.logger.first, runner.logger.started = first, runs.now()
    runner.logger.deviations = deviations
    if deviations:
        print(f"this piece trains with {len(deviations)} value(s) other than conf/'s (the paper's), recorded with "
              f"its checkpoints: {runs.describe_deviations(deviations)}", flush=True)
    if resumed is not None and first >= cfg.train.max_iterations:   # nothing left: no new run, no new checkpoint
        env.close()
        print(f"the run has done its {cfg.train.max_iterations} iterations; nothing to do (raise "
              f"train.max_iterations to train on)", flush=True)
        return Path(resumed["checkpoint"])
    if writer:
        runs.write_run(run_dir, record)

    training = [True]  # the first SIGINT/SIGTERM stops training; later ones do not cut the save that follows

    def on_signal(signum, frame):
        if training[0]:
            training[0] = False
            raise Interrupted(signum)

    old = {s: signal.signal(s, on_signal) for s in jsonio.STOP_SIGNALS}
    try:  # the handlers stay until the run has ended: a signal after training is ignored (training[0] False)
        try:
            runner.learn(max(cfg.train.max_iterations - first, 0), init_at_random_ep_len=not cfg.resume)
            training[0] = False
        except Interrupted as e:
            signum = e.args[0]
            path = run_dir / f"model_{runner.current_learning_iteration}.pt"
            if writer:
                runner.save(str(path))
                print(f"{signal.Signals(signum).name}: saved {path}; continue with resume=true", flush=True)
            raise SystemExit(128 + signum) from None   # the shell's convention: SIGINT 130, SIGTERM 143
        finally:
            env.close()
        final = run_dir / f"model_{runner.current_learning_iteration}.pt"
        if size > 1:
            torch.distributed.destroy_process_group()
        if not writer:
            return final
        print(summary_line(runner.logger.history, runner.logger.steps_per_iteration, final, time.time() - started,
                           runs.with_piece(runner.logger.prior, runner.logger.piece(rid))))
        return final
    finally:
        for s, h in old.items():
            signal.signal(s, h)


def resumed_learning_rate(alg, saved_config: dict, cfg: Config) -> Optional[str]:
    """A resumed run continues its checkpoint's learning rate (the adaptive schedule's state, in the optimizer);
    a resume that sets ``method.ppo.learning_rate`` or ``schedule`` otherwise than the checkpoint's config starts
    from the new ``learning_rate``. Returns the line that says so, or None when nothing changed."""
    saved = saved_config.get("method", {}).get("ppo", {})
    p = cfg.method.ppo
    if saved.get("learning_rate") == p.learning_rate and saved.get("schedule") == p.schedule:
        return None
    was = alg.learning_rate
    alg.learning_rate = p.learning_rate
    for group in alg.optimizer.param_groups:
        group["lr"] = p.learning_rate
    return (f"learning rate {was:.1e} (the checkpoint's) -> {p.learning_rate:.1e}, schedule {p.schedule}: "
            f"method.ppo.learning_rate/schedule differ from the checkpoint's config "
            f"({saved.get('learning_rate')}, {saved.get('schedule')})")


def noise_std(actor) -> float:
    """The mean std of ``actor``'s Gaussian action noise (read from its parameter: no forward pass needed)."""
    dist = actor.distribution
    std = dist.std_param if dist.std_type == "scalar" else dist.log_std_param.exp()
    return float(std.detach().mean())


def set_noise_std(actor, std: float) -> float:
    """Set the Gaussian action noise of ``actor`` to ``std`` in every dimension; returns the mean std it had."""
    dist = actor.distribution
    was = noise_std(actor)
    with torch.no_grad():
        if dist.std_type == "scalar":
            dist.std_param.fill_(std)
        else:
            dist.log_std_param.fill_(math.log(std))
    return was


def summary_line(history: list[dict], steps_per_iteration: int, checkpoint: Path, seconds: float,
                 progress: dict | None = None) -> str:
    """One line at the end of a run: iterations, env steps, final episode length and tracking, checkpoint; for a
    training of several pieces (resumed), the totals of all of them."""
    last = history[-1] if history else {}
    total = ""
    if progress and len(progress["pieces"]) > 1:
        hours = "unknown hours" if progress["hours"] is None else f"{progress['hours']:.2f} h"
        total = (f" (training total over {len(progress['pieces'])} pieces: {progress['iterations']} iterations, "
                 f"{progress['env_steps']:,} env steps, {hours})")
    return (f"done: {len(history)} iterations, {len(history) * steps_per_iteration:,} env steps in "
            f"{seconds / 60:.1f} min{total} | final mean episode length "
            f"{_fmt(last.get('mean_episode_length', math.nan), '.1f')}"
            f" | tracking {_fmt(last.get('tracking_reward', math.nan), '.3f')} | checkpoint {checkpoint}")


def asdict_safe(cfg: Config) -> dict:
    from omegaconf import OmegaConf

    return OmegaConf.to_container(OmegaConf.structured(cfg), enum_to_str=True)
