"""``SoccerEnv``: the RoboNaldo task as an rsl-rl ``VecEnv`` over a physics backend.

Actions are joint-position targets (default pose + BeyondMimic action scale * action), 50 Hz control over
200 Hz physics, 10 s episodes. What is observed, rewarded, terminated and randomized is the term tables of
conf/ (``robonaldo.task.managers``); ``step`` is a fixed pipeline over them (as mjlab): act -> physics -> read
state -> soccer state -> terminations -> rewards (against the reference frame the policy observed) ->
advance the reference -> interval events -> resets -> observations. All state is batched torch on
``device``, float32 on the step path.
"""

from __future__ import annotations

import torch
from tensordict import TensorDict

from robonaldo.task import rewards, terminations
from robonaldo.core.config import Config
from robonaldo.core.threads import resolve as thread_count
from robonaldo.task.events import max_delay_steps
from robonaldo.task.implemented import require_implemented
from robonaldo.task.managers import EventManager, ObservationManager, RewardManager, TerminationManager
from robonaldo.task.modes import FrameClock, KickModes, planner_active
from robonaldo.sim.physics import check_device, make_backend, may_be_set
from robonaldo.sim.scene import actuator_params, build_scene, default_joint_pos, joint_names
from robonaldo.task.soccer_state import SoccerState
from robonaldo.core.streams import WorldStreams
from robonaldo.task.context import (BallState, Contacts, Reference, RobotState, anchor_offset_xy,
                                    end_effector_dz, kick_gap)


def _finite_float32(xs: tuple[torch.Tensor, ...], device: torch.device,
                    ) -> tuple[torch.Tensor, list[torch.Tensor]]:
    """``xs`` [N, ...] as float32 on ``device``, and [N] bool: each world's float32 values all finite (one sum per
    world over every array: a NaN or inf anywhere, or a value too large for float32, makes it non-finite). NaN/inf
    are replaced by 0 (on the CPU only when something is non-finite: ``may_be_set``)."""
    out = [x.to(device, torch.float32) for x in xs]
    finite = torch.isfinite(torch.stack([x.reshape(x.shape[0], -1).sum(-1) for x in out]).sum(0))
    if may_be_set(~finite):
        out = [torch.nan_to_num(x, nan=0.0, posinf=0.0, neginf=0.0) for x in out]
    return finite, out


class SoccerEnv:
    """rsl-rl VecEnv (duck-typed: num_envs, num_actions, max_episode_length, episode_length_buf, device, cfg).

    ``evaluation``: the episodes are the regime's (``regime``: its samplers replace the training ones, and its
    ``episodes`` fields say whether the kick entry is jittered, a scored round resets, and finished episodes are
    returned in ``extras["episodes"]``), not training's (``events``)."""

    def __init__(self, cfg: Config, num_envs: int | None = None, device: str | None = None, motion=None,
                 evaluation: bool = False):
        from robonaldo.motion.library import MotionLibrary
        from robonaldo.motion.paths import load_motion

        require_implemented(cfg)
        self.cfg = cfg
        self.num_envs = n = num_envs or cfg.env.num_envs
        self.device = torch.device(device or cfg.device)
        check_device(str(self.device))
        if self.device.type == "cpu":
            torch.set_num_threads(thread_count(cfg.sim.torch_threads))
        self.random = WorldStreams(n, cfg.seed, self.device)   # every world's draws: its own stream
        torch.manual_seed(cfg.seed)
        self.scene = build_scene(cfg.robot, cfg.scene, cfg.sim)
        self.layout = self.scene.layout
        self.backend = make_backend(self.scene, cfg.sim, n, str(self.device))
        self.step_dt = cfg.sim.timestep * cfg.sim.decimation
        self.max_episode_length = int(round(cfg.env.episode_length_s / self.step_dt))
        self.num_actions = len(joint_names())

        motion = motion if motion is not None else load_motion(cfg.motion)
        if motion.ball_nominal is None or abs(motion.ball_radius - cfg.scene.ball_radius) > 1e-9:
            from robonaldo.motion.checks import set_ball_nominal

            set_ball_nominal(motion, cfg.scene.ball_radius)  # another ball than the motion's: re-derive
        lay = self.layout
        self.motion = MotionLibrary(motion, cfg.motion, lay.tracked_bodies, lay.anchor_body, device=self.device,
                                    dt=self.step_dt)
        self.anchor_idx, self.root_idx = lay.tracked_index(lay.anchor_body), lay.tracked_index(lay.root_body)
        self.feet_idx, self.ee_idx = lay.tracked_indices(lay.feet_bodies), lay.tracked_indices(lay.ee_bodies)
        self.kick_idx = lay.tracked_index(lay.kick_foot)

        f32 = dict(dtype=torch.float32, device=self.device)
        sc = cfg.scene
        self.goal_plane_x, self.target_area = sc.goal_plane_x, tuple(sc.target_area)
        self.gravity_dir = torch.tensor([0.0, 0.0, -1.0], **f32)
        act = actuator_params(cfg.robot)
        self.action_scale = torch.tensor(act.action_scale, **f32)
        self.kp, self.kd = torch.tensor(act.stiffness, **f32), torch.tensor(act.damping, **f32)
        self.effort = torch.tensor(act.effort, **f32)
        self.default_joint_pos = torch.tensor(default_joint_pos(cfg.robot), **f32)
        rng = torch.tensor(self.scene.model.jnt_range[1:1 + self.num_actions], **f32)
        mid, half = rng.mean(-1), (rng[:, 1] - rng[:, 0]) / 2 * cfg.robot.soft_joint_limit_factor
        self.soft_limits = torch.stack([mid - half, mid + half], dim=-1)
        bq, bv = self.scene.ball_qpos, self.scene.ball_qvel
        self._ball_q, self._ball_v = (bq.start, bq.start + 3), (bv.start, bv.start + 3)

        na = self.num_actions
        self.all_ids = torch.arange(n, device=self.device)
        self.actions = torch.zeros(n, na, **f32)
        self.prev_actions = torch.zeros_like(self.actions)
        self.prev_prev_actions = torch.zeros_like(self.actions)
        self.action_rate_sum = torch.zeros(n, **f32)   # the episode's sum of |a_t - a_{t-1}|^2 (eval records)
        self.encoder_bias = torch.zeros(n, na, **f32)
        self.delay = torch.zeros(n, dtype=torch.long, device=self.device)
        self.target_hist = torch.zeros(max_delay_steps(cfg.dr.reset) + 1, n, na, **f32)
        self.frame = torch.zeros(n, dtype=torch.long, device=self.device)
        self.compared_frame = self.frame
        self.episode_length_buf = torch.zeros(n, dtype=torch.long, device=self.device)
        self.target_pos = torch.zeros(n, 3, **f32)
        self.ball_start = torch.zeros(n, 3, **f32)   # each episode's ball at its reset (the evaluator's ball_x/y)
        self.soccer = SoccerState.zeros(n, self.device)
        self.terminated = torch.zeros(n, dtype=torch.bool, device=self.device)
        self.stalled = torch.zeros(n, dtype=torch.bool, device=self.device)
        self.contacts = Contacts.zeros(n, self.device)
        self.instabilities = torch.zeros((), dtype=torch.long, device=self.device)
        # what kind of episodes: training's (events.episodes) or the evaluation regime's (regime.episodes)
        self.episode_kind = cfg.regime.episodes if evaluation else cfg.events.episodes
        self.round_reset_delay = cfg.reward.goal_reset_delay_steps if self.episode_kind.goal_round_reset else 0

        self.rewards = RewardManager(cfg, self.step_dt, n, self.device)
        self.terminations = TerminationManager(cfg.termination, n, self.device)
        self.events = EventManager(self, cfg, evaluation)
        jitter = self.episode_kind.kick_entry_jitter
        self.modes = KickModes(self, jitter) if planner_active(cfg) else None   # Stage 3's interface
        self.clock = self.modes if self.modes is not None else FrameClock(self.motion.num_frames)  # reference clock
        self._read_state()
        self._reset(self.all_ids)
        self._plan()
        self.amp = cfg.observation.amp   # AMP's Phi (robonaldo.task.phi): the "amp" observation group, extras["amp_next"]
        if self.amp is not None:
            from robonaldo.task.phi import check_features

            check_features(self.amp.features)
            self.amp_key = lay.tracked_indices(self.amp.key_bodies)
        self.observations = ObservationManager(self, cfg.observation)
        self.actor_layout, self.critic_layout = self.observations.actor_layout, self.observations.critic_layout
        self._obs = self._compute_obs(self.all_ids)
        self.extras: dict = {}

    # -- state -------------------------------------------------------------------------------------------
    def _read_state(self, ids: torch.Tensor | None = None) -> None:
        """Read the backend: every world, or after a reset only the worlds ``ids`` (their rows are replaced, the
        rest is kept). A world with a NaN/inf state or sensor is read as zeros, terminated (nonfinite_state,
        instability) and reset this step: nothing non-finite reaches the other worlds, the rewards, the
        observations or PPO. The backend's raw arrays are sanitized before any decoding (every reading is a view
        of them, or computed from them)."""
        b = self.backend
        raw = (b.qpos, b.qvel, b.sensordata, self.layout.substep_columns(b.sensordata_substeps))
        if ids is not None:   # the decoded readings are views of the arrays: replacing rows updates them
            finite, rows = _finite_float32(tuple(x.index_select(0, ids.to(x.device)) for x in raw), self.device)
            self.state_finite[ids] = finite
            for buf, x in zip((self.qpos_full, self.qvel_full, self._sens, self._kick_sub), rows):
                buf[ids] = x
            self.contacts.read(*self.layout.contacts(self._sens, self._kick_sub))
            self.robot.derived.clear()
            return
        self.state_finite, (self.qpos_full, self.qvel_full, self._sens, self._kick_sub) = \
            _finite_float32(raw, self.device)
        r = self.layout.read(self._sens, self._kick_sub)
        na = self.num_actions
        self.robot = RobotState(r.body_pos_w, r.body_quat_w, r.body_lin_vel_w, r.body_ang_vel_w, self.anchor_idx,
                                joint_pos=self.qpos_full[:, 7:7 + na], joint_vel=self.qvel_full[:, 6:6 + na],
                                imu_ang_vel=r.imu_ang_vel, imu_lin_vel=r.imu_lin_vel, kick_idx=self.kick_idx)
        self.ball = BallState(r.ball_pos, r.ball_vel, self.cfg.scene.ball_radius, self.motion.ball_nominal)
        self.contacts.read(r.feet_floor_contact, r.undesired_contact, r.kick_contact_found, r.kick_contact_force)

    def _update_reference(self) -> None:
        """The reference at ``frame`` (for the next observation), re-anchored on the robot's anchor pose when first
        needed. In Stage 3 it is first placed on the robot (``KickModes.place``)."""
        self._ref_frame = frame = self.motion.lookup(self.frame)
        pos, quat, lin, ang = (frame[k] for k in ("body_pos_w", "body_quat_w", "body_lin_vel_w", "body_ang_vel_w"))
        (pos, quat), lin, ang = self.clock.place(pos, quat), self.clock.rotate(lin), self.clock.rotate(ang)
        self.ref = Reference(pos, quat, lin, ang, self.anchor_idx, joint_pos=frame["joint_pos"],
                             joint_vel=frame["joint_vel"])
        self._reanchor_reference()

    def _reanchor_reference(self) -> None:
        """After the physics step: the reference the policy observed (same frame, same placement) with its
        anchor-relative poses recomputed, when first needed, on the robot's new anchor pose."""
        lib, frame, robot = self.motion, self._ref_frame, self.robot
        self.ref.relative = lambda: lib.relative_body_poses_of(frame, robot.anchor_pos_w, robot.anchor_quat_w)
        self.ref._rel = None

    def _plan(self) -> None:
        """The reference for the next observation; in Stage 3 after the high-level controller's command and
        triggers (which may snap the clock)."""
        self.clock.plan(self)
        self._update_reference()

    @property
    def anchor_cue(self) -> tuple[torch.Tensor, torch.Tensor]:
        """What the policy's anchor cue shows (world pose): the reference anchor, or in Stage 3 the high-level
        command (paper Table "Policy observation vector", dagger)."""
        return self.clock.anchor_cue(self)

    @property
    def joint_torque(self) -> torch.Tensor:
        """PD torque of the position actuators, clipped to the effort limits."""
        tau = self.kp * (self.ctrl - self.robot.joint_pos) - self.kd * self.robot.joint_vel
        return torch.maximum(torch.minimum(tau, self.effort), -self.effort)

    # -- VecEnv ------------------------------------------------------------------------------------------
    def get_observations(self) -> TensorDict:
        return self._obs

    def step(self, actions: torch.Tensor):
        self.prev_prev_actions = self.prev_actions
        self.prev_actions = self.actions
        self.actions = actions.to(self.device, torch.float32).clone()
        self.action_rate_sum += rewards.action_rate(self)
        target = self.default_joint_pos + self.action_scale * self.actions - self.encoder_bias
        self.target_hist = torch.cat([target[None], self.target_hist[:-1]], dim=0)
        self.ctrl = self.target_hist[self.delay, self.all_ids]
        t_before = self.backend.time.clone()
        self.backend.step(self.ctrl)
        self.stalled = (self.backend.time - t_before).to(self.device) < 0.5 * self.step_dt
        self._read_state()
        amp_next = self.amp_features() if self.amp is not None else None   # Phi(s'), before any reset
        self.contacts.update(self.step_dt, self.cfg.reward.feet_min_contact_s)
        self.episode_length_buf += 1
        self._reanchor_reference()
        self.soccer.update(step=self.episode_length_buf, ball_pos=self.ball.pos, ball_vel=self.ball.vel,
                           target=self.target_pos, kick_contact_found=self.contacts.kick_found,
                           kick_force=self.contacts.kick_force, goal_plane_x=self.goal_plane_x,
                           shot_threshold=self.cfg.stage.shot_threshold, burst_steps=self.cfg.reward.goal_burst_steps,
                           direction_delay=self.cfg.eval.direction_delay_steps,
                           round_reset_delay=self.round_reset_delay, anchor_pos=self.robot.anchor_pos_w,
                           kick_gap=kick_gap(self),
                           anchor_drift=anchor_offset_xy(self))

        unstable = terminations.instability(self, self.cfg.env.max_qvel)
        self.terminated = self.terminations.compute(self) | unstable
        time_out = (self.episode_length_buf >= self.max_episode_length) & ~self.terminated
        reward = torch.where(unstable, 0.0, self.rewards.compute(self))
        self.instabilities += unstable.sum()
        self.motion.record_failures(self.frame, self.terminated & ~unstable)
        self.motion.update()

        # the policy observes the next frame; after the clip's last frame the reference holds it
        self.clock.record_failures(self.terminated & ~unstable)
        self.compared_frame = self.frame   # the frame this step's terminations and rewards compared against
        self.frame = self.clock.advance(self)
        self.events.interval(self)
        dones = self.terminated | time_out
        ended = {f"Terminations/{k}": fired.sum() for k, fired in self.terminations.fired.items()}
        self.extras = {"time_outs": time_out, "log": {"Metrics/instabilities_total": self.instabilities, **ended,
                                                      "Terminations/instability": unstable.sum()}}
        if amp_next is not None:
            self.extras["amp_next"] = amp_next
        done_ids = dones.nonzero().flatten()  # the step's one host sync: which worlds to reset
        if done_ids.numel():
            if self.episode_kind.episode_records:
                self.extras["episodes"] = self.episode_records(done_ids)
            self._log_episodes(done_ids)
            self._reset(done_ids)
        self._plan()
        self._obs = self._compute_obs(done_ids, amp_next)
        return self._obs, reward, dones, self.extras

    # -- resets ------------------------------------------------------------------------------------------
    def _reset(self, ids: torch.Tensor) -> None:
        with self.random.worlds(ids):   # the samplers and randomizations draw from these worlds' streams
            self._reset_worlds(ids)

    def _reset_worlds(self, ids: torch.Tensor) -> None:
        n, ev = ids.numel(), self.events.sampler
        frames = self.clock.start_frames(self, n)
        qpos, qvel = ev["robot_state"](self, frames)
        ball, ball_vel = ev["ball"](self, n, frames)
        full_q = torch.zeros(n, self.backend.nq, dtype=torch.float32, device=self.device)
        full_v = torch.zeros(n, self.backend.nv, dtype=torch.float32, device=self.device)
        full_q[:, :qpos.shape[1]], full_v[:, :qvel.shape[1]] = qpos, qvel
        full_q[:, self._ball_q[0]:self._ball_q[1]] = ball
        self.ball_start[ids] = ball
        full_q[:, self._ball_q[1]] = 1.0
        full_v[:, self._ball_v[0]:self._ball_v[1]] = ball_vel
        self.events.randomize(self, ids)  # per-episode model variations, before the state is set
        self.backend.reset(ids, full_q, full_v)
        self.frame[ids] = frames
        self.episode_length_buf[ids] = 0
        self.target_pos[ids] = ev["target"](self, n)
        self.soccer.reset(ids)
        for buf in (self.actions, self.prev_actions, self.prev_prev_actions):
            buf[ids] = 0.0
        self.action_rate_sum[ids] = 0.0
        self.target_hist[:, ids] = qpos[None, :, 7:]
        self.contacts.reset(ids)
        self.clock.reset(self, ids)
        self.rewards.reset(ids)
        self._read_state(ids)  # pure reads: the other worlds' contact timers are not advanced again
        self.contacts.clear(ids)
        self.ctrl = self.target_hist[0].clone()   # the reference follows in _plan, after every reset

    def reset_all(self, seed: int) -> TensorDict:
        """Reseed and reset every world (a new evaluation batch starts from the same state on any run)."""
        self.random.reseed(seed)
        self._reset(self.all_ids)
        self._plan()
        self._obs = self._compute_obs(self.all_ids)
        return self._obs

    def episode_records(self, ids: torch.Tensor) -> dict[str, torch.Tensor]:
        """What the evaluator needs of finished episodes (read before their reset)."""
        s = self.soccer
        return {"world": ids.clone(), "contacted": s.contacted[ids].clone(),
                "min_dist_post": s.min_dist_post[ids].clone(),
                "min_dist_all": s.min_dist_all[ids].clone(), "peak_speed": s.peak_speed_any[ids].clone(),
                "peak_speed_post": s.peak_speed[ids].clone(), "fell": self.terminated[ids].clone(),
                "crossed": s.crossed[ids].clone(), "cross_point": s.cross_point[ids].clone(),
                "target": self.target_pos[ids].clone(), "direction_cos": s.direction_cos[ids].clone(),
                "length": self.episode_length_buf[ids].clone(), "ended_by": self.terminations.first_fired(ids),
                "trigger_step": self.clock.trigger_steps(ids), "contact_step": s.contact_step[ids].clone(),
                "end_frame": self.compared_frame[ids].clone(), "ball_start": self.ball_start[ids].clone(),
                "min_kick_gap": s.min_kick_gap[ids].clone(), "drift_at_min_kick_gap": s.drift_at_min_kick_gap[ids].clone(),
                "action_rate": self.action_rate_sum[ids] / self.episode_length_buf[ids].clamp(min=1),
                **self._worst_end_effector(ids)}

    def _worst_end_effector(self, ids: torch.Tensor) -> dict[str, torch.Tensor]:
        """Of the worlds ``ids`` at their last step: the end effector farthest in height from the reference (its
        index in ``robot.ee_bodies``) and its signed z^relref - z (m; > 0: below the reference)."""
        dz = end_effector_dz(self).index_select(0, ids)
        worst = dz.abs().argmax(1)
        return {"worst_ee": worst, "worst_ee_dz": dz.gather(1, worst[:, None])[:, 0]}

    def _log_episodes(self, ids: torch.Tensor) -> None:
        log = self.extras["log"]
        length_s = (self.episode_length_buf[ids].float() * self.step_dt).clamp(min=self.step_dt)
        per_term = (self.rewards.sums.index_select(1, ids) / length_s).mean(1)
        log.update({f"Episode_Reward/{name}": v for name, v in zip(self.rewards.episode_sums, per_term.unbind())})
        if self.terminations.fired:
            fired = torch.stack(list(self.terminations.fired.values())).index_select(1, ids).float().mean(1)
            log.update({f"Episode_Termination/{name}": v for name, v in zip(self.terminations.fired, fired.unbind())})
        log["Metrics/contact_rate"] = self.soccer.contacted[ids].float().mean()
        log["Metrics/success_rate"] = self.soccer.success[ids].float().mean()
        log["Metrics/termination_rate"] = self.terminated[ids].float().mean()
        log.update(self.clock.episode_metrics(ids))
        for k, v in self.motion.metrics().items():
            log[f"Motion/{k}"] = v

    def _compute_obs(self, reset_ids: torch.Tensor, amp_next: torch.Tensor | None = None) -> TensorDict:
        self.observations.push(reset_ids)
        actor, critic = self.observations.compute()
        groups = {"actor": actor, "critic": critic}
        if self.amp is not None:
            groups["amp"] = self._amp_now(reset_ids, amp_next)
        return TensorDict(groups, batch_size=[self.num_envs], device=self.device)

    def _amp_now(self, reset_ids: torch.Tensor, amp_next: torch.Tensor | None) -> torch.Tensor:
        """Phi of the state the policy now observes: after a step, its Phi(s') ``amp_next`` with only the reset
        worlds' rows computed again (the others have not moved since)."""
        if amp_next is None or reset_ids.numel() == self.num_envs:
            return self.amp_features()
        phi = amp_next.clone()
        if reset_ids.numel():
            phi[reset_ids] = self.amp_features(reset_ids)
        return phi

    def amp_features(self, ids: torch.Tensor | None = None) -> torch.Tensor:
        """AMP's Phi of the robot's current state [N, D] (``observation.amp.features``); of the worlds ``ids`` only when
        given."""
        from robonaldo.task.phi import KinematicState, features

        r = self.robot
        xs = (r.joint_pos, r.joint_vel, r.body_pos_w, r.body_quat_w, r.body_lin_vel_w, r.body_ang_vel_w)
        state = KinematicState(*(xs if ids is None else (x.index_select(0, ids) for x in xs)))
        return features(state, self.amp.features, self.root_idx, self.amp_key)

    def amp_reference(self) -> torch.Tensor:
        """AMP's Phi of every reference frame in order [F, D]: the reference kick's transitions are consecutive
        frames at the control step."""
        from robonaldo.task.phi import KinematicState, features

        lib = self.motion
        f = torch.arange(lib.num_frames, device=self.device)
        state = KinematicState(lib.joint_pos(f), lib.joint_vel(f), lib.body_pos_w(f), lib.body_quat_w(f),
                               lib.body_lin_vel_w(f), lib.body_ang_vel_w(f))
        return features(state, self.amp.features, self.root_idx, self.amp_key)

    def active_terms(self) -> dict:
        """The run's active term tables with effective weights (written beside every training run)."""
        obs = self.observations
        return {"reward": [{"name": t.name, "group": t.group, "weight": t.weight, "params": t.params}
                           for t in self.rewards.terms],
                "observation": {"actor": {k: [s.start, s.stop] for k, s in obs.actor_layout.items()},
                                "critic": {k: [s.start, s.stop] for k, s in obs.critic_layout.items()}},
                "termination": sorted(self.terminations.terms),
                "events": {"samplers": {k: getattr(f, "__name__", k) for k, f in self.events.sampler.items()},
                           "reset": [getattr(f, "__name__", "?") for f in self.events.reset_terms],
                           "interval": [getattr(f, "__name__", "?") for f in self.events.interval_terms]}}

    def close(self) -> None:
        self.backend.close()
