"""Reward terms of the paper's appendix Table "Reward terms", one named function each.

Each term reads the environment (``env``) and returns a float tensor [num_envs]; no weights, dt or
stage logic inside a term. ``effective_weights`` applies w_motion / w_task / w_reg, the Stage-3 scales
and dt in one place.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Callable

import torch

from robonaldo.rotations import quat_error_angle

if TYPE_CHECKING:
    from robonaldo.env import SoccerEnv

GRAVITY = 9.81


# -- motion tracking (BeyondMimic; sigma = sigma_0 / alpha) -------------------------------------------------

def motion_anchor_pos(env: "SoccerEnv", sigma: float) -> torch.Tensor:
    """exp(-|p_anchor^ref - p_anchor|^2 / sigma^2), world frame."""
    err = (env.ref.anchor_pos_w - env.robot.anchor_pos_w).square().sum(-1)
    return torch.exp(-err / sigma**2)


def motion_anchor_ori(env: "SoccerEnv", sigma: float) -> torch.Tensor:
    err = quat_error_angle(env.ref.anchor_quat_w, env.robot.anchor_quat_w).square()
    return torch.exp(-err / sigma**2)


def motion_body_pos(env: "SoccerEnv", sigma: float) -> torch.Tensor:
    """Mean over the 14 bodies of |p_i^relref - p_i|^2, with the anchor-relative reference."""
    err = (env.ref.body_pos_rel_w - env.robot.body_pos_w).square().sum(-1).mean(-1)
    return torch.exp(-err / sigma**2)


def motion_body_ori(env: "SoccerEnv", sigma: float) -> torch.Tensor:
    err = quat_error_angle(env.ref.body_quat_rel_w, env.robot.body_quat_w).square().mean(-1)
    return torch.exp(-err / sigma**2)


def motion_body_lin_vel(env: "SoccerEnv", sigma: float) -> torch.Tensor:
    err = (env.ref.body_lin_vel_w - env.robot.body_lin_vel_w).square().sum(-1).mean(-1)
    return torch.exp(-err / sigma**2)


def motion_body_ang_vel(env: "SoccerEnv", sigma: float) -> torch.Tensor:
    err = (env.ref.body_ang_vel_w - env.robot.body_ang_vel_w).square().sum(-1).mean(-1)
    return torch.exp(-err / sigma**2)


def motion_feet_lin_vel(env: "SoccerEnv", sigma: float) -> torch.Tensor:
    f = env.feet_idx
    err = (env.ref.body_lin_vel_w[:, f] - env.robot.body_lin_vel_w[:, f]).square().sum(-1).mean(-1)
    return torch.exp(-err / sigma**2)


# -- task (x w_task) ------------------------------------------------------------------------------------------

def error_ball_to_target(env: "SoccerEnv", sigma: float) -> torch.Tensor:
    """exp(-d_hat^2 / sigma^2) with d_hat the post-contact minimum ball-target distance; 1 within the
    stage's shot threshold (sparse + dense goal signal, Sec. "Soccer shooting task reward")."""
    s = env.soccer
    d = torch.where(s.contacted, s.min_dist_post, torch.zeros_like(s.min_dist_post))
    r = torch.where(s.success, torch.ones_like(d), torch.exp(-d.square() / sigma**2))
    return torch.where(s.contacted, r, torch.zeros_like(r))


def predicted_error_ball_to_target(env: "SoccerEnv", sigma: float) -> torch.Tensor:
    """Densified Shooting Reward (Eq. densified): ballistic extrapolation of the post-contact ball to the
    goal plane. The paper's goal line is its y axis; ours is x. After the ball crosses, the actual
    crossing point is used."""
    p, v, tgt = env.ball_pos, env.ball_vel, env.target_pos
    eps = 1e-6
    t_star = (tgt[:, 0] - p[:, 0]) / (v[:, 0] + eps)
    p_hat = p + v * t_star[:, None]
    p_hat[:, 2] = (p_hat[:, 2] - 0.5 * GRAVITY * t_star.square()).clamp(min=env.cfg.scene.ball_radius)
    pred = torch.exp(-(p_hat - tgt).square().sum(-1) / sigma**2) * (t_star > 0)
    actual = torch.exp(-(env.soccer.cross_point - tgt).square().sum(-1) / sigma**2)
    r = torch.where(env.soccer.crossed, actual, pred)
    return torch.where(env.soccer.contacted, r, torch.zeros_like(r))


def goal_reward_burst(env: "SoccerEnv") -> torch.Tensor:
    """1 for ``goal_burst_steps`` steps after a success."""
    return (env.soccer.burst_left > 0).float()


def robot_ball_contact(env: "SoccerEnv") -> torch.Tensor:
    """Instant Interaction Reward (Eq. interact) with the factors of Eq. factors."""
    c = env.cfg.reward.interaction
    r_b = env.cfg.scene.ball_radius
    d_foot = (env.kick_foot_pos - env.ball_pos).norm(dim=-1)
    r_contact = torch.exp(-(d_foot - r_b).clamp(min=0.0) / c.sigma_f)
    r_contact = torch.where(env.soccer.contacted, torch.ones_like(r_contact), r_contact)
    d_hat = env.soccer.min_dist_all
    r_goal = torch.exp(-(d_hat - c.sigma_g / 2).clamp(min=0.0).square() / (2 * c.sigma_g) ** 2)
    r_vel = 1.0 - torch.exp(-(env.ball_vel.norm(dim=-1) - c.v_min).clamp(min=0.0).square() / 10.0)
    r_force = (env.soccer.kick_force / c.f_thresh).clamp(max=1.0)
    return (r_contact + r_goal) * (r_vel + r_force) / 4.0


def contact_orientation(env: "SoccerEnv") -> torch.Tensor:
    """Cosine of the kick-ankle velocity with the ball->target direction, weighted by foot-ball proximity,
    before contact (the paper gives the quantity, not the form)."""
    u = env.target_pos - env.ball_pos
    u = u / u.norm(dim=-1, keepdim=True).clamp(min=1e-6)
    v = env.kick_foot_vel
    cos = (v * u).sum(-1) / v.norm(dim=-1).clamp(min=1e-6)
    d = ((env.kick_foot_pos - env.ball_pos).norm(dim=-1) - env.cfg.scene.ball_radius).clamp(min=0.0)
    r = cos.clamp(min=0.0) * torch.exp(-d / env.cfg.reward.interaction.sigma_f)
    return torch.where(env.soccer.contacted, torch.zeros_like(r), r)


def ankle_ball_distance(env: "SoccerEnv") -> torch.Tensor:
    """1 / (1 + (d / sigma)^2) with d the kick-ankle to ball-surface distance, before contact (official form)."""
    c = env.cfg.reward.interaction
    d = ((env.kick_foot_pos - env.ball_pos).norm(dim=-1) - env.cfg.scene.ball_radius).clamp(min=0.0)
    r = 1.0 / (1.0 + (d / c.distance_sigma).square())
    return torch.where(env.soccer.contacted, torch.zeros_like(r), r)


def torso_ball_distance(env: "SoccerEnv") -> torch.Tensor:
    """1 / (1 + (max(d_xy - offset, 0) / sigma)^2), torso-ball horizontal distance, before contact (official form)."""
    c = env.cfg.reward.interaction
    d = (env.robot.anchor_pos_w[:, :2] - env.ball_pos[:, :2]).norm(dim=-1)
    r = 1.0 / (1.0 + ((d - c.torso_ball_offset).clamp(min=0.0) / c.distance_sigma).square())
    return torch.where(env.soccer.contacted, torch.zeros_like(r), r)


def ball_velocity(env: "SoccerEnv") -> torch.Tensor:
    """Saturating s / (1 + s) on the post-contact ball speed s (m/s), gated per world."""
    s = env.ball_vel.norm(dim=-1)
    return torch.where(env.soccer.contacted, s / (1.0 + s), torch.zeros_like(s))


def alive(env: "SoccerEnv") -> torch.Tensor:
    return (~env.terminated).float()


# -- regularization (x w_reg) ---------------------------------------------------------------------------------

def action_rate(env: "SoccerEnv") -> torch.Tensor:
    return (env.actions - env.prev_actions).square().sum(-1)


def action_smoothness(env: "SoccerEnv") -> torch.Tensor:
    return (env.actions - 2 * env.prev_actions + env.prev_prev_actions).square().sum(-1)


def feet_slip(env: "SoccerEnv") -> torch.Tensor:
    v = env.robot.body_lin_vel_w[:, env.feet_idx, :2].square().sum(-1)
    return (v * env.feet_contact).sum(-1)


def no_fly(env: "SoccerEnv") -> torch.Tensor:
    return (~env.feet_contact.any(-1)).float()


def joint_velocity(env: "SoccerEnv") -> torch.Tensor:
    return env.joint_vel.square().sum(-1)


def joint_torque(env: "SoccerEnv") -> torch.Tensor:
    return env.joint_torque.square().sum(-1)


def joint_limit(env: "SoccerEnv") -> torch.Tensor:
    q = env.joint_pos
    return ((q < env.soft_limits[:, 0]) | (q > env.soft_limits[:, 1])).float().sum(-1)


def undesired_contacts(env: "SoccerEnv") -> torch.Tensor:
    return env.undesired_contact.float()


def feet_contact_time(env: "SoccerEnv") -> torch.Tensor:
    """Feet that lift off after a contact shorter than ``feet_min_contact_s`` (official form)."""
    return env.short_contact_liftoff.float().sum(-1)


@dataclass(frozen=True)
class Term:
    name: str
    group: str
    fn: Callable
    weight: float
    sigma: float | None


TERMS: dict[str, Callable] = {f.__name__: f for f in (
    motion_anchor_pos, motion_anchor_ori, motion_body_pos, motion_body_ori, motion_body_lin_vel,
    motion_body_ang_vel, motion_feet_lin_vel, error_ball_to_target, predicted_error_ball_to_target,
    goal_reward_burst, robot_ball_contact, contact_orientation, ankle_ball_distance, torso_ball_distance,
    ball_velocity, alive, action_rate, action_smoothness, feet_slip, no_fly, joint_velocity, joint_torque,
    joint_limit, undesired_contacts, feet_contact_time)}


def effective_weights(cfg, dt: float) -> list[Term]:
    """Apply the stage weights (Table "Three-stage curriculum"), the Stage-3 scales and dt once.

    Tracking sigmas are divided by ``stage.sigma_alpha``; task sigmas too (Table "Reward terms":
    sigma = 0.5/alpha, 1/alpha). ``always_active`` terms ignore w_reg.
    """
    stage, rcfg = cfg.stage, cfg.reward
    scale = dt if rcfg.scale_by_dt else 1.0
    group_w = {"motion": stage.w_motion, "task": stage.w_task, "reg": stage.w_reg}
    terms = []
    for group in ("motion", "task", "reg"):
        for name, t in getattr(rcfg, group).items():
            if name not in TERMS:
                raise KeyError(f"reward.{group}.{name} names no reward term; valid terms: {sorted(TERMS)}")
            w = t.weight * (1.0 if (group == "reg" and t.always_active) else group_w[group])
            if stage.id == 3:
                w *= t.stage3_scale
            sigma = t.sigma / stage.sigma_alpha if t.sigma is not None else None
            if w != 0.0:
                terms.append(Term(name, group, TERMS[name], w * scale, sigma))
    return terms


def weights_table(terms: list[Term], scale_by_dt: bool, dt: float) -> str:
    lines = [f"{'term':<32}{'group':<8}{'weight' + (' (x dt=%.3g)' % dt if scale_by_dt else ''):>22}{'sigma':>10}"]
    for t in terms:
        lines.append(f"{t.name:<32}{t.group:<8}{t.weight:>22.6g}{'' if t.sigma is None else f'{t.sigma:.4g}':>10}")
    return "\n".join(lines)
