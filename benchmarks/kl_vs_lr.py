"""Whether the KL that holds PPO's adaptive learning rate on rsl-rl's floor (1e-5) comes from the policy's own
updates: one rollout of a checkpoint, then the same update (its epochs and minibatches) repeated from the same
weights and optimizer state at each learning rate, printing the KL of the first minibatch's action distribution
against the rollout's after Adam steps 1, 5, 10 and the last. Zero before any step and at lr 0 means the
observations and the stored distributions agree (the normalizer is not the cause); a KL that scales with the rate
means the updates themselves move the policy that far.

    python benchmarks/kl_vs_lr.py CHECKPOINT [LR ...] [--worlds 256] [--override KEY=VALUE ...]

Not a CI test (the test suite runs it on a tiny checkpoint).
"""

from __future__ import annotations

import argparse
import copy
import json

import torch

from robonaldo.cli.compose import compose_config
from robonaldo.learn.policy import open_policy


def kl_vs_lr(checkpoint: str, lrs: list[float], worlds: int, overrides: list[str]) -> list[dict]:
    torch.set_num_threads(1)
    cfg = compose_config([f"env.num_envs={worlds}", "sim.nthread=1", "logger=none", *overrides])
    trained = open_policy(cfg, checkpoint, num_envs=worlds, evaluation=False)
    runner, env, alg = trained.runner, trained.env, trained.runner.alg
    try:
        state = copy.deepcopy({"actor": alg.actor.state_dict(), "critic": alg.critic.state_dict(),
                               "optimizer": alg.optimizer.state_dict()})
        obs = env.get_observations()
        alg.train_mode()
        with torch.inference_mode():
            for _ in range(runner.cfg["num_steps_per_env"]):
                obs, rew, done, extras = env.step(alg.act(obs))
                alg.process_env_step(obs, rew, done, extras)
            alg.compute_returns(obs)
        storage = copy.deepcopy(alg.storage)
        first = next(iter(storage.mini_batch_generator(alg.num_mini_batches, 1)))

        def kl_now() -> float:
            with torch.inference_mode():
                alg.actor(first.observations, masks=first.masks, hidden_state=first.hidden_states[0],
                          stochastic_output=True)
                return float(alg.actor.get_kl_divergence(first.old_distribution_params,
                                                         alg.actor.output_distribution_params).mean())

        out = []
        for lr in lrs:
            alg.actor.load_state_dict(state["actor"])
            alg.critic.load_state_dict(state["critic"])
            alg.optimizer.load_state_dict(state["optimizer"])
            alg.storage = copy.deepcopy(storage)
            alg.learning_rate, alg.desired_kl = lr, None      # a fixed rate: the schedule does not move it
            for group in alg.optimizer.param_groups:
                group["lr"] = lr
            before, after, step = kl_now(), [], alg.optimizer.step

            def stepped(*a, **k):
                result = step(*a, **k)
                after.append(kl_now())
                return result

            alg.optimizer.step = stepped
            alg.update()
            alg.optimizer.step = step
            picks = sorted({0, 4, 9, len(after) - 1} & set(range(len(after))))
            out.append({"lr": lr, "kl_before": before, "kl_after_steps": {i + 1: after[i] for i in picks}})
            print(f"lr {lr:.0e}: KL before any step {before:.2e}; after steps " +
                  ", ".join(f"{i + 1}: {after[i]:.2e}" for i in picks), flush=True)
        return out
    finally:
        trained.close()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("checkpoint")
    ap.add_argument("lrs", nargs="*", type=float, default=[1e-5, 1e-6, 1e-7, 0.0])
    ap.add_argument("--worlds", type=int, default=256)
    ap.add_argument("--override", action="append", default=[])
    ap.add_argument("--json", help="also write the table here")
    args = ap.parse_args()
    rows = kl_vs_lr(args.checkpoint, args.lrs, args.worlds, args.override)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(rows, f, indent=1)


if __name__ == "__main__":
    main()
