"""``robonaldo eval``: held-out episodes of a checkpoint in a regime, in batches that resume, with the paper's
metrics (``robonaldo.results.metrics``). Deterministic policy (the Gaussian mean), evaluation-only seeds
(``seed + eval.seed_offset``).
"""

from __future__ import annotations

import dataclasses
import json
from pathlib import Path
from typing import Callable, Optional

import numpy as np
import pandas as pd
import torch

from robonaldo.core import jsonio
from robonaldo.lineage import runs
from robonaldo.core.config import AliveRule, Config, EvalTerminations
from robonaldo.core.chain import describe_chain, unbuilt_steps
from robonaldo.lineage.experiments import plain_label
from robonaldo.results.metrics import episode_table, metrics_line, missed_line, summarize, termination_names

class EvalError(RuntimeError):
    pass


ConfTerminations = Callable[[int], dict]
"""conf/'s terminations to judge a checkpoint of stage N by (``robonaldo.cli.compose.stage_terminations``)."""


def alive_rule_config(cfg: Config, conf_terminations: dict) -> Config:
    """The terminations of evaluation by the row's ``experiment.alive``: the stage's, which are the checkpoint's own
    or, with ``eval.terminations=conf``, ``conf_terminations`` (conf/'s for the stage, the paper's) in their place;
    or the fall rule ``eval.fall_terminations``."""
    if AliveRule(cfg.experiment.alive) is AliveRule.fall:
        return dataclasses.replace(cfg, termination=dict(cfg.eval.fall_terminations))
    if EvalTerminations(cfg.eval.terminations) is EvalTerminations.conf:
        return dataclasses.replace(cfg, termination=dict(conf_terminations))
    return cfg


def as_evaluated(conf_terminations: ConfTerminations) -> Callable[[Config], Config]:
    """``open_policy``'s ``adjust`` of a policy run as eval runs it (eval, play): the terminations by the row's
    alive rule and ``eval.terminations`` (``alive_rule_config``, conf/'s for the checkpoint's stage), the
    evaluation seeds."""
    def adjust(c: Config) -> Config:
        return dataclasses.replace(alive_rule_config(c, conf_terminations(c.stage.id)),
                                   seed=c.seed + c.eval.seed_offset)
    return adjust


def terminations_other_than(used: dict, conf_terminations: dict, cfg: Config) -> list[str]:
    """The terms by which a row with the stage's alive rule was judged otherwise than by the composed config's
    (added, dropped or with other parameters); none under the fall rule, which is the row's own."""
    if AliveRule(cfg.experiment.alive) is AliveRule.fall:
        return []
    return sorted(k for k in {*used, *conf_terminations} if used.get(k) != conf_terminations.get(k))


def resolve_checkpoint(cfg: Config, train_root: Path, newest: bool = False) -> Path:
    """``checkpoint=`` (a path, run id or models:NAME), else the run of ``experiment=<row>``'s chain with this
    seed, else with ``newest`` (play, export: as Isaac Lab's play takes the latest run) the newest checkpoint of
    the newest recorded run, said so."""
    exp = cfg.experiment
    if exp.row != "none":
        missing = unbuilt_steps(exp.chain)
        if missing:
            raise EvalError(f"experiment={exp.row} ({plain_label(exp.label)}, chain {describe_chain(exp.chain)}) needs "
                            f"{', '.join(missing)}, which is not implemented yet")
        if cfg.regime.name != exp.regime:
            raise EvalError(f"experiment={exp.row} is evaluated in regime {exp.regime}, not {cfg.regime.name}; "
                            "drop the regime override")
    if cfg.checkpoint:
        return Path(runs.resolve_reference(cfg.checkpoint, train_root, cfg.train.models_root)["checkpoint"])
    if exp.row != "none":
        return runs.resolve_chain(exp.chain, cfg.seed, cfg.motion.name, cfg.train.experiment,
                                  train_root, f"experiment={exp.row} (chain {describe_chain(exp.chain)})")
    found = [r for r in runs.find_runs(train_root) if r.newest_checkpoint is not None] if newest else []
    if found:
        print(f"no checkpoint= given: taking the newest run, {found[-1].id} ({found[-1].newest_checkpoint.name}, "
              f"stage {found[-1].stage}, method {found[-1].method})", flush=True)
        return found[-1].newest_checkpoint
    raise EvalError("no checkpoint: pass checkpoint=PATH|RUN_ID|models:NAME (of robonaldo train; see robonaldo runs "
                    f"and robonaldo models list) or experiment=<row>{'; no run under ' + str(train_root) if newest else ''}")


def run_eval(cfg: Config, run_dir: Path, conf_terminations: ConfTerminations,
             train_root: Optional[Path] = None) -> dict:
    """Evaluate in batches of one episode per world: each batch reseeds (``seed`` + batch index) and resets every
    world, and takes each world's first episode, so every episode is an independent draw from the regime (not the
    shortest ones first) and a batch gives the same episodes on any run. Each batch is written as it ends
    (``episodes/part-<batch>.parquet``); ``resume=true`` continues the newest unfinished eval of the same
    checkpoint, regime, seed, size and terminations, losing at most the batch in progress. ``conf_terminations``:
    conf/'s terminations by the checkpoint's stage, which ``eval.terminations=conf`` uses and ``other_than_conf``
    compares with."""
    from rich.progress import Progress

    from robonaldo.learn.policy import open_policy

    ckpt = resolve_checkpoint(cfg, Path(cfg.train.runs_root) if train_root is None else train_root)
    chosen = f" for experiment={cfg.experiment.row}" if cfg.experiment.row != "none" else ""
    print(f"evaluating {ckpt}{chosen} in regime {cfg.regime.name} ({cfg.eval.episodes} episodes) -> {run_dir}",
          flush=True)
    target = cfg.eval.episodes
    n = min(cfg.env.num_envs, target)
    trained = open_policy(cfg, ckpt, num_envs=n, adjust=as_evaluated(conf_terminations))
    cfg, env, lineage = trained.cfg, trained.env, trained.infos.get("lineage")
    conf_terms = conf_terminations(cfg.stage.id)
    judged = {"from": EvalTerminations(cfg.eval.terminations).value, "terms": sorted(cfg.termination),
              "other_than_conf": terminations_other_than(cfg.termination, conf_terms, cfg)}
    if judged["other_than_conf"]:
        print(f"episodes end by terminations other than conf/'s: {', '.join(judged['other_than_conf'])} (the "
              f"checkpoint's; eval.terminations=conf judges by conf/'s)", flush=True)
    spec = {"checkpoint": str(ckpt.resolve()), "checkpoint_sha256": trained.sha256, "regime": cfg.regime.name,
            "seed": cfg.seed, "episodes": target, "num_envs": n, "terminations": judged["terms"]}
    try:
        parts = run_dir / "episodes"
        jsonio.make_dir(parts)
        done = resume_batches(spec, run_dir, parts) if cfg.resume else []
        batches = -(-target // n)
        policy = trained.inference()
        with Progress(transient=False) as bar, torch.inference_mode():
            task = bar.add_task(f"eval {cfg.regime.name}", total=target,
                                completed=sum(min(n, target - b * n) for b in done))
            for b in [b for b in range(batches) if b not in done]:
                want = min(n, target - b * n)
                rec = first_episodes(env, policy, cfg.seed + b, want)
                done = sorted([*done, b])
                with jsonio.signals_deferred():  # a part, its hash and the state that counts it, or none of them
                    jsonio.write_hashed(parts / part_name(b), episode_table(rec, cfg).to_parquet(index=False))
                    jsonio.write(run_dir / EVAL_STATE, {**spec, "batches_done": len(done), "finished": done,
                                                        "batches": batches, "updated": runs.now()})
                bar.update(task, advance=want)
    finally:
        trained.close()
    df = pd.concat([read_part(parts / part_name(b)) for b in range(batches)], ignore_index=True)
    jsonio.write_hashed(run_dir / "episodes.parquet", df.to_parquet(index=False))
    # lineage: what the checkpoint is (its chain from the root), which places the result in report's rows
    from robonaldo.task.modes import planner_active

    summary = {"checkpoint": str(ckpt), "regime": cfg.regime.name, "stage": cfg.stage.id,
               "experiment": cfg.experiment.row, "alive_rule": AliveRule(cfg.experiment.alive).value,
               "terminations": judged, "seed": cfg.seed,
               "lineage": lineage, "training": training_scale(trained.infos, ckpt, cfg),
               "controller": cfg.controller.name if planner_active(cfg) else None, **summarize(df)}
    jsonio.write(run_dir / "summary.json", summary)
    print(metrics_line(summary))
    missed = missed_line(summary)
    if missed:
        print(missed)
    print(f"wrote {run_dir / 'summary.json'} and {run_dir / 'episodes.parquet'}")
    return summary


EVAL_STATE = "eval_state.json"


def training_scale(infos: dict, ckpt: Path, cfg: Config) -> dict:
    """What the checkpoint's stage was trained with (its ``infos``, as read once) against the paper's scale
    (appendix "PPO" and "Simulation": ``train.paper_iterations`` x ``env.paper_num_envs`` x steps per rollout):
    iterations, env steps, hours (None where not recorded) and the fraction; the values its pieces set otherwise
    than conf/ (``runs.training_deviations``), the pieces that recorded none, and those of its earlier stages
    (``ancestor_deviations``)."""
    from robonaldo.lineage.models import ancestor_deviations, paper_env_steps, steps_per_iteration

    saved = infos["config"]   # checkpoint_config has refused a checkpoint without one
    progress = runs.progress_of(infos, runs.checkpoint_iteration(ckpt), steps_per_iteration(saved))
    paper = paper_env_steps(cfg)
    machines = sorted({p["machine"] for p in progress.get("pieces", []) if p.get("machine")})
    deviations, unrecorded = runs.training_deviations(progress)
    return {"iterations": progress["iterations"], "env_steps": progress["env_steps"], "hours": progress["hours"],
            "num_envs": saved["env"]["num_envs"], "paper_env_steps": paper,
            "fraction_of_paper": progress["env_steps"] / paper,
            "device": runs.pieces_device(progress, saved.get("device")),
            "machines": machines, "deviations": deviations, "deviations_unrecorded_pieces": unrecorded,
            "earlier_stages": ancestor_deviations(infos.get("lineage") or {}, runs.models_dir(cfg.train.models_root))}


def part_name(batch: int) -> str:
    return f"part-{batch:05d}.parquet"


def read_part(path: Path) -> pd.DataFrame:
    problem = jsonio.hash_problem(path) if path.is_file() else "missing"
    if problem:
        raise EvalError(f"{path}: {problem}; run the eval again (resume=true re-evaluates from that batch)")
    return pd.read_parquet(path)


def first_episodes(env, policy, seed: int, want: int) -> dict[str, np.ndarray]:
    """The first episode of each of the first ``want`` worlds after a reseeded reset of all worlds."""
    obs = env.reset_all(seed)
    policy.reset()   # a recurrent policy (PAiD's LSTM) starts every batch from a blank hidden state
    taken = torch.zeros(env.num_envs, dtype=torch.bool)
    taken[want:] = True
    records: dict[str, list] = {}
    while not taken.all():
        obs, _, dones, extras = env.step(policy(obs))
        policy.reset(dones)   # and every new episode
        eps = extras.get("episodes")
        if eps:
            world = eps["world"].cpu()
            keep = ~taken[world]
            taken[world[keep]] = True
            for k, v in eps.items():
                records.setdefault(k, []).append(v.cpu()[keep].numpy())
    rec = {k: np.concatenate(v) for k, v in records.items()}
    rec["ended_by"] = termination_names(rec["ended_by"], list(env.terminations.terms), rec["fell"])
    order = np.argsort(rec.pop("world"), kind="stable")  # world order: the same table however steps interleave
    return {k: v[order] for k, v in rec.items()}


def resume_batches(spec: dict, run_dir: Path, parts: Path) -> list[int]:
    """Copy the finished batches of the newest unfinished eval (batches to do, or no summary.json yet) with this
    ``spec`` (beside ``run_dir``) whose
    recorded sha256 matches, and return their indices (empty when there is none); each batch is reseeded by its
    index, so the others are evaluated afresh to the same episodes."""
    import shutil

    candidates = []
    for state_file in run_dir.parent.parent.rglob(EVAL_STATE):
        if state_file.parent == run_dir:
            continue
        try:
            state = json.loads(state_file.read_text())
        except (OSError, json.JSONDecodeError):
            continue
        same = all(state.get(k) == v for k, v in spec.items())
        unfinished = (state.get("batches_done", 0) < state.get("batches", 0)
                      or not (state_file.parent / "summary.json").is_file())
        if same and unfinished:
            finished = state.get("finished", list(range(state.get("batches_done", 0))))
            candidates.append((state.get("updated", ""), state_file.parent, finished))
    if not candidates:
        print("resume=true: no unfinished eval of this checkpoint, regime, seed, size and terminations; "
              "starting afresh")
        return []
    _, prev, finished = max(candidates)
    kept = []
    for b in finished:
        src = prev / "episodes" / part_name(b)
        problem = jsonio.hash_problem(src) if src.is_file() else "missing"
        if problem:
            print(f"resume=true: skipped {src}: {problem}; evaluating batch {b} again")
            continue
        for name in (src.name, src.name + jsonio.HASH_SUFFIX):
            shutil.copy2(src.with_name(name), parts / name)
        kept.append(b)
    print(f"resume=true: continuing {prev} after {len(kept)} finished batches")
    return kept
