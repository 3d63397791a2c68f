"""The high-level controller of Stage 3 (paper Sec. "Stage 3: Task Generalization", appendix "Heuristic planner").

A high-level controller drives the low-level policy through one small interface, the paper's "High-level
control interface": a locomotion command (desired anchor position and heading, world frame; the policy observes
it in its anchor frame as 3 + 6 = 9 dims in place of the reference-anchor cue) and a kick trigger. The heuristic
planner trains the policy; any other ``HighLevelController`` (a scripted one is here) drives the same policy at
evaluation without retraining.

The geometry is pure functions of batched tensors, one per formula of the appendix; ``_perp`` (the paper's
subscript perpendicular) is the horizontal xy part.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Protocol

import torch
from torch import Tensor

from robonaldo.core.rotations import quat_apply, quat_apply_inverse, quat_from_yaw, quat_mul, yaw_quat

if TYPE_CHECKING:
    from robonaldo.core.config import ControllerCfg, PlannerCfg
    from robonaldo.task.context import TaskContext


# -- the appendix's formulas ----------------------------------------------------------------------------------------

def predicted_ball_position(ball_pos_xy: Tensor, ball_vel_xy: Tensor, horizon_s: float) -> Tensor:
    """p~_b = p_b,perp + v_b,perp T_h  [N, 2]."""
    return ball_pos_xy + ball_vel_xy * horizon_s


def ball_direction(predicted_xy: Tensor, anchor_xy: Tensor, eps: float = 1e-6) -> tuple[Tensor, Tensor]:
    """d_b, the unit horizontal direction from the anchor to the predicted ball, and the distance [N]."""
    delta = predicted_xy - anchor_xy
    dist = delta.norm(dim=-1)
    return delta / dist.clamp(min=eps)[:, None], dist


def desired_anchor(anchor_xy: Tensor, predicted_xy: Tensor, max_step: float = 2.0) -> Tensor:
    """p_des = p_anc,perp + 1/2 min(|p~_b - p_anc,perp|, 2) d_b  [N, 2]."""
    d_b, dist = ball_direction(predicted_xy, anchor_xy)
    return anchor_xy + 0.5 * dist.clamp(max=max_step)[:, None] * d_b


def desired_heading(d_b: Tensor, eps: float = 1e-9) -> Tensor:
    """q_des = norm([1 + e_x . d_b, e_x x d_b]) (wxyz) for a horizontal unit d_b [N, 2]: the yaw turning e_x onto
    d_b. For d_b = -e_x the formula's quaternion is zero; the half turn (0, 0, 0, 1) is its limit."""
    w = 1.0 + d_b[:, 0]
    z = d_b[:, 1]                                    # e_x x (dx, dy, 0) = (0, 0, dy)
    q = torch.stack([w, torch.zeros_like(w), torch.zeros_like(w), z], dim=-1)
    n = q.norm(dim=-1, keepdim=True)
    half_turn = torch.tensor([0.0, 0.0, 0.0, 1.0], dtype=q.dtype, device=q.device).expand_as(q)
    return torch.where(n > eps, q / n.clamp(min=eps), half_turn)


def closest_approach(ball_b: Tensor, ball_vel_b: Tensor, p_offset: Tensor, horizon_s: float,
                     eps: float = 1e-9) -> tuple[Tensor, Tensor]:
    """d_min = |dp + t* v| with dp = p_b,perp^body - p_offset and t* = clamp(-dp.v / |v|^2, 0, T_h); body-frame
    xy [N, 2]. Returns (d_min, t*) [N]; a ball at rest has t* = 0."""
    dp = ball_b - p_offset
    v2 = ball_vel_b.square().sum(-1)
    t = torch.where(v2 > eps, -(dp * ball_vel_b).sum(-1) / v2.clamp(min=eps), torch.zeros_like(v2))
    t = t.clamp(0.0, horizon_s)
    return (dp + t[:, None] * ball_vel_b).norm(dim=-1), t


def kick_trigger(d_min: Tensor, ball_z: Tensor, kick_started: Tensor, r_thr: float, h_max: float) -> Tensor:
    """(d_min < r_thr) and (z_b < h_max) and (phi < phi_kick): reachable, kickable, not yet kicking."""
    return (d_min < r_thr) & (ball_z < h_max) & ~kick_started


# -- the interface --------------------------------------------------------------------------------------------------

@dataclass
class Command:
    """A high-level command for every world: the desired anchor position and orientation (world frame) and the
    kick trigger."""

    pos_w: Tensor      # [N, 3]
    quat_w: Tensor     # [N, 4] wxyz
    trigger: Tensor    # [N] bool


class HighLevelController(Protocol):
    name: str

    def reset(self, env: "TaskContext", ids: Tensor) -> None: ...

    def command(self, env: "TaskContext") -> Command: ...


def _anchor_z(env: "TaskContext") -> Tensor:
    """The command's height: the reference anchor's (the paper's command is horizontal)."""
    return env.motion.anchor_pos_w(env.frame)[:, 2]


class HeuristicPlanner:
    """The paper's rule-based planner (appendix "Heuristic planner"), all numbers from ``stage.planner``."""

    name = "heuristic"

    def __init__(self, cfg: "PlannerCfg", device: torch.device):
        self.cfg = cfg
        self.p_offset = torch.tensor(cfg.p_offset, dtype=torch.float32, device=device)

    def reset(self, env: "TaskContext", ids: Tensor) -> None:
        pass

    def command(self, env: "TaskContext") -> Command:
        c = self.cfg
        anchor_pos, anchor_quat = env.robot.anchor_pos_w, env.robot.anchor_quat_w
        predicted = predicted_ball_position(env.ball.pos[:, :2], env.ball.vel[:, :2], c.horizon_s)
        d_b, _ = ball_direction(predicted, anchor_pos[:, :2])
        p_des = desired_anchor(anchor_pos[:, :2], predicted, c.max_step)
        heading = yaw_quat(anchor_quat)
        zeros = torch.zeros_like(env.ball.pos[:, :1])
        ball_b = quat_apply_inverse(heading, torch.cat([env.ball.pos[:, :2] - anchor_pos[:, :2], zeros], -1))[:, :2]
        vel_b = quat_apply_inverse(heading, torch.cat([env.ball.vel[:, :2], zeros], -1))[:, :2]
        d_min, _ = closest_approach(ball_b, vel_b, self.p_offset, c.horizon_s)
        trigger = kick_trigger(d_min, env.ball.pos[:, 2], env.modes.kick_started, c.r_thr, c.h_max)
        return Command(torch.cat([p_des, _anchor_z(env)[:, None]], -1), desired_heading(d_b), trigger)


class ScriptedController:
    """Plays a fixed command sequence and triggers at a given step: each segment moves the desired anchor by
    (forward, lateral) m and turns the heading by yaw rad relative to the anchor's current pose, until the episode
    step ``until_step``; the trigger fires at ``trigger_step`` (a replacement high-level controller, for
    evaluation without retraining)."""

    name = "scripted"

    def __init__(self, cfg: "ControllerCfg", device: torch.device):
        if not cfg.segments:
            raise ValueError("controller=scripted needs controller.segments: [{until_step, forward, lateral, yaw}]")
        self.cfg = cfg
        self.until = torch.tensor([s.until_step for s in cfg.segments], device=device)
        self.moves = torch.tensor([[s.forward, s.lateral, s.yaw] for s in cfg.segments],
                                  dtype=torch.float32, device=device)

    def reset(self, env: "TaskContext", ids: Tensor) -> None:
        pass

    def command(self, env: "TaskContext") -> Command:
        step = env.episode_length_buf
        seg = torch.searchsorted(self.until, step, right=True).clamp(max=len(self.until) - 1)
        move = self.moves[seg]
        heading = yaw_quat(env.robot.anchor_quat_w)
        offset = torch.cat([move[:, :2], torch.zeros_like(move[:, :1])], -1)
        pos = env.robot.anchor_pos_w + quat_apply(heading, offset)
        pos = torch.cat([pos[:, :2], _anchor_z(env)[:, None]], -1)
        quat = quat_mul(quat_from_yaw(move[:, 2]), heading)
        trigger = (step == self.cfg.trigger_step) & ~env.modes.kick_started
        return Command(pos, quat, trigger)


CONTROLLERS = {"heuristic": HeuristicPlanner, "scripted": ScriptedController}


def make_controller(cfg: "ControllerCfg", planner: "PlannerCfg", device: torch.device) -> HighLevelController:
    if cfg.name not in CONTROLLERS:
        raise ValueError(f"controller={cfg.name!r}; valid: {sorted(CONTROLLERS)}")
    return HeuristicPlanner(planner, device) if cfg.name == "heuristic" else ScriptedController(cfg, device)
