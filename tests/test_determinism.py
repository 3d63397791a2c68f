"""CPU runs are reproducible: the same seed gives the same first iterations' losses; another seed does not."""

import contextlib
import dataclasses
import io

import pytest
import torch


def first_losses(cfg, seed: int, iterations: int = 2) -> list[dict]:
    from rsl_rl.runners import OnPolicyRunner

    from robonaldo.task.env import SoccerEnv
    from robonaldo.learn.train import train_cfg_dict

    c = dataclasses.replace(cfg, seed=seed, env=dataclasses.replace(cfg.env, num_envs=4),
                            method=dataclasses.replace(cfg.method, ppo=dataclasses.replace(
                                cfg.method.ppo, num_steps_per_env=4, actor_hidden_dims=[32], critic_hidden_dims=[32])))
    torch.manual_seed(seed)
    env = SoccerEnv(c)
    losses = []
    try:
        with contextlib.redirect_stdout(io.StringIO()):
            runner = OnPolicyRunner(env, train_cfg_dict(c), log_dir=None, device="cpu")
            update = runner.alg.update
            runner.alg.update = lambda: (losses.append(update()), losses[-1])[1]
            runner.learn(iterations)
    finally:
        env.close()
    return losses


def test_same_seed_same_losses_other_seed_other_losses(cfg):
    a, b, c = first_losses(cfg, 7), first_losses(cfg, 7), first_losses(cfg, 8)
    assert len(a) == 2 and a[0].keys() == b[0].keys()
    for x, y in zip(a, b):
        for k in x:
            assert x[k] == y[k], f"loss {k} differs between two runs with seed 7: {x[k]} vs {y[k]}"
    assert any(a[0][k] != c[0][k] for k in a[0]), "seed 8 gave seed 7's losses"


@pytest.mark.gpu
@pytest.mark.skipif(not torch.cuda.is_available(), reason="needs a CUDA device")
def test_env_steps_on_cuda_with_only_a_config_change(cfg):
    from robonaldo.task.env import SoccerEnv

    env = SoccerEnv(dataclasses.replace(cfg, device="cuda"), num_envs=4)
    try:
        obs, rew, done, _ = env.step(torch.zeros(4, env.num_actions, device="cuda"))
        assert obs["actor"].device.type == "cuda" and rew.device.type == "cuda"
    finally:
        env.close()
