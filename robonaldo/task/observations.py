"""Observation terms (paper appendix Table "Policy observation vector", 547 dims) and the privileged critic's.

Each term is pure: it reads an ``ObservationContext`` (the environment, or the deploy loop's view) and returns
[num_envs, dim]. Which terms, in which order, with
which history and noise, is the table in conf/observation; ``robonaldo.task.managers.ObservationManager`` builds it.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import torch

from robonaldo.core.rotations import quat_apply_inverse, quat_conj, quat_mul, rot6d

if TYPE_CHECKING:
    from robonaldo.task.context import ObservationContext

# terms that show the reference motion (or Stage 3's command in its anchor cue): none of them is observed by a
# method without a reference (method.use_reference=false, the PPO and AMP baselines)
REFERENCE_TERMS = ("ref_joint_pos", "ref_joint_vel", "anchor_pos_b", "anchor_ori_b", "ref_anchor_ang_vel_b")


def ref_joint_pos(env: "ObservationContext") -> torch.Tensor:
    return env.ref.joint_pos


def ref_joint_vel(env: "ObservationContext") -> torch.Tensor:
    return env.ref.joint_vel


def anchor_pos_b(env: "ObservationContext") -> torch.Tensor:
    """The anchor cue's position in the robot anchor frame: the reference anchor (torso), or in Stage 3 the
    locomotion command's desired anchor (``env.anchor_cue``)."""
    return quat_apply_inverse(env.robot.anchor_quat_w, env.anchor_cue[0] - env.robot.anchor_pos_w)


def anchor_ori_b(env: "ObservationContext") -> torch.Tensor:
    """6-D rotation of q_rob^-1 q_cue (first two columns, row-major); q_cue as ``anchor_pos_b``."""
    return rot6d(quat_mul(quat_conj(env.robot.anchor_quat_w), env.anchor_cue[1]))


def base_ang_vel(env: "ObservationContext") -> torch.Tensor:
    return env.robot.imu_ang_vel


def joint_pos_rel(env: "ObservationContext") -> torch.Tensor:
    """q + encoder bias - default pose."""
    return env.robot.joint_pos + env.encoder_bias - env.default_joint_pos


def joint_vel(env: "ObservationContext") -> torch.Tensor:
    return env.robot.joint_vel


def last_action(env: "ObservationContext") -> torch.Tensor:
    return env.actions


def _in_body_frame(env: "ObservationContext", point_w: torch.Tensor, frame_body: str) -> torch.Tensor:
    i = env.layout.tracked_index(frame_body)
    return quat_apply_inverse(env.robot.body_quat_w[:, i], point_w - env.robot.body_pos_w[:, i])


def ball_pos_b(env: "ObservationContext", frame_body: str) -> torch.Tensor:
    """Ball position in the frame of the tracked body ``frame_body``."""
    return _in_body_frame(env, env.ball.pos, frame_body)


def target_pos_b(env: "ObservationContext", frame_body: str) -> torch.Tensor:
    return _in_body_frame(env, env.target_pos, frame_body)


def _in_anchor_frame(env: "ObservationContext") -> tuple[torch.Tensor, torch.Tensor, torch.Tensor]:
    """The tracked bodies' positions (from the anchor) and linear and angular velocities in the robot anchor frame,
    [N, B, 3] each: one rotation for all three, once per reading of the robot (``BodyStates.derived``)."""
    r = env.robot
    if "in_anchor_frame" not in r.derived:
        v = torch.cat([r.body_pos_w - r.anchor_pos_w[:, None], r.body_lin_vel_w, r.body_ang_vel_w], dim=1)
        r.derived["in_anchor_frame"] = quat_apply_inverse(r.anchor_quat_w[:, None].expand(-1, v.shape[1], -1),
                                                          v).chunk(3, dim=1)
    return r.derived["in_anchor_frame"]


def body_pos_b(env: "ObservationContext") -> torch.Tensor:
    return _in_anchor_frame(env)[0].flatten(1)


def body_ori_b(env: "ObservationContext") -> torch.Tensor:
    r = env.robot
    q = quat_mul(quat_conj(r.anchor_quat_w)[:, None].expand_as(r.body_quat_w), r.body_quat_w)
    return rot6d(q).flatten(1)


def body_lin_vel_b(env: "ObservationContext") -> torch.Tensor:
    return _in_anchor_frame(env)[1].flatten(1)


def body_ang_vel_b(env: "ObservationContext") -> torch.Tensor:
    return _in_anchor_frame(env)[2].flatten(1)


def base_lin_vel(env: "ObservationContext") -> torch.Tensor:
    return env.robot.imu_lin_vel


def projected_gravity(env: "ObservationContext") -> torch.Tensor:
    """Gravity direction in the root (pelvis) frame (PAiD's policy observation)."""
    q = env.robot.body_quat_w[:, env.root_idx]
    return quat_apply_inverse(q, env.gravity_dir.expand(q.shape[0], 3))


def ref_anchor_ang_vel_b(env: "ObservationContext") -> torch.Tensor:
    """The reference anchor's angular velocity in the reference anchor frame (PAiD's policy observation)."""
    return quat_apply_inverse(env.ref.anchor_quat_w, env.ref.body_ang_vel_w[:, env.ref.anchor_idx])
