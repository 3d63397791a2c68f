"""Stage 1's contact ceiling: how many of the free kick's balls a policy that tracked the reference perfectly
would touch (paper Table 1, row "Stage 1 motion tracking": contact 27.9 %).

The reference is replayed kinematically from frame 0: every control step each world's robot is set onto the
robot-placed reference (joints and root with their velocities) and the physics moves only the ball. The episodes
are the evaluation's own (``robonaldo eval``'s batches: each reseeds with seed + eval.seed_offset + batch and resets
every world, and takes each world's first episode), so with the same episode count and worlds the ball of
episode i is the one the policy met. The ball rests until it is first touched, so a kick-foot contact here is
the one a perfect tracker makes, and a ball the replay does not touch is one that only a deviation from the
reference can reach.

With ``--eval DIR`` (an eval of experiment=stage1_free_kick whose episodes.parquet has ``ball_x``/``ball_y``) it
checks that the balls are the same and splits the policy's contact by the replay's.

    python benchmarks/contact_ceiling.py [--episodes 1024] [--num-envs 256] [--eval DIR] [--json OUT] [--plot PNG]
        [--replay replay.parquet]
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from stage3_kinematic_check import pose_on_reference, reference_action  # noqa: E402


class ReferenceReplay:
    """A stand-in for a policy (the evaluator's ``reset``/``__call__``): it puts the robot onto the reference and
    returns the reference's joints as the action, so the PD targets hold it there over the control step."""

    def __init__(self, env):
        self.env = env

    def reset(self, dones=None) -> None:
        pass

    def __call__(self, obs):
        pose_on_reference(self.env)
        return reference_action(self.env)


def replay_config(overrides: tuple):
    """Stage 1's free-kick evaluation config, with the evaluation's seeds (seed + eval.seed_offset)."""
    from robonaldo.cli.compose import compose_config

    cfg = compose_config(["stage=1", "experiment=stage1_free_kick", *overrides])
    return dataclasses.replace(cfg, seed=cfg.seed + cfg.eval.seed_offset)


def replay_episodes(episodes: int = 1024, num_envs: int = 256, overrides: tuple = ()):
    """The evaluation's Stage-1 free-kick episodes with the reference replayed: the eval's per-episode table
    (``contact``, ``contact_step``, ``ball_x``/``ball_y``, ...)."""
    import pandas as pd
    import torch

    from robonaldo.results.evaluation import first_episodes
    from robonaldo.results.metrics import episode_table
    from robonaldo.task.env import SoccerEnv

    n = min(num_envs, episodes)
    cfg = replay_config((f"env.num_envs={n}", *overrides))
    env = SoccerEnv(cfg, num_envs=n, evaluation=True)
    try:
        replay = ReferenceReplay(env)
        tables = []
        with torch.inference_mode():
            for b in range(-(-episodes // n)):
                want = min(n, episodes - b * n)
                tables.append(episode_table(first_episodes(env, replay, cfg.seed + b, want), cfg))
        nominal = env.ball.nominal.cpu().numpy()
    finally:
        env.close()
    df = pd.concat(tables, ignore_index=True)
    df["ball_dx"], df["ball_dy"] = df.ball_x - nominal[0], df.ball_y - nominal[1]
    return df, cfg


def cached_replay(path: str | None, episodes: int, num_envs: int, overrides: tuple):
    """``replay_episodes``, kept in ``path`` (with what made it) so that a second policy compares without the replay."""
    import pandas as pd

    made = {"episodes": episodes, "num_envs": num_envs, "overrides": list(overrides)}
    meta = Path(f"{path}.json") if path else None
    if path and Path(path).is_file() and meta.is_file() and json.loads(meta.read_text()) == made:
        return pd.read_parquet(path), replay_config(overrides)
    replay, cfg = replay_episodes(episodes, num_envs, overrides)
    if path:
        replay.to_parquet(path, index=False)
        meta.write_text(json.dumps(made) + "\n")
    return replay, cfg


def pct(x) -> float:
    return round(100.0 * float(np.mean(x)), 1) if len(x) else float("nan")


def compare(replay, policy) -> dict:
    """The policy's contact split by the replay's, on the same episodes (asserted by their balls)."""
    if "ball_x" not in policy:
        raise SystemExit("the eval's episodes.parquet has no ball_x/ball_y (evaluated before they were kept): "
                         "evaluate it again")
    if len(policy) != len(replay):
        raise SystemExit(f"the eval has {len(policy)} episodes, the replay {len(replay)}: give --episodes "
                         f"{len(policy)} and the eval's env.num_envs")
    gap = float(np.max(np.hypot(policy.ball_x.values - replay.ball_x.values, policy.ball_y.values - replay.ball_y.values)))
    if gap > 1e-5:
        raise SystemExit(f"the eval's balls are not the replay's (largest distance {gap:.3g} m): give the eval's "
                         f"seed, episodes and env.num_envs")
    r, p = replay.contact.values, policy.contact.values
    return {"episodes": len(p), "policy_contact": pct(p), "policy_alive": pct(policy.alive),
            "both_touch": int((r & p).sum()), "replay_only": int((r & ~p).sum()),
            "policy_only": int((~r & p).sum()), "neither": int((~r & ~p).sum()),
            "policy_contact_where_replay_touches": pct(p[r]), "policy_contact_where_replay_does_not": pct(p[~r]),
            "policy_alive_where_replay_touches": pct(policy.alive.values[r]),
            "contact_step_quartiles": {"replay": quartiles(replay.contact_step[r]),
                                       "policy_where_replay_touches": quartiles(policy.contact_step[r & p]),
                                       "policy_where_replay_does_not": quartiles(policy.contact_step[~r & p])},
            "ball_dy_quartiles": {"replay": quartiles(replay.ball_dy[r]),
                                  "policy_where_replay_does_not": quartiles(replay.ball_dy[~r & p])}}


def quartiles(x) -> list | None:
    return np.percentile(x, [25, 50, 75]).round(3).tolist() if len(x) else None


def plot(replay, policy, path: str, replay_motion: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    panels = 1 if policy is None else 2
    fig, axes = plt.subplots(1, panels, figsize=(5.2 * panels, 5), squeeze=False)
    ax = axes[0, 0]
    r = replay.contact.values
    ax.scatter(replay.ball_dy[~r], replay.ball_dx[~r], s=7, c="0.75", label=f"not touched ({(~r).sum()})")
    ax.scatter(replay.ball_dy[r], replay.ball_dx[r], s=9, c="tab:blue", label=f"touched ({r.sum()})")
    ax.set_title(f"reference replayed: kick-foot contact {pct(r)} %", fontsize=10)
    if policy is not None:
        ax = axes[0, 1]
        p = policy.contact.values
        for mask, colour, label in [(~r & ~p, "0.8", "neither"), (r & p, "tab:green", "both touch"),
                                    (r & ~p, "tab:red", "replay touches, policy misses"),
                                    (~r & p, "tab:orange", "policy touches, replay misses")]:
            ax.scatter(replay.ball_dy[mask], replay.ball_dx[mask], s=8, c=colour, label=f"{label} ({mask.sum()})")
        ax.set_title(f"policy: contact {pct(p)} %, alive {pct(policy.alive)} %", fontsize=10)
    for ax in axes[0]:
        ax.set_xlabel("ball y - nominal (m; + left)")
        ax.set_ylabel("ball x - nominal (m; + ahead)")
        ax.set_aspect("equal")
        ax.invert_xaxis()
        ax.legend(fontsize=7, loc="lower left")
    fig.suptitle(f"Stage 1 free kick ({replay_motion}): the balls of {len(replay):,} evaluation episodes", fontsize=10)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--episodes", type=int, default=1024)
    ap.add_argument("--num-envs", type=int, default=256)
    ap.add_argument("--eval", default=None, help="an eval run directory of experiment=stage1_free_kick to compare")
    ap.add_argument("--json", default=None, help="write the numbers here")
    ap.add_argument("--plot", default=None, help="write the ball map here (PNG)")
    ap.add_argument("--replay", default=None, help="the replay's episodes (Parquet): read if it exists and was made "
                    "with these episodes, worlds and overrides, else written there")
    ap.add_argument("overrides", nargs="*", help="config overrides (motion=..., sim.nthread=...)")
    a = ap.parse_args(argv)
    import pandas as pd

    replay, cfg = cached_replay(a.replay, a.episodes, a.num_envs, tuple(a.overrides))
    touched = replay[replay.contact]
    out = {"motion": cfg.motion.name, "episodes": len(replay), "seed": cfg.seed,
           "replay_contact": pct(replay.contact), "replay_alive": pct(replay.alive),
           "replay_contact_step_quartiles": quartiles(touched.contact_step),
           "touched_ball_dx_range": [float(touched.ball_dx.min()), float(touched.ball_dx.max())] if len(touched) else None,
           "touched_ball_dy_range": [float(touched.ball_dy.min()), float(touched.ball_dy.max())] if len(touched) else None}
    policy = None
    if a.eval:
        policy = pd.read_parquet(Path(a.eval) / "episodes.parquet")
        out["eval"] = {"dir": a.eval, **compare(replay, policy)}
    print(json.dumps(out, indent=2))
    if a.json:
        Path(a.json).write_text(json.dumps(out, indent=2) + "\n")
    if a.plot:
        plot(replay, policy, a.plot, cfg.motion.name)
        print(f"ball map: {a.plot}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
