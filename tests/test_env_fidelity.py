"""The environment's fidelity: what the policy sees is what it is scored on, episodes last the
paper's 10 s, randomization is per episode, observation noise belongs to its sample, the goal round resets."""

import dataclasses
from operator import attrgetter

import pytest
import torch

from robonaldo.core.config import TermCfg


@pytest.fixture(scope="module")
def motion(cfg):
    from robonaldo.motion.paths import load_motion

    return load_motion(cfg.motion)


def make_env(cfg, motion, n=2, evaluation=False, **replace):
    from robonaldo.task.env import SoccerEnv

    return SoccerEnv(dataclasses.replace(cfg, **replace), num_envs=n, motion=motion, evaluation=evaluation)


def start_at(cfg, frame):
    return dataclasses.replace(cfg.events, start_frame=TermCfg(fn="fixed_start_frame", params={"frame": frame}))


def test_reward_scores_the_reference_frame_the_policy_observed(cfg, motion):
    from robonaldo.cli.compose import compose_config

    c = compose_config(["dr=none"])
    env = make_env(c, motion, events=start_at(c, 100))
    try:
        lay = env.actor_layout["ref_joint_pos"]
        seen = env.get_observations()["critic"][:, lay]
        torch.testing.assert_close(seen, env.motion.joint_pos(torch.tensor([100, 100])))
        frames_at_reward = []
        compute = env.rewards.compute
        env.rewards.compute = lambda e: (frames_at_reward.append(e.frame.clone()), compute(e))[1]
        obs, *_ = env.step(torch.zeros(2, 29))
        assert frames_at_reward[0].tolist() == [100, 100]
        torch.testing.assert_close(obs["critic"][:, lay], env.motion.joint_pos(torch.tensor([101, 101])))
    finally:
        env.close()


def test_episode_lasts_the_papers_10_s_past_the_clips_end(cfg, motion):
    """Started 5 frames before the clip's end, the episode runs to its 500-step time-out; the reference holds
    the last frame."""
    from robonaldo.cli.compose import compose_config

    c = compose_config(["dr=none"])
    last = motion.num_frames - 1
    env = make_env(c, motion, events=start_at(c, last - 5), termination={})
    try:
        assert env.max_episode_length == 500
        for i in range(env.max_episode_length - 1):
            _, _, done, extras = env.step(torch.zeros(2, 29))
            assert not done.any(), f"episode ended at step {i + 1}"
        assert env.frame.tolist() == [last, last]
        _, _, done, extras = env.step(torch.zeros(2, 29))
        assert done.all() and extras["time_outs"].all()
    finally:
        env.close()


def test_contact_randomization_is_drawn_per_episode_and_reads_static_friction(cfg, motion):
    from robonaldo.cli.compose import compose_config

    c = compose_config([])
    reset = dict(c.dr.reset)
    reset["randomize_robot_contact"] = TermCfg(params={"static_friction": [0.4, 0.4], "dynamic_friction": [0.5, 1.2],
                                                       "restitution": [0.0, 0.5]})
    env = make_env(c, motion, dr=dataclasses.replace(c.dr, reset=reset))
    try:
        geom = env.scene.robot_geoms[0]
        friction = lambda: float(env.backend.model_of(0).geom_friction[geom, 0])  # noqa: E731
        damping = lambda: float(env.backend.model_of(0).geom_solref[geom, 1])  # noqa: E731
        assert friction() == pytest.approx(0.4)  # the dynamic draw is kept <= the static one
        before = damping()
        env._reset(torch.tensor([0]))
        assert damping() != before, "restitution was not redrawn at the episode's reset"
    finally:
        env.close()


def test_torso_com_is_redrawn_per_episode(cfg, motion):
    env = make_env(cfg, motion)
    try:
        torso = env.scene.body_id(env.layout.anchor_body)
        before = env.backend.model_of(1).body_ipos[torso].copy()
        env._reset(torch.tensor([1]))
        assert (env.backend.model_of(1).body_ipos[torso] != before).any()
    finally:
        env.close()


def test_actor_history_keeps_the_noisy_samples_it_showed(cfg, motion):
    """A history term's sample k at step t+1 is its sample k+1 at step t, noise included (today's noise is not
    redrawn over the whole history)."""
    from robonaldo.cli.compose import compose_config

    env = make_env(compose_config(["dr=none"]), motion)
    try:
        sl, h = env.actor_layout["joint_vel"], 5
        for _ in range(2):
            env.step(torch.zeros(2, 29))
        before = env.get_observations()["actor"][:, sl].reshape(2, h, -1)
        after = env.step(torch.zeros(2, 29))[0]["actor"][:, sl].reshape(2, h, -1)
        alive = ~env.extras["time_outs"] & ~env.terminated
        torch.testing.assert_close(after[alive, :-1], before[alive, 1:])
        assert not torch.equal(after[alive, -1], before[alive, -1])
    finally:
        env.close()


def test_history_longer_than_the_ring_is_the_last_samples_oldest_first(cfg, motion):
    """Past the ring buffer's length (5), a history term still shows its last 5 samples, oldest first, and a world
    reset at this step shows its first sample 5 times (critic: the clean samples, read back from the term)."""
    from robonaldo.cli.compose import compose_config

    env = make_env(compose_config(["dr=none"]), motion, n=4)
    try:
        sl, h = env.critic_layout["joint_vel"], 5
        seen, reset_at = [env.robot.joint_vel.clone()], [torch.ones(4, dtype=torch.bool)]
        for _ in range(8):
            obs, _, done, _ = env.step(torch.zeros(4, 29))
            seen.append(env.robot.joint_vel.clone())
            reset_at.append(done.clone())
        got = obs["critic"][:, sl].reshape(4, h, -1)
        recent = torch.stack(reset_at[-h:]).any(0)
        kept = ~recent
        torch.testing.assert_close(got[kept], torch.stack(seen[-h:], 1)[kept])
        fresh = reset_at[-1]
        torch.testing.assert_close(got[fresh], seen[-1][fresh, None].expand(-1, h, -1))
        assert kept.any() or fresh.any()
    finally:
        env.close()


def step_until_some_reset(env, steps: int = 60) -> torch.Tensor:
    """Zero-action steps until one that resets some worlds but not all; returns its done mask."""
    for _ in range(steps):
        done = env.step(torch.zeros(env.num_envs, env.num_actions))[2]
        if done.any() and not done.all():
            break
    assert done.any() and not done.all()
    return done


def test_a_reset_rereads_only_its_worlds_and_matches_a_full_read(cfg, motion):
    """After a step that reset some worlds (their rows re-read from the backend), every decoded reading equals a
    full read of all worlds."""
    from robonaldo.cli.compose import compose_config

    env = make_env(compose_config([]), motion, n=6)
    try:
        step_until_some_reset(env)
        names = ("qpos_full", "qvel_full", "ball.pos", "ball.vel", "robot.imu_ang_vel", "robot.imu_lin_vel",
                 "robot.joint_pos", "robot.joint_vel", "contacts.feet_now", "contacts.undesired", "contacts.kick_found",
                 "contacts.kick_force", "state_finite")
        partial = {k: attrgetter(k)(env).clone() for k in names}
        robot = [x.clone() for x in (env.robot.body_pos_w, env.robot.body_quat_w, env.robot.body_lin_vel_w)]
        env._read_state()
        for k in names:
            torch.testing.assert_close(partial[k], attrgetter(k)(env), msg=k)
        for a, b in zip(robot, (env.robot.body_pos_w, env.robot.body_quat_w, env.robot.body_lin_vel_w)):
            torch.testing.assert_close(a, b)
    finally:
        env.close()


def test_anchor_frame_terms_see_the_reset_worlds_new_state(cfg, motion):
    """The critic's body terms share one rotation per reading (``BodyStates.derived``); a reset's re-read clears it,
    so a term read after a reset shows the reset worlds' new bodies, as the term computed from scratch does."""
    from robonaldo.task import observations
    from robonaldo.cli.compose import compose_config
    from robonaldo.core.rotations import quat_apply_inverse

    def fresh(env, field):
        r = env.robot
        v = getattr(r, field) - (r.anchor_pos_w[:, None] if field == "body_pos_w" else 0.0)
        return quat_apply_inverse(r.anchor_quat_w[:, None].expand(-1, v.shape[1], -1), v).flatten(1)

    env = make_env(compose_config([]), motion, n=6)
    try:
        done = step_until_some_reset(env)
        critic = env.get_observations()["critic"]
        for name, field in (("body_pos_b", "body_pos_w"), ("body_lin_vel_b", "body_lin_vel_w"),
                            ("body_ang_vel_b", "body_ang_vel_w")):
            torch.testing.assert_close(critic[:, env.critic_layout[name]], fresh(env, field), msg=name)
        before = observations.body_pos_b(env).clone()
        env._reset(done.nonzero().flatten())   # after the terms were computed on this reading
        after = observations.body_pos_b(env)
        torch.testing.assert_close(after, fresh(env, "body_pos_w"))
        assert not torch.allclose(after[done], before[done]) and torch.equal(after[~done], before[~done])
    finally:
        env.close()


def test_goal_round_resets_after_its_delay_in_training_only():
    from robonaldo.task.soccer_state import SoccerState

    tgt = torch.tensor([[5.0, 0.0, 1.0]])
    kw = dict(target=tgt, kick_force=torch.zeros(1), goal_plane_x=5.0, shot_threshold=0.5, burst_steps=2)

    def run(delay):
        s = SoccerState.zeros(1, "cpu")
        s.update(step=torch.tensor([1]), ball_pos=torch.tensor([[1.0, 0, 0.1]]), ball_vel=torch.zeros(1, 3),
                 kick_contact_found=torch.tensor([True]), round_reset_delay=delay, **kw)
        hist = []
        for step in range(2, 8):
            s.update(step=torch.tensor([step]), ball_pos=tgt.clone(), ball_vel=torch.zeros(1, 3),
                     kick_contact_found=torch.tensor([False]), round_reset_delay=delay, **kw)
            hist.append((bool(s.success), bool(s.contacted), int(s.burst_left)))
        return hist

    # success at step 2; with a delay of 3 the round is cleared at step 5 and nothing scores without a new contact
    assert run(3) == [(True, True, 2), (True, True, 1), (True, True, 0), (False, False, 0), (False, False, 0),
                      (False, False, 0)]
    assert run(0)[-1] == (True, True, 0)


def test_stage1_ball_sits_at_the_motions_own_ball(cfg, motion):
    """The ball fits the motion: Stage 1 (no spawn range) puts it where the kick foot touches it at the strike."""
    from robonaldo.cli.compose import compose_config

    env = make_env(compose_config(["dr=none"]), motion)
    try:
        torch.testing.assert_close(env.ball.pos, torch.as_tensor(motion.ball_nominal, dtype=torch.float32).repeat(2, 1),
                                   atol=1e-4, rtol=0)
        assert (env.ball.pos[:, :2] - torch.tensor(cfg.scene.ball_nominal[:2])).norm(dim=-1).min() > 0.05
    finally:
        env.close()
