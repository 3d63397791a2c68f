"""Reward terms of the paper's appendix Table "Reward terms", one named function each.

Each term is pure: it reads the environment (``env``: robot, reference, ball and soccer state) and returns a
float tensor [num_envs]; its constants are keyword parameters from the term table (conf/reward). No weights,
dt or stage logic inside a term: ``robonaldo.task.managers.RewardManager`` applies them in one place.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch

from robonaldo.task.observations import projected_gravity
from robonaldo.core.rotations import quat_apply, quat_error_angle
from robonaldo.task.context import kick_gap
from robonaldo.task.soccer_state import ball_direction_cos

if TYPE_CHECKING:
    from robonaldo.task.context import TaskContext

GRAVITY = 9.81


# -- motion tracking (BeyondMimic; sigma = sigma_0 / alpha) -------------------------------------------------

def motion_anchor_pos(env: "TaskContext", sigma: float) -> torch.Tensor:
    """exp(-|p_anchor^ref - p_anchor|^2 / sigma^2), world frame."""
    err = (env.ref.anchor_pos_w - env.robot.anchor_pos_w).square().sum(-1)
    return torch.exp(-err / sigma**2)


def motion_anchor_ori(env: "TaskContext", sigma: float) -> torch.Tensor:
    err = quat_error_angle(env.ref.anchor_quat_w, env.robot.anchor_quat_w).square()
    return torch.exp(-err / sigma**2)


def motion_body_pos(env: "TaskContext", sigma: float, bodies: list[str] | None = None) -> torch.Tensor:
    """Mean over the 14 bodies (or the tracked ``bodies``: PAiD's Stage-II non-ankle and foot terms) of
    |p_i^relref - p_i|^2, with the anchor-relative reference."""
    err = (env.ref.body_pos_rel_w - env.robot.body_pos_w).square().sum(-1)
    if bodies is not None:
        err = err[:, env.layout.tracked_indices(bodies)]
    return torch.exp(-err.mean(-1) / sigma**2)


def motion_body_ori(env: "TaskContext", sigma: float) -> torch.Tensor:
    err = quat_error_angle(env.ref.body_quat_rel_w, env.robot.body_quat_w).square().mean(-1)
    return torch.exp(-err / sigma**2)


def motion_body_lin_vel(env: "TaskContext", sigma: float) -> torch.Tensor:
    err = (env.ref.body_lin_vel_w - env.robot.body_lin_vel_w).square().sum(-1).mean(-1)
    return torch.exp(-err / sigma**2)


def motion_body_ang_vel(env: "TaskContext", sigma: float) -> torch.Tensor:
    err = (env.ref.body_ang_vel_w - env.robot.body_ang_vel_w).square().sum(-1).mean(-1)
    return torch.exp(-err / sigma**2)


def motion_feet_lin_vel(env: "TaskContext", sigma: float) -> torch.Tensor:
    f = env.feet_idx
    err = (env.ref.body_lin_vel_w[:, f] - env.robot.body_lin_vel_w[:, f]).square().sum(-1).mean(-1)
    return torch.exp(-err / sigma**2)


def proximity_relaxation(d: torch.Tensor, mu: torch.Tensor, d_near: float, d_far: float) -> torch.Tensor:
    """Eq. prox_relax: g_i(d) = mu_i + (1 - mu_i) clamp((d - d_near) / (d_far - d_near), 0, 1) (broadcasts)."""
    return mu + (1.0 - mu) * ((d - d_near) / (d_far - d_near)).clamp(0.0, 1.0)


def kick_ankle_ball_distance(env: "TaskContext") -> torch.Tensor:
    """d_ball of Eq. prox_relax: the kick ankle's distance to the ball centre [N]."""
    return (env.robot.kick_foot_pos - env.ball.pos).norm(dim=-1)


# -- task (x w_task) ------------------------------------------------------------------------------------------

def error_ball_to_target(env: "TaskContext", sigma: float) -> torch.Tensor:
    """exp(-d_hat^2 / sigma^2) with d_hat the post-contact minimum ball-target distance; 1 within the
    stage's shot threshold (sparse + dense goal signal, Sec. "Soccer shooting task reward")."""
    s = env.soccer
    d = torch.where(s.contacted, s.min_dist_post, torch.zeros_like(s.min_dist_post))
    r = torch.where(s.success, torch.ones_like(d), torch.exp(-d.square() / sigma**2))
    return torch.where(s.contacted, r, torch.zeros_like(r))


def predicted_error_ball_to_target(env: "TaskContext", sigma: float) -> torch.Tensor:
    """Densified Shooting Reward (Eq. densified): ballistic extrapolation of the post-contact ball to the
    goal plane. The paper's goal line is its y axis; ours is x. After the ball crosses, the actual
    crossing point is used."""
    p, v, tgt = env.ball.pos, env.ball.vel, env.target_pos
    eps = 1e-6
    t_star = (tgt[:, 0] - p[:, 0]) / (v[:, 0] + eps)
    p_hat = p + v * t_star[:, None]
    p_hat[:, 2] = (p_hat[:, 2] - 0.5 * GRAVITY * t_star.square()).clamp(min=env.ball.radius)
    pred = torch.exp(-(p_hat - tgt).square().sum(-1) / sigma**2) * (t_star > 0)
    actual = torch.exp(-(env.soccer.cross_point - tgt).square().sum(-1) / sigma**2)
    r = torch.where(env.soccer.crossed, actual, pred)
    return torch.where(env.soccer.contacted, r, torch.zeros_like(r))


def goal_reward_burst(env: "TaskContext") -> torch.Tensor:
    """1 for ``goal_burst_steps`` steps after a success."""
    return (env.soccer.burst_left > 0).float()


def robot_ball_contact(env: "TaskContext", sigma_f: float, sigma_g: float, v_min: float, f_thresh: float) -> torch.Tensor:
    """Instant Interaction Reward (Eq. interact) with the factors of Eq. factors."""
    r_contact = torch.exp(-kick_gap(env) / sigma_f)
    r_contact = torch.where(env.soccer.contacted, torch.ones_like(r_contact), r_contact)
    d_hat = env.soccer.min_dist_all
    r_goal = torch.exp(-(d_hat - sigma_g / 2).clamp(min=0.0).square() / (2 * sigma_g) ** 2)
    r_vel = 1.0 - torch.exp(-(env.ball.vel.norm(dim=-1) - v_min).clamp(min=0.0).square() / 10.0)
    r_force = (env.soccer.kick_force / f_thresh).clamp(max=1.0)
    return (r_contact + r_goal) * (r_vel + r_force) / 4.0


def contact_orientation(env: "TaskContext", sigma_f: float) -> torch.Tensor:
    """Cosine of the kick-ankle velocity with the ball->target direction, weighted by foot-ball proximity,
    before contact (the paper gives the quantity, not the form)."""
    u = env.target_pos - env.ball.pos
    u = u / u.norm(dim=-1, keepdim=True).clamp(min=1e-6)
    v = env.robot.kick_foot_vel
    cos = (v * u).sum(-1) / v.norm(dim=-1).clamp(min=1e-6)
    r = cos.clamp(min=0.0) * torch.exp(-kick_gap(env) / sigma_f)
    return torch.where(env.soccer.contacted, torch.zeros_like(r), r)


def ankle_ball_distance(env: "TaskContext", sigma: float) -> torch.Tensor:
    """1 / (1 + (d / sigma)^2) with d the kick-ankle to ball-surface distance, before contact (official form)."""
    r = 1.0 / (1.0 + (kick_gap(env) / sigma).square())
    return torch.where(env.soccer.contacted, torch.zeros_like(r), r)


def torso_ball_distance(env: "TaskContext", sigma: float, offset: float) -> torch.Tensor:
    """1 / (1 + (max(d_xy - offset, 0) / sigma)^2), torso-ball horizontal distance, before contact (official form)."""
    d = (env.robot.anchor_pos_w[:, :2] - env.ball.pos[:, :2]).norm(dim=-1)
    r = 1.0 / (1.0 + ((d - offset).clamp(min=0.0) / sigma).square())
    return torch.where(env.soccer.contacted, torch.zeros_like(r), r)


def ball_velocity(env: "TaskContext") -> torch.Tensor:
    """Saturating s / (1 + s) on the post-contact ball speed s (m/s), gated per world."""
    s = env.ball.vel.norm(dim=-1)
    return torch.where(env.soccer.contacted, s / (1.0 + s), torch.zeros_like(s))


def alive(env: "TaskContext") -> torch.Tensor:
    return (~env.terminated).float()


# -- regularization (x w_reg) ---------------------------------------------------------------------------------

def action_rate(env: "TaskContext", joints: list[str] | None = None, max_value: float | None = None) -> torch.Tensor:
    """|a_t - a_{t-1}|^2 over all joints (or the named ``joints``: PAiD's waist term), clamped at ``max_value``
    (PAiD's, 100)."""
    d = (env.actions - env.prev_actions).square()
    if joints is not None:
        names = env.scene.joint_names
        d = d[:, [names.index(j) for j in joints]]
    r = d.sum(-1)
    return r if max_value is None else r.clamp(max=max_value)


def action_smoothness(env: "TaskContext") -> torch.Tensor:
    return (env.actions - 2 * env.prev_actions + env.prev_prev_actions).square().sum(-1)


def feet_slip(env: "TaskContext") -> torch.Tensor:
    v = env.robot.body_lin_vel_w[:, env.feet_idx, :2].square().sum(-1)
    return (v * env.contacts.feet).sum(-1)


def no_fly(env: "TaskContext") -> torch.Tensor:
    return (~env.contacts.feet.any(-1)).float()


def joint_velocity(env: "TaskContext") -> torch.Tensor:
    return env.robot.joint_vel.square().sum(-1)


def joint_torque(env: "TaskContext") -> torch.Tensor:
    return env.joint_torque.square().sum(-1)


def joint_limit(env: "TaskContext") -> torch.Tensor:
    """Sum over joints of the distance (rad) beyond the soft limits (BeyondMimic's and the official form)."""
    q = env.robot.joint_pos
    below = (env.soft_limits[:, 0] - q).clamp(min=0.0)
    above = (q - env.soft_limits[:, 1]).clamp(min=0.0)
    return (below + above).sum(-1)


def undesired_contacts(env: "TaskContext") -> torch.Tensor:
    return env.contacts.undesired.float()


def feet_contact_time(env: "TaskContext") -> torch.Tensor:
    """Feet that lift off after a contact shorter than ``feet_min_contact_s`` (official form)."""
    return env.contacts.short_liftoff.float().sum(-1)


# -- Stage-3 locomotion (x w_loco, locomotion mode only) --------------------------------------------------------

def _command_xy(env: "TaskContext") -> torch.Tensor:
    """The observed command's horizontal displacement from the anchor [N, 2] (these terms are active only with
    the planner interface: ``effective_reward_terms`` drops the loco group without it)."""
    return env.modes.command.pos_w[:, :2] - env.robot.anchor_pos_w[:, :2]


def velocity_tracking(env: "TaskContext", sigma: float, gain: float, max_dist: float) -> torch.Tensor:
    """exp(-|v_root,xy - v*|^2 / sigma^2), v* = gain min(|dp|, max_dist) dp / |dp| with dp the command's
    displacement (goal-directed velocity), in locomotion mode."""
    dp = _command_xy(env)
    dist = dp.norm(dim=-1, keepdim=True)
    v_star = gain * dist.clamp(max=max_dist) * dp / dist.clamp(min=1e-6)
    err = (env.robot.body_lin_vel_w[:, env.root_idx, :2] - v_star).square().sum(-1)
    return torch.where(env.modes.locomoting, torch.exp(-err / sigma**2), torch.zeros_like(err))


def feet_air_time(env: "TaskContext", threshold: float, min_command: float) -> torch.Tensor:
    """Sum over feet of (t_air - threshold) at each foot's first contact (gait quality), in locomotion mode while
    the command asks to move more than ``min_command`` m."""
    r = ((env.contacts.last_air_time - threshold) * env.contacts.first).sum(-1)
    moving = _command_xy(env).norm(dim=-1) > min_command
    return torch.where(env.modes.locomoting & moving, r, torch.zeros_like(r))


# -- PAiD's Stage-II terms (Kong et al. 2026, baselines.md section 2.2; re-implemented from the formulas) ------------

def flat_orientation_l2(env: "TaskContext") -> torch.Tensor:
    """PAiD's pelvis tilt: the squared xy of gravity in the root (pelvis) frame."""
    return projected_gravity(env)[:, :2].square().sum(-1)


def feet_separation(env: "TaskContext", min_distance: float, sigma: float) -> torch.Tensor:
    """PAiD's foot separation: 1 when the feet are >= ``min_distance`` apart (xy), else
    exp(-(d / min_distance - 1)^2 / sigma^2)."""
    p = env.robot.body_pos_w[:, env.feet_idx, :2]
    d = (p[:, 0] - p[:, 1]).norm(dim=-1)
    return torch.where(d >= min_distance, torch.ones_like(d), torch.exp(-(d / min_distance - 1.0).square() / sigma**2))


def target_point_proximity(env: "TaskContext", sigma: float) -> torch.Tensor:
    """PAiD's approach term exp(-|p_anchor,xy - p_ball,xy|^2 / sigma^2), frozen at its value of the first contact."""
    s = env.soccer
    anchor = torch.where(s.contacted[:, None], s.anchor_at_contact, env.robot.anchor_pos_w)
    ball = torch.where(s.contacted[:, None], s.ball_at_contact, env.ball.pos)
    return torch.exp(-(anchor[:, :2] - ball[:, :2]).square().sum(-1) / sigma**2)


def _first_contact_now(env: "TaskContext") -> torch.Tensor:
    return env.soccer.contacted & (env.soccer.contact_step == env.episode_length_buf)


def _after_contact(env: "TaskContext", steps: int) -> torch.Tensor:
    """The ``steps`` control steps from the first valid contact on."""
    since = env.episode_length_buf - env.soccer.contact_step
    return env.soccer.contacted & (since >= 0) & (since < steps)


def target_point_contact(env: "TaskContext") -> torch.Tensor:
    """PAiD's one-shot contact bonus: 1 on the step of the first valid (kick-foot) contact."""
    return _first_contact_now(env).float()


def sideways_kick(env: "TaskContext", axis: list[float]) -> torch.Tensor:
    """PAiD's kick-direction bonus at the first valid contact: the cosine of the kick foot's velocity with the
    foot frame's ``axis`` (+y for a right kick)."""
    q = env.robot.body_quat_w[:, env.robot.kick_idx]
    a = quat_apply(q, torch.as_tensor(axis, dtype=q.dtype, device=q.device).expand(q.shape[0], 3))
    v = env.robot.kick_foot_vel
    cos = (v * a).sum(-1) / (v.norm(dim=-1) * a.norm(dim=-1)).clamp(min=1e-6)
    return torch.where(_first_contact_now(env), cos, torch.zeros_like(cos))


def ball_velocity_direction_alignment(env: "TaskContext", sigma: float, steps: int) -> torch.Tensor:
    """PAiD's direction term exp(-theta^2 / sigma^2) for ``steps`` control steps after the first valid contact,
    theta the angle between the ball's xy velocity and the direction from the ball at contact to the target."""
    cos = ball_direction_cos(env.target_pos, env.soccer.ball_at_contact, env.ball.vel)
    theta = torch.acos(cos.clamp(-1.0, 1.0))
    r = torch.exp(-theta.square() / sigma**2)
    return torch.where(_after_contact(env, steps), r, torch.zeros_like(r))


def ball_speed_reward(env: "TaskContext", sigma: float, steps: int) -> torch.Tensor:
    """PAiD's speed term 1 - exp(-v_xy^2 / sigma^2) for ``steps`` control steps after the first valid contact."""
    r = 1.0 - torch.exp(-env.ball.vel[:, :2].square().sum(-1) / sigma**2)
    return torch.where(_after_contact(env, steps), r, torch.zeros_like(r))


# -- HDMI's interaction term (Weng et al. 2025, baselines.md section 3; the formula, not its code) --------------------

def eef_contact_exp(env: "TaskContext", sigma_p: float, sigma_f: float, f_thresh: float, gain: float, tol: float,
                    window: int, offset: list[float]) -> torch.Tensor:
    """HDMI's position-force product for the kick foot: in the reference contact window c(t) (the reference frame
    within +-``window`` of the motion's strike frame) gain exp(-e / sigma_p) exp(g / sigma_f), with
    e = max(|p_eef - p_tgt| - tol, 0), p_eef the kick ankle plus ``offset`` in its frame, p_tgt the ball centre
    moved back by the ball radius along the shot direction (world frame), g = min(F - f_thresh, 0), F the kick
    foot-ball contact force; 1 outside the window (r = c gain r_i + 1 - c)."""
    q = env.robot.body_quat_w[:, env.robot.kick_idx]
    p_eef = env.robot.kick_foot_pos + quat_apply(q, torch.as_tensor(offset, dtype=q.dtype, device=q.device).expand(q.shape[0], 3))
    u = env.target_pos - env.ball.pos
    u = u / u.norm(dim=-1, keepdim=True).clamp(min=1e-6)
    p_tgt = env.ball.pos - env.ball.radius * u
    e = ((p_eef - p_tgt).norm(dim=-1) - tol).clamp(min=0.0)
    g = (env.soccer.kick_force - f_thresh).clamp(max=0.0)
    r = torch.exp(-e / sigma_p) * torch.exp(g / sigma_f)
    strike = env.motion.strike_frame
    c = ((env.frame - strike).abs() <= window) & (strike >= 0)
    return torch.where(c, gain * r, torch.ones_like(r))
