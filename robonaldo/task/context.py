"""What the term functions (observations, rewards, terminations, events), the managers, the Stage-3 modes and the
planner may read of the task: ``TaskContext``, a structural protocol. ``SoccerEnv`` implements it, and so does any
other view with these attributes; the term modules import this protocol, never the environment. Also the
reference's state (``Reference``). Imports only the layer below (scene, soccer state, streams).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING, Any, Callable, Protocol

import torch

from robonaldo.sim.scene.soccer import BodyStates

if TYPE_CHECKING:
    from robonaldo.core.config import Config
    from robonaldo.motion.library import MotionLibrary
    from robonaldo.task.soccer_state import SoccerState
    from robonaldo.core.streams import WorldStreams


@dataclass
class Reference(BodyStates):
    """The reference at each world's frame, with BeyondMimic's anchor-relative body poses (computed on first
    use: rewards and terminations need them, observations do not)."""

    joint_pos: torch.Tensor = None
    joint_vel: torch.Tensor = None
    relative: Callable[[], tuple[torch.Tensor, torch.Tensor]] = None
    _rel: tuple[torch.Tensor, torch.Tensor] | None = None

    @property
    def body_pos_rel_w(self) -> torch.Tensor:
        if self._rel is None:
            self._rel = self.relative()
        return self._rel[0]

    @property
    def body_quat_rel_w(self) -> torch.Tensor:
        if self._rel is None:
            self._rel = self.relative()
        return self._rel[1]


class TaskContext(Protocol):
    """The task's state as the terms read it, [num_envs, ...] tensors on ``device`` (grouped as in the paper)."""

    # the worlds
    cfg: "Config"
    num_envs: int
    num_actions: int
    device: torch.device
    step_dt: float
    all_ids: torch.Tensor
    random: "WorldStreams"
    scene: Any                        # robonaldo.sim.scene.Scene: the compiled model and its layout
    layout: Any
    backend: Any                      # robonaldo.sim.physics.PhysicsBackend
    state_finite: torch.Tensor        # [N] bool: the step's physics state and sensors are finite
    stalled: torch.Tensor             # [N] bool: the rollout did not advance time
    qvel_full: torch.Tensor
    terminated: torch.Tensor
    episode_length_buf: torch.Tensor

    # the robot: bodies, joints, sensors, actions
    robot: BodyStates
    root_idx: int
    anchor_idx: int
    ee_idx: Any
    feet_idx: Any
    kick_idx: int
    joint_pos: torch.Tensor
    joint_vel: torch.Tensor
    joint_torque: torch.Tensor
    default_joint_pos: torch.Tensor
    soft_limits: torch.Tensor
    encoder_bias: torch.Tensor
    delay: torch.Tensor
    imu_ang_vel: torch.Tensor
    imu_lin_vel: torch.Tensor
    gravity_dir: torch.Tensor
    actions: torch.Tensor
    prev_actions: torch.Tensor
    prev_prev_actions: torch.Tensor

    # the reference and its clock (Stage 3: the modes)
    ref: Reference
    motion: "MotionLibrary"
    frame: torch.Tensor
    modes: Any                        # robonaldo.task.modes.KickModes or None
    clock: Any                        # the reference clock: modes.FrameClock, or the KickModes of Stage 3
    events: Any                       # robonaldo.task.managers.EventManager (its reset samplers)
    anchor_cue: Any
    amp_reference: Any

    # the ball, the target and the contacts
    ball_pos: torch.Tensor
    ball_vel: torch.Tensor
    ball_radius: float
    ball_nominal: torch.Tensor
    target_pos: torch.Tensor
    goal_plane_x: float
    target_area: Any
    soccer: "SoccerState"
    kick_foot_pos: torch.Tensor
    kick_foot_vel: torch.Tensor
    feet_contact: torch.Tensor
    first_contact: torch.Tensor
    last_air_time: torch.Tensor
    short_contact_liftoff: torch.Tensor
    undesired_contact: torch.Tensor
