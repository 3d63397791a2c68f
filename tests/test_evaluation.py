"""Paper metrics on scripted ball trajectories with known answers (section "Setup and metrics")."""

import numpy as np
import pytest
import torch

from robonaldo.results.metrics import episode_table, summarize
from robonaldo.task.soccer_state import SoccerState


def play(ball_path, contact_at, target, fell=False, cfg=None):
    """Run SoccerState over a scripted ball trajectory [T, 3] (velocity by differences at 50 Hz)."""
    from robonaldo.cli.compose import compose_config

    cfg = cfg or compose_config([])
    s = SoccerState.zeros(1, "cpu")
    p = torch.tensor(ball_path, dtype=torch.float32)
    v = torch.zeros_like(p)
    v[1:] = (p[1:] - p[:-1]) / 0.02
    tgt = torch.tensor([target], dtype=torch.float32)
    for t in range(len(p)):
        s.update(step=torch.tensor([t + 1]), ball_pos=p[t:t + 1], ball_vel=v[t:t + 1], target=tgt,
                 kick_contact_found=torch.tensor([t + 1 == contact_at]), kick_force=torch.zeros(1),
                 goal_plane_x=cfg.scene.goal_plane_x, shot_threshold=0.5, burst_steps=10, direction_delay=5)
    rec = {"contacted": s.contacted.numpy(), "min_dist_post": s.min_dist_post.numpy(),
           "min_dist_all": s.min_dist_all.numpy(), "peak_speed": s.peak_speed_any.numpy(),
           "peak_speed_post": s.peak_speed.numpy(), "fell": np.array([fell]), "crossed": s.crossed.numpy(),
           "cross_point": s.cross_point.numpy(), "target": tgt.numpy(), "direction_cos": s.direction_cos.numpy(),
           "length": np.array([len(p)])}
    return episode_table(rec, cfg).iloc[0]


def straight_shot(end, steps=40, start=(1.0, -0.2, 0.115), rest=10):
    start, end = np.array(start), np.array(end)
    path = [start] * rest + [start + (end - start) * k / steps for k in range(1, steps + 1)]
    return np.array(path)


def test_on_target_shot_succeeds_with_known_error_and_speed():
    target = (5.0, 0.0, 1.0)
    path = straight_shot((5.0, 0.3, 1.0))  # ends 0.3 m beside the target
    ep = play(path, contact_at=11, target=target)
    assert ep.contact and ep.alive and ep.success_05 and ep.success_10
    nearest = np.linalg.norm(path[10:] - np.array(target), axis=1).min()  # post-contact steps only
    assert ep.shot_error == pytest.approx(nearest, rel=1e-5) and nearest < 0.3 + 1e-9
    expected_speed = np.linalg.norm(np.array((5.0, 0.3, 1.0)) - (1.0, -0.2, 0.115)) / 40 / 0.02
    assert ep.peak_speed == pytest.approx(expected_speed, rel=1e-3)
    assert ep.crossed and ep.cross_y == pytest.approx(0.3, abs=1e-3)
    aim = (np.array(target) - path[10])[:2]  # from the ball at contact
    vel = (path[-1] - path[0])[:2]
    assert ep.direction_cos == pytest.approx(aim @ vel / np.linalg.norm(aim) / np.linalg.norm(vel), rel=1e-4)
    assert ep.failure == "ok"


def test_miss_between_thresholds():
    path = straight_shot((5.0, 0.8, 1.0))
    ep = play(path, contact_at=11, target=(5.0, 0.0, 1.0))
    nearest = np.linalg.norm(path[10:] - np.array((5.0, 0.0, 1.0)), axis=1).min()
    assert 0.5 < nearest < 1.0
    assert ep.success_10 and not ep.success_05 and ep.shot_error == pytest.approx(nearest, rel=1e-5)


def test_no_contact_counts_the_resting_ball_distance():
    """Without contact the ball does not move: shot error = distance of the resting ball to the target,
    as the paper's PPO row (4.72 m at 0% contact); a ball that passes the target before any contact
    does not count as a success."""
    target = (5.0, 0.0, 1.0)
    rest = np.array([[1.0, -0.2, 0.115]] * 30)
    ep = play(rest, contact_at=-1, target=target)
    assert not ep.contact and not ep.success_10 and ep.failure == "no_contact"
    assert ep.shot_error == pytest.approx(np.linalg.norm(np.array(target) - rest[0]), rel=1e-5)
    flyby = straight_shot((5.0, 0.0, 1.0))
    ep = play(flyby, contact_at=-1, target=target)
    assert not ep.success_05 and ep.shot_error == pytest.approx(0.0, abs=1e-5)


def test_fall_and_weak_shot_labels():
    target = (5.0, 0.0, 1.0)
    ep = play(straight_shot((5.0, 0.1, 1.0)), contact_at=11, target=target, fell=True)
    assert not ep.alive and ep.failure == "fell" and ep.success_05  # success is about the ball; alive separate
    slow = straight_shot((1.5, -0.2, 0.115), steps=40)  # 0.5 m in 0.8 s: 0.6 m/s
    ep = play(slow, contact_at=11, target=target)
    assert ep.failure == "weak_shot" and ep.peak_speed < 1.0


def test_summary_is_in_percent_and_means():
    import pandas as pd

    df = pd.DataFrame({"success_05": [True, False], "success_10": [True, True], "shot_error": [0.3, 0.9],
                       "peak_speed": [10.0, 12.0], "contact": [True, True], "alive": [True, False],
                       "direction_cos": [0.9, np.nan], "failure": ["ok", "fell"]})
    s = summarize(df)
    assert s["success_05"] == 50.0 and s["success_10"] == 100.0 and s["alive"] == 50.0
    assert s["shot_error"] == pytest.approx(0.6) and s["peak_speed"] == 11.0
    assert s["direction_cos"] == pytest.approx(0.9) and s["failures"] == {"ok": 1, "fell": 1}
    assert "action_rate" not in s   # older records have none
    s = summarize(df.assign(action_rate=[3.0, 5.0]))
    assert s["action_rate"] == 4.0


def test_eval_takes_the_policy_groups_from_the_checkpoint(tmp_path, cfg):
    """The network, observation and termination tables a policy was trained with come from its checkpoint, so
    a checkpoint of another network size or table evaluates without repeating the training overrides."""
    import dataclasses

    import torch

    from robonaldo.learn.policy import checkpoint_config
    from robonaldo.learn.train import asdict_safe

    ppo = dataclasses.replace(cfg.method.ppo, actor_hidden_dims=[32], critic_hidden_dims=[16])
    trained = dataclasses.replace(cfg, method=dataclasses.replace(cfg.method, ppo=ppo),
                                  termination={k: v for k, v in cfg.termination.items() if k != "anchor_orientation"})
    path = tmp_path / "model_0.pt"
    torch.save({"infos": {"config": asdict_safe(trained)}}, path)
    got = checkpoint_config(path, dataclasses.replace(cfg, seed=5))
    assert got.method.ppo.actor_hidden_dims == [32] and got.method.ppo.critic_hidden_dims == [16]
    assert sorted(got.termination) == ["anchor_height", "end_effector_height", "nonfinite_state"]
    assert got.seed == 5 and got.regime == cfg.regime


def test_conf_terminations_are_the_checkpoints_stage_unless_the_command_names_one():
    """eval.terminations=conf and other_than_conf judge a Stage-2 checkpoint by Stage 2's conf/ terminations
    (its stage/ thresholds) when the command gives no stage=, and by the named stage's when it does; other
    overrides still apply."""
    from robonaldo.cli.compose import compose_config, stage_terminations

    thresholds = lambda terms: {k: v.params.get("threshold") for k, v in terms.items()}
    cfg1, cfg2 = compose_config(["stage=1"]), compose_config(["stage=2"])
    (conf1, stage1), (conf2, stage2) = (cfg1.stage, cfg1.termination), (cfg2.stage, cfg2.termination)
    assert thresholds(stage1) != thresholds(stage2)
    assert thresholds(stage2)["anchor_height"] == conf2.anchor_dz_termination
    assert thresholds(stage1)["anchor_height"] == conf1.anchor_dz_termination != conf2.anchor_dz_termination
    by_ckpt = stage_terminations([], compose_config([]))
    assert by_ckpt(1) == stage1 and by_ckpt(2) == stage2
    named = stage_terminations(["stage=2"], compose_config(["stage=2"]))
    assert named(1) == stage2 and named(2) == stage2
    drift = ["train=cpu_long_drift", "termination.anchor_drift.params.threshold=0.3"]
    with_drift = stage_terminations(drift, compose_config(drift))(2)
    assert with_drift["anchor_drift"].params["threshold"] == 0.3
    assert thresholds(with_drift)["anchor_height"] == conf2.anchor_dz_termination


def test_end_effector_ends_count_each_body_and_side_with_their_frames(cfg):
    """summarize's end_effector_ends: the EEF Delta p_z ends by end effector and side (below: z^relref - z > 0),
    with the quartiles of their end frames; other endings are not counted."""
    import pandas as pd

    ee = list(cfg.robot.ee_bodies)
    rec = {"worst_ee": np.array([1, 1, 1, 1, 0, 2]), "worst_ee_dz": np.array([0.3, 0.26, 0.4, -0.3, 0.27, 0.1]),
           "end_frame": np.array([270, 271, 272, 280, 100, 50])}
    from robonaldo.results.metrics import end_effector_columns, end_effector_ends

    df = pd.DataFrame({**end_effector_columns(rec, ee), "ended_by": ["end_effector_height"] * 5 + ["anchor_height"]})
    got = end_effector_ends(df)
    assert list(got) == [f"{ee[1]} below", f"{ee[0]} below", f"{ee[1]} above"]
    assert got[f"{ee[1]} below"] == {"episodes": 3, "end_frame_quartiles": [270.5, 271.0, 271.5]}
    assert got[f"{ee[1]} above"]["episodes"] == 1 and got[f"{ee[0]} below"]["end_frame_quartiles"] == [100.0] * 3
    assert end_effector_columns({"contacted": np.zeros(2)}, ee) == {}   # records from before they were kept


def test_missed_balls_give_the_closest_kick_gap_and_the_drift_then():
    """SoccerState keeps each world's closest kick-ankle/ball gap and the anchor offset at that step (cleared with
    the shot round); summarize's missed_balls gives their quartiles over the episodes without contact only."""
    import pandas as pd

    from robonaldo.results.metrics import kick_gap_columns, missed_balls, missed_line

    s = SoccerState.zeros(2, "cpu")
    common = dict(ball_pos=torch.zeros(2, 3), ball_vel=torch.zeros(2, 3), target=torch.ones(2, 3),
                  kick_contact_found=torch.zeros(2, dtype=torch.bool), kick_force=torch.zeros(2), goal_plane_x=5.0,
                  shot_threshold=0.5, burst_steps=0)
    for k, (gap, drift) in enumerate([([0.5, 0.2], [0.1, 0.1]), ([0.3, 0.4], [0.2, 0.6]), ([0.4, 0.1], [0.9, 0.7])]):
        s.update(step=torch.tensor([k + 1, k + 1]), kick_gap=torch.tensor(gap), anchor_drift=torch.tensor(drift),
                 **common)
    assert s.min_kick_gap.tolist() == pytest.approx([0.3, 0.1]) and s.drift_at_min_kick_gap.tolist() == pytest.approx([0.2, 0.7])
    s.reset_round(torch.tensor([True, False]))
    assert s.min_kick_gap[0] == float("inf") and s.min_kick_gap[1] == pytest.approx(0.1)

    rec = {"min_kick_gap": np.array([0.3, 0.1, 0.02, 0.5]), "drift_at_min_kick_gap": np.array([0.2, 0.7, 0.1, 0.4])}
    df = pd.DataFrame({**kick_gap_columns(rec), "contact": [False, False, True, False],
                       "alive": [True, False, True, True]})
    got = missed_balls(df)
    assert got["episodes"] == 3 and got["alive"] == 2
    assert got["kick_gap_quartiles"] == pytest.approx([0.2, 0.3, 0.4])
    assert got["drift_quartiles"] == pytest.approx([0.3, 0.4, 0.55])
    assert missed_balls(df.assign(contact=True))["kick_gap_quartiles"] == []
    line = missed_line({"missed_balls": got})
    assert line.startswith("3 episodes without contact (2 alive): closest kick-ankle to ball gap 0.30 m") and "0.40 m" in line
    assert missed_line({"missed_balls": missed_balls(df.assign(contact=True))}) == "" == missed_line({})
    assert kick_gap_columns({"contacted": np.zeros(2)}) == {}   # records from before they were kept
