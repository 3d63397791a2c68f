"""What the term functions (observations, rewards, terminations, events), the managers, the Stage-3 modes and the
planner may read of the task, as structural protocols: ``ObservationContext`` (what a policy observes; the deploy
loop's ``DeployView`` implements it too) and ``TaskContext`` (all the terms read; ``SoccerEnv`` implements it). The
state is grouped: the robot (``RobotState``), the ball (``BallState``), the feet's and the kick's contacts
(``Contacts``) and the reference (``Reference``), beside the worlds' constants and the policy's actions. The term
modules import these protocols, never the environment. Imports only the layer below (scene, soccer state,
streams).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any, Callable, Protocol

import torch

from robonaldo.sim.scene.soccer import BodyStates
from robonaldo.task.soccer_state import kick_foot_ball_gap

if TYPE_CHECKING:
    from robonaldo.core.config import Config
    from robonaldo.motion.library import MotionLibrary
    from robonaldo.task.soccer_state import SoccerState
    from robonaldo.core.streams import WorldStreams


@dataclass
class RobotState(BodyStates):
    """The robot as read after a physics step: its tracked bodies (``BodyStates``), its joints [N, J] (MuJoCo
    order) and its IMU [N, 3] (pelvis frame); the kick foot is the tracked body ``kick_idx``."""

    joint_pos: torch.Tensor = None
    joint_vel: torch.Tensor = None
    imu_ang_vel: torch.Tensor = None
    imu_lin_vel: torch.Tensor = None
    kick_idx: int = 0

    @property
    def kick_foot_pos(self) -> torch.Tensor:
        return self.body_pos_w[:, self.kick_idx]

    @property
    def kick_foot_vel(self) -> torch.Tensor:
        return self.body_lin_vel_w[:, self.kick_idx]


@dataclass
class BallState:
    """The ball: position and linear velocity [N, 3] (world), its radius, and each world's nominal spawn position
    (the motion's ball, that spawn ranges offset)."""

    pos: torch.Tensor
    vel: torch.Tensor
    radius: float
    nominal: torch.Tensor


@dataclass
class Contacts:
    """The feet's floor contacts [N, 2] and their timers, the kick foot's ball contact [N], undesired contacts [N].

    ``feet`` is the contact as of the last ``update`` (once per step); ``feet_now`` the latest reading (a reset
    re-reads it without advancing the timers)."""

    feet: torch.Tensor
    feet_now: torch.Tensor
    first: torch.Tensor            # touched down this step
    last_air_time: torch.Tensor    # the flight that ended at a touch-down (s), 0 elsewhere
    short_liftoff: torch.Tensor    # lifted off after a contact shorter than ``min_contact_s``
    contact_time: torch.Tensor
    air_time: torch.Tensor
    undesired: torch.Tensor
    kick_found: torch.Tensor
    kick_force: torch.Tensor

    @classmethod
    def zeros(cls, n: int, device: torch.device) -> "Contacts":
        b = dict(dtype=torch.bool, device=device)
        f = dict(dtype=torch.float32, device=device)
        return cls(feet=torch.zeros(n, 2, **b), feet_now=torch.zeros(n, 2, **b), first=torch.zeros(n, 2, **b),
                   last_air_time=torch.zeros(n, 2, **f), short_liftoff=torch.zeros(n, 2, **b),
                   contact_time=torch.zeros(n, 2, **f), air_time=torch.zeros(n, 2, **f),
                   undesired=torch.zeros(n, **b), kick_found=torch.zeros(n, **b), kick_force=torch.zeros(n, **f))

    def read(self, feet_now: torch.Tensor, undesired: torch.Tensor, kick_found: torch.Tensor,
             kick_force: torch.Tensor) -> None:
        self.feet_now, self.undesired, self.kick_found, self.kick_force = feet_now, undesired, kick_found, kick_force

    def update(self, dt: float, min_contact_s: float) -> None:
        """Once per step: foot contact, its duration, and lift-offs after a too-short contact."""
        contact = self.feet_now
        liftoff = self.feet & ~contact
        self.short_liftoff = liftoff & (self.contact_time < min_contact_s)
        self.contact_time = torch.where(contact, self.contact_time + dt, torch.zeros_like(self.contact_time))
        self.first = contact & ~self.feet
        self.last_air_time = torch.where(self.first, self.air_time, torch.zeros_like(self.air_time))
        self.air_time = torch.where(contact, torch.zeros_like(self.air_time), self.air_time + dt)
        self.feet = contact

    def reset(self, ids: torch.Tensor) -> None:
        self.contact_time[ids] = 0.0
        self.air_time[ids] = 0.0

    def clear(self, ids: torch.Tensor) -> None:
        """After a reset's re-read: no contact carried over, no lift-off to punish."""
        self.feet[ids] = False
        self.short_liftoff[ids] = False


@dataclass
class Reference(BodyStates):
    """The reference at each world's frame, with BeyondMimic's anchor-relative body poses (computed on first
    use: rewards and terminations need them, observations do not)."""

    joint_pos: torch.Tensor = None
    joint_vel: torch.Tensor = None
    relative: Callable[[], tuple[torch.Tensor, torch.Tensor]] = None
    _rel: tuple[torch.Tensor, torch.Tensor] | None = field(default=None, repr=False)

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


class ObservationContext(Protocol):
    """What the policy's observation terms read (paper appendix Table "Policy observation vector"), [N, ...]: the
    robot's sensors, the reference and the anchor cue, the last action, the ball and the target."""

    robot: RobotState
    ref: Reference
    anchor_cue: tuple[torch.Tensor, torch.Tensor]   # world pose the cue shows: the reference anchor, or the command
    root_idx: int
    gravity_dir: torch.Tensor
    encoder_bias: torch.Tensor
    default_joint_pos: torch.Tensor
    actions: torch.Tensor
    ball: BallState
    target_pos: torch.Tensor
    layout: Any                       # robonaldo.sim.scene.soccer.SceneLayout: body names to indices


class TaskContext(ObservationContext, Protocol):
    """The task's state as all the terms read it, [num_envs, ...] tensors on ``device``."""

    # the worlds
    cfg: "Config"
    num_envs: int
    num_actions: int
    device: torch.device
    step_dt: float
    all_ids: torch.Tensor
    random: "WorldStreams"
    scene: Any                        # robonaldo.sim.scene.Scene: the compiled model and its layout
    backend: Any                      # robonaldo.sim.physics.PhysicsBackend
    state_finite: torch.Tensor        # [N] bool: the step's physics state and sensors are finite
    stalled: torch.Tensor             # [N] bool: the rollout did not advance time
    qvel_full: torch.Tensor
    terminated: torch.Tensor
    episode_length_buf: torch.Tensor

    # the robot's indices, joints' constants and randomization, actuators, past actions
    anchor_idx: int
    ee_idx: Any
    feet_idx: Any
    soft_limits: torch.Tensor
    delay: torch.Tensor
    joint_torque: torch.Tensor
    prev_actions: torch.Tensor
    prev_prev_actions: torch.Tensor

    # the reference's clock (Stage 3: the modes) and reset samplers
    motion: "MotionLibrary"
    frame: torch.Tensor
    modes: Any                        # robonaldo.task.modes.KickModes or None
    clock: Any                        # the reference clock: modes.FrameClock, or the KickModes of Stage 3
    events: Any                       # robonaldo.task.managers.EventManager (its reset samplers)
    amp_reference: Any

    # the target, the field and the shot, the contacts
    goal_plane_x: float
    target_area: Any
    soccer: "SoccerState"
    contacts: Contacts


def kick_gap(env: "TaskContext") -> torch.Tensor:
    """[N] kick-ankle to ball-surface distance (m), >= 0 (the interaction rewards', and the evaluator's
    ``kick_gap``)."""
    return kick_foot_ball_gap(env.robot.kick_foot_pos, env.ball.pos, env.ball.radius)


def anchor_offset_xy(env: "TaskContext") -> torch.Tensor:
    """[N] horizontal distance (m) of the robot's anchor from the reference's (the drift termination's, and the
    evaluator's ``kick_gap_drift``)."""
    return (env.ref.anchor_pos_w[:, :2] - env.robot.anchor_pos_w[:, :2]).norm(dim=-1)


def end_effector_dz(env: "TaskContext") -> torch.Tensor:
    """[N, E] z^relref - z of each end effector (m), the quantity of the paper's EEF Delta p_z termination:
    positive where the robot's end effector is below the reference's."""
    ee = env.ee_idx
    return env.ref.body_pos_rel_w[:, ee, 2] - env.robot.body_pos_w[:, ee, 2]
