"""Ball, contact and shot state of every world, updated once per control step (paper "Task Formulation").

The only place where task state changes: reward terms read it, never write it.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch


@dataclass
class SoccerState:
    contacted: torch.Tensor          # [N] bool: a valid foot-ball contact happened this episode
    contact_step: torch.Tensor       # [N] long: step of the first contact (-1 none)
    min_dist_all: torch.Tensor       # [N] min_{t'<=t} |p_b - p_t| (paper d-hat of Eq. factors)
    min_dist_post: torch.Tensor      # [N] min over post-contact steps (shot error); inf before contact
    crossed: torch.Tensor            # [N] bool: the ball crossed the goal plane after contact
    cross_point: torch.Tensor        # [N, 3]
    success: torch.Tensor            # [N] bool: post-contact min distance within the stage threshold
    burst_left: torch.Tensor         # [N] long: remaining goal-burst steps
    peak_speed: torch.Tensor         # [N] peak post-contact ball speed
    kick_force: torch.Tensor         # [N] max kick-foot/ball contact force over the last step's substeps

    @classmethod
    def zeros(cls, n: int, device) -> "SoccerState":
        f = dict(device=device)
        return cls(torch.zeros(n, dtype=torch.bool, **f), torch.full((n,), -1, dtype=torch.long, **f),
                   torch.full((n,), float("inf"), **f), torch.full((n,), float("inf"), **f),
                   torch.zeros(n, dtype=torch.bool, **f), torch.zeros(n, 3, **f), torch.zeros(n, dtype=torch.bool, **f),
                   torch.zeros(n, dtype=torch.long, **f), torch.zeros(n, **f), torch.zeros(n, **f))

    def reset(self, ids: torch.Tensor) -> None:
        self.contacted[ids] = False
        self.contact_step[ids] = -1
        self.min_dist_all[ids] = float("inf")
        self.min_dist_post[ids] = float("inf")
        self.crossed[ids] = False
        self.cross_point[ids] = 0.0
        self.success[ids] = False
        self.burst_left[ids] = 0
        self.peak_speed[ids] = 0.0
        self.kick_force[ids] = 0.0

    def update(self, *, step: torch.Tensor, ball_pos: torch.Tensor, ball_vel: torch.Tensor, target: torch.Tensor,
               kick_contact_found: torch.Tensor, kick_force: torch.Tensor, goal_plane_x: float,
               shot_threshold: float, burst_steps: int) -> None:
        """Fold one control step into the state (per world, no Python loop)."""
        self.kick_force = kick_force
        new_contact = kick_contact_found & ~self.contacted
        self.contact_step = torch.where(new_contact, step, self.contact_step)
        self.contacted = self.contacted | kick_contact_found
        dist = (ball_pos - target).norm(dim=-1)
        self.min_dist_all = torch.minimum(self.min_dist_all, dist)
        post = self.contacted
        self.min_dist_post = torch.where(post, torch.minimum(self.min_dist_post, dist), self.min_dist_post)
        self.peak_speed = torch.where(post, torch.maximum(self.peak_speed, ball_vel.norm(dim=-1)), self.peak_speed)
        crossing = post & ~self.crossed & (ball_pos[:, 0] >= goal_plane_x)
        self.cross_point = torch.where(crossing[:, None], ball_pos, self.cross_point)
        self.crossed = self.crossed | crossing
        newly = post & ~self.success & (self.min_dist_post <= shot_threshold)
        self.success = self.success | newly
        self.burst_left = torch.where(newly, torch.full_like(self.burst_left, burst_steps),
                                      (self.burst_left - 1).clamp(min=0))
