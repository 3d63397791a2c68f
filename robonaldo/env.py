"""``SoccerEnv``: the RoboNaldo task for Stages 1-2 as an rsl-rl ``VecEnv`` over a physics backend.

Actions are joint-position targets (default pose + BeyondMimic action scale * action), 50 Hz control over
200 Hz physics, 10 s episodes. Observations, rewards, terminations and resets are batched torch operations.
Step order (as mjlab): act -> physics -> read state -> task state -> terminations -> rewards -> pushes ->
resets -> observations.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from tensordict import TensorDict

from robonaldo import events, terminations
from robonaldo.config import Config
from robonaldo.observations import ObservationBuffer, actor_terms, critic_extra_terms, layout
from robonaldo.physics import make_backend
from robonaldo.rewards import effective_weights
from robonaldo.scene import actuator_params, build_scene, default_joint_pos, joint_names
from robonaldo.soccer_state import SoccerState


@dataclass
class BodyStates:
    """Tracked-body states in the world frame: [N, 14, .], plus the anchor (torso)."""

    body_pos_w: torch.Tensor
    body_quat_w: torch.Tensor
    body_lin_vel_w: torch.Tensor
    body_ang_vel_w: torch.Tensor
    anchor_idx: int

    @property
    def anchor_pos_w(self) -> torch.Tensor:
        return self.body_pos_w[:, self.anchor_idx]

    @property
    def anchor_quat_w(self) -> torch.Tensor:
        return self.body_quat_w[:, self.anchor_idx]


@dataclass
class Reference(BodyStates):
    """The reference at each world's frame, with BeyondMimic's anchor-relative body poses."""

    joint_pos: torch.Tensor = None
    joint_vel: torch.Tensor = None
    body_pos_rel_w: torch.Tensor = None
    body_quat_rel_w: torch.Tensor = None


class SoccerEnv:
    """rsl-rl VecEnv (duck-typed: num_envs, num_actions, max_episode_length, episode_length_buf, device, cfg)."""

    def __init__(self, cfg: Config, num_envs: int | None = None, device: str = "cpu", motion=None,
                 evaluation: bool = False):
        from robonaldo.motion.library import MotionLibrary
        from robonaldo.motion.paths import load_motion

        self.cfg = cfg
        self.evaluation = evaluation  # regime ball sampling, fixed start frame, per-episode records
        self.num_envs = num_envs or cfg.env.num_envs
        self.device = torch.device(device)
        self.gen = torch.Generator(device=self.device).manual_seed(cfg.seed)
        torch.manual_seed(cfg.seed)
        self.scene = build_scene(cfg.robot, cfg.scene, cfg.sim)
        self.backend = make_backend(self.scene, cfg.sim, self.num_envs, device)
        self.step_dt = cfg.sim.timestep * cfg.sim.decimation
        self.max_episode_length = int(round(cfg.env.episode_length_s / self.step_dt))
        self.num_actions = len(joint_names())

        motion = motion if motion is not None else load_motion(cfg.motion)
        tracked = list(cfg.robot.tracked_bodies)
        self.motion = MotionLibrary(motion, cfg.motion, tracked, cfg.robot.anchor_body, device=device, dt=self.step_dt)
        self.motion_strike_frame = motion.strike_frame
        lead = cfg.regime.start_before_strike_s
        self.eval_start_frame = cfg.eval.start_frame if lead is None or motion.strike_frame < 0 else \
            max(motion.strike_frame - int(round(lead / self.step_dt)), 0)
        self.anchor_idx = tracked.index(cfg.robot.anchor_body)
        self.feet_idx = [tracked.index(b) for b in cfg.robot.feet_bodies]
        self.ee_idx = [tracked.index(b) for b in cfg.robot.ee_bodies]
        self.kick_idx = tracked.index(cfg.robot.kick_foot)
        self.obs_frame_idx = tracked.index("pelvis" if cfg.env.ball_frame == "pelvis" else cfg.robot.anchor_body)

        act = actuator_params(cfg.robot)
        f32 = dict(dtype=torch.float32, device=self.device)
        self.action_scale = torch.tensor(act.action_scale, **f32)
        self.kp, self.kd = torch.tensor(act.stiffness, **f32), torch.tensor(act.damping, **f32)
        self.effort = torch.tensor(act.effort, **f32)
        self.default_joint_pos = torch.tensor(default_joint_pos(cfg.robot), **f32)
        m = self.scene.model
        rng = torch.tensor(m.jnt_range[1:1 + self.num_actions], **f32)
        mid, half = rng.mean(-1), (rng[:, 1] - rng[:, 0]) / 2 * cfg.robot.soft_joint_limit_factor
        self.soft_limits = torch.stack([mid - half, mid + half], dim=-1)

        n, na = self.num_envs, self.num_actions
        self.actions = torch.zeros(n, na, **f32)
        self.prev_actions = torch.zeros_like(self.actions)
        self.prev_prev_actions = torch.zeros_like(self.actions)
        self.encoder_bias = torch.zeros(n, na, **f32)
        max_delay = cfg.dr.actuator_delay_steps[1] if cfg.dr.enabled else 0
        self.delay = torch.zeros(n, dtype=torch.long, device=self.device)
        self.target_hist = torch.zeros(max_delay + 1, n, na, **f32)
        self.push_timer = torch.full((n,), float("inf"), **f32)
        self.frame = torch.zeros(n, dtype=torch.long, device=self.device)
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=self.device)
        self.target_pos = torch.zeros(n, 3, **f32)
        self.soccer = SoccerState.zeros(n, self.device)
        self.terminated = torch.zeros(n, dtype=torch.bool, device=self.device)
        self.stalled = torch.zeros(n, dtype=torch.bool, device=self.device)
        self.feet_contact = torch.zeros(n, 2, dtype=torch.bool, device=self.device)
        self.contact_time = torch.zeros(n, 2, **f32)
        self.short_contact_liftoff = torch.zeros(n, 2, dtype=torch.bool, device=self.device)
        self.undesired_contact = torch.zeros(n, dtype=torch.bool, device=self.device)
        self.instabilities = 0

        self.terms = effective_weights(cfg, self.step_dt)
        self.episode_sums = {t.name: torch.zeros(n, **f32) for t in self.terms}
        self.obs_buf = ObservationBuffer(self, cfg.env.history)
        self.actor_layout = layout(actor_terms(), cfg.env.history)
        self.critic_layout = layout(actor_terms() + critic_extra_terms(), cfg.env.history)

        if cfg.dr.enabled:
            events.startup_randomization(self)
        self._read_state()
        self._reset(torch.arange(n, device=self.device))
        self._obs = self._compute_obs()
        self.extras: dict = {}

    # -- state -------------------------------------------------------------------------------------------
    def _block(self, name: str, sens: torch.Tensor) -> torch.Tensor:
        b = self.scene.blocks[name]
        x = sens[..., b.start:b.stop]
        return x.reshape(*x.shape[:-1], b.count, b.dim) if b.count > 1 else x

    def _read_state(self) -> None:
        s = self.backend.sensordata.to(self.device, torch.float32)
        self.robot = BodyStates(self._block("body_pos", s), self._block("body_quat", s),
                                self._block("body_lin_vel", s), self._block("body_ang_vel", s), self.anchor_idx)
        self.ball_pos, self.ball_vel = self._block("ball_pos", s), self._block("ball_lin_vel", s)
        self.imu_ang_vel, self.imu_lin_vel = self._block("imu_ang_vel", s), self._block("imu_lin_vel", s)
        qpos, qvel = self.backend.qpos.to(self.device, torch.float32), self.backend.qvel.to(self.device, torch.float32)
        self.joint_pos = qpos[:, 7:7 + self.num_actions]
        self.joint_vel = qvel[:, 6:6 + self.num_actions]
        self.kick_foot_pos = self.robot.body_pos_w[:, self.kick_idx]
        self.kick_foot_vel = self.robot.body_lin_vel_w[:, self.kick_idx]
        self.obs_frame_pos = self.robot.body_pos_w[:, self.obs_frame_idx]
        self.obs_frame_quat = self.robot.body_quat_w[:, self.obs_frame_idx]
        count = lambda name: self._block(name, s)[:, 0]  # noqa: E731
        self.feet_contact_now = torch.stack([count("contact_left_foot_floor") > 0,
                                             count("contact_right_foot_floor") > 0], -1)
        other = count("contact_robot_floor") - count("contact_left_foot_floor") - count("contact_right_foot_floor") \
            - count("contact_left_hand_floor") - count("contact_right_hand_floor")
        self.undesired_contact = other > 0
        sub = self.backend.sensordata_substeps.to(self.device, torch.float32)
        kick = self._block("contact_kick_foot_ball", sub)  # [N, k, 4]
        self.kick_contact_found = (kick[..., 0] > 0).any(-1)
        self.kick_contact_force = kick[..., 1:].norm(dim=-1).amax(-1)

    def _update_feet_contact(self) -> None:
        """Once per step: foot contact, its duration, and lift-offs after a too-short contact."""
        contact = self.feet_contact_now
        liftoff = self.feet_contact & ~contact
        self.short_contact_liftoff = liftoff & (self.contact_time < self.cfg.reward.feet_min_contact_s)
        self.contact_time = torch.where(contact, self.contact_time + self.step_dt, torch.zeros_like(self.contact_time))
        self.feet_contact = contact

    def _update_reference(self) -> None:
        lib, f = self.motion, self.frame
        pos_rel, quat_rel = lib.relative_body_poses(f, self.robot.anchor_pos_w, self.robot.anchor_quat_w)
        self.ref = Reference(lib.body_pos_w(f), lib.body_quat_w(f), lib.body_lin_vel_w(f), lib.body_ang_vel_w(f),
                             self.anchor_idx, lib.joint_pos(f), lib.joint_vel(f), pos_rel, quat_rel)

    @property
    def joint_torque(self) -> torch.Tensor:
        """PD torque of the position actuators, clipped to the effort limits."""
        tau = self.kp * (self.ctrl - self.joint_pos) - self.kd * self.joint_vel
        return torch.maximum(torch.minimum(tau, self.effort), -self.effort)

    # -- VecEnv ------------------------------------------------------------------------------------------
    def get_observations(self) -> TensorDict:
        return self._obs

    def step(self, actions: torch.Tensor):
        self.prev_prev_actions = self.prev_actions
        self.prev_actions = self.actions
        self.actions = actions.to(self.device, torch.float32).clone()
        target = self.default_joint_pos + self.action_scale * self.actions - self.encoder_bias
        self.target_hist = torch.cat([target[None], self.target_hist[:-1]], dim=0)
        self.ctrl = self.target_hist[self.delay, torch.arange(self.num_envs, device=self.device)]
        t_before = self.backend.time.clone()
        self.backend.step(self.ctrl)
        self.stalled = (self.backend.time - t_before) < 0.5 * self.step_dt
        self._read_state()
        self._update_feet_contact()

        self.episode_length_buf += 1
        self.frame = (self.frame + 1).clamp(max=self.motion.num_frames - 1)
        self._update_reference()
        self.soccer.update(step=self.episode_length_buf, ball_pos=self.ball_pos, ball_vel=self.ball_vel,
                           target=self.target_pos, kick_contact_found=self.kick_contact_found,
                           kick_force=self.kick_contact_force, goal_plane_x=self.cfg.scene.goal_plane_x,
                           shot_threshold=self.cfg.stage.shot_threshold, burst_steps=self.cfg.reward.goal_burst_steps,
                           direction_delay=self.cfg.eval.direction_delay_steps)

        st, tc = self.cfg.stage, self.cfg.env.termination
        unstable = terminations.instability(self, tc.max_qvel)
        self.terminated = (terminations.anchor_height(self, st.anchor_dz_termination)
                           | terminations.anchor_orientation(self, tc.anchor_ori)
                           | terminations.end_effector_height(self, st.eef_dz_termination) | unstable)
        time_out = (self.episode_length_buf >= self.max_episode_length) | (self.frame >= self.motion.num_frames - 1)
        time_out &= ~self.terminated

        reward = torch.zeros(self.num_envs, device=self.device)
        for t in self.terms:
            value = t.fn(self, t.sigma) if t.sigma is not None else t.fn(self)
            value = torch.nan_to_num(value, nan=0.0, posinf=0.0, neginf=0.0)
            self.episode_sums[t.name] += value * t.weight
            reward += value * t.weight
        reward = torch.where(unstable, torch.zeros_like(reward), reward)

        if self.cfg.dr.enabled:
            events.push_robots(self)
        dones = self.terminated | time_out
        self.extras = {"time_outs": time_out, "log": {}}
        done_ids = dones.nonzero().flatten()
        if unstable.any():
            self.instabilities += int(unstable.sum())
        self.motion.record_failures(self.frame[self.terminated & ~unstable])
        self.motion.update()
        if done_ids.numel():
            if self.evaluation:
                self.extras["episodes"] = self.episode_records(done_ids)
            self._log_episodes(done_ids)
            self._reset(done_ids)
        self.extras["log"]["/Metrics/instabilities_total"] = float(self.instabilities)
        self._obs = self._compute_obs(done_ids)
        return self._obs, reward, dones, self.extras

    # -- resets ------------------------------------------------------------------------------------------
    def _reset(self, ids: torch.Tensor) -> None:
        n = ids.numel()
        if self.evaluation:
            frames = torch.full((n,), self.eval_start_frame, dtype=torch.long, device=self.device)
        else:
            frames = self.motion.sample_start(n, self.gen)
        qpos, qvel = events.reference_state(self, ids, frames)
        ball, ball_vel, target = events.ball_and_target(self, n)
        if self.evaluation:
            ball, ball_vel = events.regime_ball(self, n, frames)
        full_q = torch.zeros(n, self.backend.nq, dtype=torch.float64)
        full_v = torch.zeros(n, self.backend.nv, dtype=torch.float64)
        full_q[:, :qpos.shape[1]] = qpos.double().cpu()
        full_v[:, :qvel.shape[1]] = qvel.double().cpu()
        bq, bv = self.scene.ball_qpos, self.scene.ball_qvel
        full_q[:, bq.start:bq.start + 3] = ball.double().cpu()
        full_q[:, bq.start + 3] = 1.0
        full_v[:, bv.start:bv.start + 3] = ball_vel.double().cpu()
        self.backend.reset(ids, full_q, full_v)
        self.frame[ids] = frames
        self.episode_length_buf[ids] = 0
        self.target_pos[ids] = target
        self.soccer.reset(ids)
        for buf in (self.actions, self.prev_actions, self.prev_prev_actions):
            buf[ids] = 0.0
        self.target_hist[:, ids] = qpos[None, :, 7:].float()
        self.encoder_bias[ids] = 0.0
        self.delay[ids] = 0
        if self.cfg.dr.enabled:
            events.episode_randomization(self, ids)
        self.contact_time[ids] = 0.0
        for v in self.episode_sums.values():
            v[ids] = 0.0
        self._read_state()  # pure reads: the other worlds' contact timers are not advanced again
        self.feet_contact[ids] = False
        self.short_contact_liftoff[ids] = False
        self._update_reference()
        self.ctrl = self.target_hist[0].clone()

    def episode_records(self, ids: torch.Tensor) -> dict[str, torch.Tensor]:
        """What the evaluator needs of finished episodes (read before their reset)."""
        s = self.soccer
        return {"contacted": s.contacted[ids].clone(), "min_dist_post": s.min_dist_post[ids].clone(),
                "min_dist_all": s.min_dist_all[ids].clone(), "peak_speed": s.peak_speed_any[ids].clone(),
                "peak_speed_post": s.peak_speed[ids].clone(), "fell": self.terminated[ids].clone(),
                "crossed": s.crossed[ids].clone(), "cross_point": s.cross_point[ids].clone(),
                "target": self.target_pos[ids].clone(), "direction_cos": s.direction_cos[ids].clone(),
                "length": self.episode_length_buf[ids].clone()}

    def _log_episodes(self, ids: torch.Tensor) -> None:
        log = self.extras["log"]
        length_s = (self.episode_length_buf[ids].float() * self.step_dt).clamp(min=self.step_dt)
        for name, v in self.episode_sums.items():
            log[f"/Episode_Reward/{name}"] = (v[ids] / length_s).mean()
        log["/Metrics/contact_rate"] = self.soccer.contacted[ids].float().mean()
        log["/Metrics/success_rate"] = self.soccer.success[ids].float().mean()
        log["/Metrics/termination_rate"] = self.terminated[ids].float().mean()
        for k, v in self.motion.metrics().items():
            log[f"/Motion/{k}"] = v

    def _compute_obs(self, reset_ids: torch.Tensor | None = None) -> TensorDict:
        self.obs_buf.push(reset_ids if reset_ids is not None else torch.arange(self.num_envs, device=self.device))
        actor, critic = self.obs_buf.compute()
        return TensorDict({"actor": actor, "critic": critic}, batch_size=[self.num_envs], device=self.device)

    def close(self) -> None:
        self.backend.close()
