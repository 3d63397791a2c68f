"""Ball, contact and shot state of every world, updated once per control step (paper "Task Formulation").

The only place where task state changes: reward terms and the evaluator read it, never write it.
"""

from __future__ import annotations

from dataclasses import dataclass, fields

import torch

from robonaldo.sim.physics import may_be_set

_INF = float("inf")


def ball_direction_cos(target: torch.Tensor, ball_at_contact: torch.Tensor, ball_vel: torch.Tensor) -> torch.Tensor:
    """[N] cosine (xy) between the ball's velocity and the direction from the ball at contact to the target
    (PAiD's direction metric and reward)."""
    aim, v = (target - ball_at_contact)[:, :2], ball_vel[:, :2]
    return (aim * v).sum(-1) / (aim.norm(dim=-1) * v.norm(dim=-1)).clamp(min=1e-9)


def kick_foot_ball_gap(kick_foot_pos: torch.Tensor, ball_pos: torch.Tensor, ball_radius: float) -> torch.Tensor:
    """[N] kick-ankle to ball-surface distance, >= 0 (the interaction rewards' d_f)."""
    return ((kick_foot_pos - ball_pos).norm(dim=-1) - ball_radius).clamp(min=0.0)


@dataclass
class SoccerState:
    contacted: torch.Tensor          # [N] bool: a valid (kick-foot) ball contact happened this episode
    contact_step: torch.Tensor       # [N] long: step of the first contact (-1 none)
    min_dist_all: torch.Tensor       # [N] min_{t'<=t} |p_b - p_t| (paper d-hat of Eq. factors)
    min_dist_post: torch.Tensor      # [N] min over post-contact steps (the shot error); inf before contact
    crossed: torch.Tensor            # [N] bool: the ball crossed the goal plane after contact
    cross_point: torch.Tensor        # [N, 3]
    success: torch.Tensor            # [N] bool: post-contact min distance within the stage threshold
    success_step: torch.Tensor       # [N] long: step of the success (-1 none)
    burst_left: torch.Tensor         # [N] long: remaining goal-burst steps
    peak_speed: torch.Tensor         # [N] peak post-contact ball speed
    peak_speed_any: torch.Tensor     # [N] peak ball speed over the whole episode (incoming speed included)
    kick_force: torch.Tensor         # [N] max kick-foot/ball contact force over the last step's substeps
    ball_at_contact: torch.Tensor    # [N, 3] ball position at the first contact
    anchor_at_contact: torch.Tensor  # [N, 3] robot anchor position at the first contact (PAiD's frozen approach)
    direction_cos: torch.Tensor      # [N] PAiD's ball-direction cosine, ``direction_delay`` steps after contact
    min_kick_gap: torch.Tensor       # [N] closest kick-ankle to ball-surface gap so far (m; why a ball was missed)
    drift_at_min_kick_gap: torch.Tensor  # [N] horizontal anchor offset from the reference's at that step (m)

    _fill = {"contact_step": -1, "success_step": -1, "min_dist_all": _INF, "min_dist_post": _INF,
             "direction_cos": float("nan"), "min_kick_gap": _INF, "drift_at_min_kick_gap": float("nan")}

    @classmethod
    def zeros(cls, n: int, device) -> "SoccerState":
        shapes = {"cross_point": (n, 3), "ball_at_contact": (n, 3), "anchor_at_contact": (n, 3)}
        dtypes = {"contacted": torch.bool, "crossed": torch.bool, "success": torch.bool,
                  "contact_step": torch.long, "success_step": torch.long,
                  "burst_left": torch.long}
        return cls(**{f.name: torch.full(shapes.get(f.name, (n,)), cls._fill.get(f.name, 0),
                                         dtype=dtypes.get(f.name, torch.float32), device=device)
                      for f in fields(cls)})

    def reset(self, ids: torch.Tensor) -> None:
        for f in fields(self):
            getattr(self, f.name).index_fill_(0, ids, self._fill.get(f.name, 0))

    def update(self, *, step: torch.Tensor, ball_pos: torch.Tensor, ball_vel: torch.Tensor, target: torch.Tensor,
               kick_contact_found: torch.Tensor, kick_force: torch.Tensor, goal_plane_x: float,
               shot_threshold: float, burst_steps: int, direction_delay: int = 5, round_reset_delay: int = 0,
               anchor_pos: torch.Tensor | None = None, kick_gap: torch.Tensor | None = None,
               anchor_drift: torch.Tensor | None = None) -> None:
        """Fold one control step into the state (per world, no Python loop). ``round_reset_delay`` > 0: that
        many steps after a success the shot round is cleared (paper "delay 100"), so a later shot can score.
        ``kick_gap`` (``kick_foot_ball_gap``) and ``anchor_drift`` (m): this step's, for the closest approach."""
        self.kick_force = kick_force
        if kick_gap is not None:
            closer = kick_gap < self.min_kick_gap
            self.min_kick_gap = torch.where(closer, kick_gap, self.min_kick_gap)
            if anchor_drift is not None:
                self.drift_at_min_kick_gap = torch.where(closer, anchor_drift, self.drift_at_min_kick_gap)
        new_contact = kick_contact_found & ~self.contacted
        self.contact_step = torch.where(new_contact, step, self.contact_step)
        self.ball_at_contact = torch.where(new_contact[:, None], ball_pos, self.ball_at_contact)
        if anchor_pos is not None:
            self.anchor_at_contact = torch.where(new_contact[:, None], anchor_pos, self.anchor_at_contact)
        self.contacted = self.contacted | kick_contact_found
        dist = (ball_pos - target).norm(dim=-1)
        speed = ball_vel.norm(dim=-1)
        self.min_dist_all = torch.minimum(self.min_dist_all, dist)
        self.peak_speed_any = torch.maximum(self.peak_speed_any, speed)
        post = self.contacted
        if not may_be_set(post):   # no world has touched the ball: nothing post-contact to fold in (CPU fast path)
            self.burst_left = (self.burst_left - 1).clamp(min=0)
            return
        self.min_dist_post = torch.where(post, torch.minimum(self.min_dist_post, dist), self.min_dist_post)
        self.peak_speed = torch.where(post, torch.maximum(self.peak_speed, speed), self.peak_speed)
        crossing = post & ~self.crossed & (ball_pos[:, 0] >= goal_plane_x)
        self.cross_point = torch.where(crossing[:, None], ball_pos, self.cross_point)
        self.crossed = self.crossed | crossing
        newly = post & ~self.success & (self.min_dist_post <= shot_threshold)
        self.success = self.success | newly
        self.success_step = torch.where(newly, step, self.success_step)
        self.burst_left = torch.where(newly, burst_steps, (self.burst_left - 1).clamp(min=0))
        at_delay = post & (step == self.contact_step + direction_delay)
        if may_be_set(at_delay):
            cos = ball_direction_cos(target, self.ball_at_contact, ball_vel)
            self.direction_cos = torch.where(at_delay, cos, self.direction_cos)
        if round_reset_delay > 0:   # a success implies a contact this round: nothing to clear without one
            done = self.success & (step >= self.success_step + round_reset_delay)
            if may_be_set(done):
                self.reset_round(done)

    ROUND = ("contacted", "contact_step", "min_dist_all", "min_dist_post", "crossed", "cross_point", "success",
             "success_step", "peak_speed", "ball_at_contact", "anchor_at_contact", "direction_cos", "min_kick_gap",
             "drift_at_min_kick_gap")

    def reset_round(self, mask: torch.Tensor) -> None:
        """Clear the shot round (contact, minima, crossing, success) where ``mask``; the burst runs out."""
        for name in self.ROUND:
            x = getattr(self, name)
            x.masked_fill_(mask.view(-1, *([1] * (x.dim() - 1))), self._fill.get(name, 0))
