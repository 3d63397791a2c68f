"""Terminations (BeyondMimic's, with the paper's per-stage thresholds, Table "Three-stage curriculum") and the
simulation-instability check. Each term is pure and returns a bool tensor [num_envs]; conf/termination selects
them and gives their thresholds."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import torch

from robonaldo.core.rotations import down_z_in_frame
from robonaldo.task.context import anchor_offset_xy, end_effector_dz

if TYPE_CHECKING:
    from robonaldo.task.context import TaskContext


def anchor_height(env: "TaskContext", threshold: float) -> torch.Tensor:
    return (env.ref.anchor_pos_w[:, 2] - env.robot.anchor_pos_w[:, 2]).abs() > threshold


def anchor_orientation(env: "TaskContext", threshold: float) -> torch.Tensor:
    """|g_z^ref - g_z^rob|: gravity projected into the reference and the robot anchor frames."""
    return (down_z_in_frame(env.ref.anchor_quat_w) - down_z_in_frame(env.robot.anchor_quat_w)).abs() > threshold


def anchor_drift(env: "TaskContext", threshold: float) -> torch.Tensor:
    """The anchor more than ``threshold`` (m) from the reference's in the horizontal plane (not in the paper, whose
    BeyondMimic terminations look at heights only): a robot that does not walk the approach ends there."""
    return anchor_offset_xy(env) > threshold


def end_effector_height(env: "TaskContext", threshold: float) -> torch.Tensor:
    """Any end effector with |z^relref - z| > threshold (the paper's EEF Delta p_z)."""
    return (end_effector_dz(env).abs() > threshold).any(-1)


def fall_height(env: "TaskContext", min_height: float) -> torch.Tensor:
    """The anchor body below ``min_height`` (m, world z): the fall rule of ``experiment.alive=fall``."""
    return env.robot.anchor_pos_w[:, 2] < min_height


def fall_tilt(env: "TaskContext", max_tilt_deg: float) -> torch.Tensor:
    """The anchor body tilted more than ``max_tilt_deg`` from upright (the angle between its z axis and world up)."""
    return -down_z_in_frame(env.robot.anchor_quat_w) < math.cos(math.radians(max_tilt_deg))


def nonfinite_state(env: "TaskContext") -> torch.Tensor:
    """A NaN or inf in the world's physics state (qpos, qvel) or sensor reading this step (not in the paper). The
    environment reads such a world as zeros (``env.state_finite`` says where) and resets it, so the others, the
    rewards, the observations and PPO never see the non-finite values."""
    return ~env.state_finite


def instability(env: "TaskContext", max_qvel: float) -> torch.Tensor:
    """Applies whatever conf/termination holds: a non-finite state (``nonfinite_state``), a huge velocity, or a
    rollout that stopped advancing time (MuJoCo reset a diverged world itself, with a warning)."""
    return nonfinite_state(env) | (env.qvel_full.abs() > max_qvel).any(-1) | env.stalled
