import math
from types import SimpleNamespace

import pytest
import torch

from robonaldo.task import rewards


@pytest.fixture(scope="module")
def motion(cfg):
    """The shipped synth_kick: these tests need nothing beside the checkout."""
    from robonaldo.motion.paths import load_motion

    return load_motion(cfg.motion)


def make_env(motion, overrides=(), n=4):
    from robonaldo.task.env import SoccerEnv
    from robonaldo.cli.compose import compose_config

    return SoccerEnv(compose_config(list(overrides)), num_envs=n, motion=motion)


def test_actor_observation_layout_is_the_papers_547(motion):
    env = make_env(motion, ["stage=2"])
    try:
        lay = env.actor_layout
        dims = {k: s.stop - s.start for k, s in lay.items()}
        assert dims == {"ref_joint_pos": 29, "ref_joint_vel": 29, "anchor_pos_b": 3, "anchor_ori_b": 6,
                        "base_ang_vel": 15, "joint_pos_rel": 145, "joint_vel": 145, "last_action": 145,
                        "ball_pos_b": 15, "target_pos_b": 15}
        assert max(s.stop for s in lay.values()) == 547
        assert max(s.stop for s in env.critic_layout.values()) == 547 + 42 + 84 + 42 + 42 + 3
    finally:
        env.close()


def test_the_env_implements_the_task_context_grouped(motion):
    """``SoccerEnv`` has every attribute ``TaskContext`` declares (stage 3: the modes too), the robot, ball and
    contacts as their groups."""
    from robonaldo.task.context import BallState, Contacts, Reference, RobotState, TaskContext
    from test_layering import protocol_members

    env = make_env(motion, ["stage=3", "stage.init_from_stage=null"], n=2)
    try:
        missing = sorted(k for k in protocol_members(TaskContext) if not hasattr(env, k))
        assert not missing, missing
        assert isinstance(env.robot, RobotState) and isinstance(env.ball, BallState)
        assert isinstance(env.contacts, Contacts) and isinstance(env.ref, Reference)
        assert env.robot.joint_pos.shape == (2, env.num_actions) and env.ball.pos.shape == (2, 3)
    finally:
        env.close()


def test_env_steps_and_observations_match_layout(motion):
    env = make_env(motion, ["stage=2"])
    try:
        obs = env.get_observations()
        assert obs["actor"].shape == (4, 547) and obs["critic"].shape == (4, 760)
        for _ in range(5):
            obs, rew, done, extras = env.step(torch.zeros(4, 29))
        assert torch.isfinite(obs["actor"]).all() and torch.isfinite(rew).all()
        assert "time_outs" in extras
        # target observation is the target in the pelvis frame: its norm is the distance to the pelvis
        tgt = obs["critic"][:, env.critic_layout["target_pos_b"]].reshape(4, 5, 3)[:, -1]
        dist = (env.target_pos - env.robot.body_pos_w[:, 0]).norm(dim=-1)
        torch.testing.assert_close(tgt.norm(dim=-1), dist, atol=1e-4, rtol=1e-4)
        # the critic is noise-free; the actor is not
        a, c = obs["actor"], obs["critic"][:, :547]
        assert not torch.allclose(a, c)
        ref = env.critic_layout["ref_joint_pos"]
        torch.testing.assert_close(a[:, ref], c[:, ref])
    finally:
        env.close()


def test_effective_weights_apply_stage_weights_and_dt(motion):
    from robonaldo.task.managers import effective_reward_terms
    from robonaldo.cli.compose import compose_config

    for stage, w_task, w_reg, alpha in (("1", 0.0, 0.0, 1.0), ("2", 0.8, 0.2, 2.0), ("3", 1.0, 0.25, 2.0)):
        cfg = compose_config([f"stage={stage}"])
        terms = {t.name: t for t in effective_reward_terms(cfg, 0.02)}
        assert terms["motion_body_pos"].weight == pytest.approx(1.0 * 0.02)
        assert terms["motion_body_pos"].params["sigma"] == pytest.approx(0.3 / alpha)
        if w_task:
            assert terms["predicted_error_ball_to_target"].weight == pytest.approx(10 * w_task * 0.02)
            assert terms["predicted_error_ball_to_target"].params["sigma"] == pytest.approx(1.0 / alpha)
        else:
            assert "robot_ball_contact" not in terms
        # joint limit is always active; other regularisers scale with w_reg (and the Stage-3 scale)
        s3 = 1.5 if stage == "3" else 1.0
        assert terms["joint_limit"].weight == pytest.approx(-10 * s3 * 0.02)
        if w_reg:
            assert terms["action_rate"].weight == pytest.approx(-0.1 * w_reg * s3 * 0.02)


class Stub:
    """The minimum an env exposes to the task terms."""

    def __init__(self, n=3):
        from robonaldo.task.soccer_state import SoccerState
        from robonaldo.cli.compose import compose_config

        self.cfg = compose_config(["stage=2"])
        self.soccer = SoccerState.zeros(n, "cpu")
        self.ball = SimpleNamespace(pos=torch.zeros(n, 3), vel=torch.zeros(n, 3), radius=self.cfg.scene.ball_radius)
        self.target_pos = torch.tensor([[5.0, 1.0, 1.0]]).repeat(n, 1)
        self.robot = SimpleNamespace(kick_foot_pos=torch.zeros(n, 3), kick_foot_vel=torch.zeros(n, 3))


def test_densified_reward_matches_analytic_ballistic_crossing():
    """A ball launched so that its ballistic path crosses the goal plane exactly at the target gives
    r = 1; a miss by 0.5 m gives exp(-0.25 / sigma^2)."""
    env = Stub()
    g = rewards.GRAVITY
    p0 = torch.tensor([1.0, 0.0, 0.115])
    vx, t_fly = 10.0, 0.4
    tgt = env.target_pos[0]
    vy = (tgt[1] - p0[1]) / t_fly
    vz = (tgt[2] - p0[2] + 0.5 * g * t_fly**2) / t_fly
    env.soccer.contacted[:] = True
    env.ball.pos[:] = p0
    env.ball.vel[:] = torch.tensor([vx, vy, vz])
    env.target_pos[:, 0] = p0[0] + vx * t_fly
    env.target_pos[1, 1] += 0.5  # world 1: target 0.5 m to the side
    env.ball.vel[2, 0] = -vx     # world 2: ball moving away from the goal -> t* < 0 -> 0
    r = rewards.predicted_error_ball_to_target(env, sigma=0.5)
    assert r[0] == pytest.approx(1.0, abs=1e-5)
    assert r[1] == pytest.approx(math.exp(-0.25 / 0.25), rel=1e-4)
    assert r[2] == 0.0
    env.soccer.contacted[0] = False
    assert rewards.predicted_error_ball_to_target(env, sigma=0.5)[0] == 0.0  # gated per world


def test_interaction_reward_factors_at_contact_and_far_away():
    env = Stub(2)
    c = type("Params", (), env.cfg.reward.task["robot_ball_contact"].params)
    r_b = env.cfg.scene.ball_radius
    # world 0: far away, ball at rest, never near the target: R_contact small, R_vel = R_force = 0
    env.robot.kick_foot_pos[0] = torch.tensor([-2.0, 0.0, 0.0])
    env.soccer.min_dist_all[:] = 4.0
    # world 1: at contact, fast ball, strong force, d_hat within sigma_g / 2
    env.soccer.contacted[1] = True
    env.robot.kick_foot_pos[1] = torch.tensor([-r_b, 0.0, 0.0])
    env.ball.vel[1] = torch.tensor([12.0, 0.0, 0.0])
    env.soccer.kick_force[1] = 50.0
    env.soccer.min_dist_all[1] = 0.5
    r = rewards.robot_ball_contact(env, **env.cfg.reward.task["robot_ball_contact"].params)
    assert r[0] == 0.0  # (R_c + R_g) * (0 + 0) / 4
    r_vel = 1 - math.exp(-((12.0 - c.v_min) ** 2) / 10)
    assert r[1] == pytest.approx((1 + 1) * (r_vel + 1) / 4, rel=1e-5)
    env.ball.vel[0] = torch.tensor([c.v_min + 1.0, 0, 0])
    d = 2.0 - r_b
    r_c = math.exp(-d / c.sigma_f)
    r_g = math.exp(-((4.0 - c.sigma_g / 2) ** 2) / (2 * c.sigma_g) ** 2)
    assert rewards.robot_ball_contact(env, **env.cfg.reward.task["robot_ball_contact"].params)[0] == pytest.approx((r_c + r_g) * (1 - math.exp(-0.1)) / 4, rel=1e-4)


def test_shot_state_tracks_post_contact_minimum_and_success():
    from robonaldo.task.soccer_state import SoccerState

    s = SoccerState.zeros(2, "cpu")
    tgt = torch.tensor([[5.0, 0.0, 1.0]] * 2)
    kw = dict(target=tgt, kick_force=torch.zeros(2), goal_plane_x=5.0, shot_threshold=0.5, burst_steps=10)
    # before contact the ball passes the target: no shot error recorded
    s.update(step=torch.tensor([1, 1]), ball_pos=tgt.clone(), ball_vel=torch.zeros(2, 3),
             kick_contact_found=torch.tensor([False, False]), **kw)
    assert torch.isinf(s.min_dist_post).all() and not s.success.any()
    s.update(step=torch.tensor([2, 2]), ball_pos=torch.tensor([[1.0, 0, 0.1]] * 2), ball_vel=torch.tensor([[9.0, 0, 0]] * 2),
             kick_contact_found=torch.tensor([True, False]), **kw)
    s.update(step=torch.tensor([3, 3]), ball_pos=torch.tensor([[5.1, 0.2, 1.0]] * 2), ball_vel=torch.zeros(2, 3),
             kick_contact_found=torch.tensor([False, False]), **kw)
    assert s.contacted.tolist() == [True, False]
    assert s.min_dist_post[0] == pytest.approx(math.hypot(0.1, 0.2), rel=1e-5)
    assert s.success.tolist() == [True, False] and s.burst_left[0] == 10
    assert s.crossed.tolist() == [True, False] and s.peak_speed[0] == pytest.approx(9.0)


def test_instability_resets_the_world_and_is_counted(motion):
    env = make_env(motion, ["dr=none"], n=3)
    try:
        env.step(torch.zeros(3, 29))
        qd = env.backend.qvel.clone()
        qd[1, 0] = float("nan")
        env.backend.set_qvel(torch.tensor([1]), qd[1:2])
        obs, rew, done, _ = env.step(torch.zeros(3, 29))
        assert done[1] and env.instabilities >= 1
        assert torch.isfinite(obs["actor"]).all() and torch.isfinite(rew).all()
        assert torch.isfinite(env.backend.qvel).all()
    finally:
        env.close()


def test_end_effector_termination_uses_stage_threshold(motion):
    env = make_env(motion, ["stage=1", "dr=none"], n=2)
    try:
        from robonaldo.task import terminations

        env.robot.body_pos_w[0, env.ee_idx[0], 2] += 0.3
        assert terminations.end_effector_height(env, 0.25).tolist()[0] is True
        assert terminations.end_effector_height(env, 0.5).tolist()[0] is False
        # the episode record names that end effector, above the reference (z^relref - z < 0), and the frame
        ee = env.ee_idx[0]
        want = float(env.ref.body_pos_rel_w[0, ee, 2] - env.robot.body_pos_w[0, ee, 2])
        env.soccer.contact_step[0] = 42   # and the step of the first ball contact (play.strip_from=contact)
        rec = env.episode_records(torch.tensor([0]))
        assert int(rec["contact_step"][0]) == 42
        assert int(rec["worst_ee"][0]) == 0 and float(rec["worst_ee_dz"][0]) == pytest.approx(want, abs=1e-6)
        assert want < -0.25 and int(rec["end_frame"][0]) == int(env.compared_frame[0])
    finally:
        env.close()


def test_resetting_one_world_leaves_the_others_contact_timers(motion):
    """Contact durations advance once per step; a reset of world 1 must not advance world 0's again."""
    env = make_env(motion, ["dr=none"], n=2)
    try:
        for _ in range(3):
            env.step(torch.zeros(2, 29))
        c = env.contacts
        before = c.contact_time.clone()
        contact = c.feet.clone()
        env._reset(torch.tensor([1]))
        assert torch.equal(c.contact_time[0], before[0])
        assert torch.equal(c.feet[0], contact[0])
        assert not c.feet[1].any() and (c.contact_time[1] == 0).all()
    finally:
        env.close()


def test_episode_records_carry_the_mean_action_rate(motion):
    """A constant action after a reset changes the action once (from 0): |c|^2 spread over the episode's steps;
    a reset world starts its sum afresh."""
    env = make_env(motion, ["stage=1", "dr=none"], n=2)
    try:
        c = torch.full((2, env.num_actions), 0.1)
        c[1] = 0.2
        for _ in range(4):
            env.step(c)
        ids = torch.tensor([0, 1])
        steps = env.episode_length_buf[ids].float()
        assert (steps == 4).all()
        want = (c.square().sum(-1) / steps).tolist()
        assert env.episode_records(ids)["action_rate"].tolist() == pytest.approx(want, rel=1e-5)
        env._reset(torch.tensor([1]))
        env.step(-c)   # world 0: one change of 2c; world 1: one of c, its first step
        rec = env.episode_records(ids)["action_rate"].tolist()
        c2 = c.square().sum(-1)
        assert rec == pytest.approx([((c2[0] + 4 * c2[0]) / 5).item(), c2[1].item()], rel=1e-5)
    finally:
        env.close()
