"""AMP's state features Phi(s) (Peng et al. 2021; baselines.md section 4.1): pure functions of a kinematic state,
concatenated in the order ``observation.amp.features`` names them. The environment computes Phi for the robot (the
``amp`` observation group, ``extras["amp_next"]``) and for every reference frame; the discriminator that scores
them is ``robonaldo.learn.amp``.
"""

from __future__ import annotations

from dataclasses import dataclass

import torch
from torch import Tensor

from robonaldo.core.rotations import quat_apply_inverse, yaw_quat


@dataclass
class KinematicState:
    """What Phi reads of a robot or a reference: joints [N, 29] and tracked-body states [N, B, .] (world)."""

    joint_pos: Tensor
    joint_vel: Tensor
    body_pos_w: Tensor
    body_quat_w: Tensor
    body_lin_vel_w: Tensor
    body_ang_vel_w: Tensor


# -- Phi(s): each feature of a state, given the root body and the key bodies (tracked indices) --------------------

def joint_pos(s: KinematicState, root: int, key: list[int]) -> Tensor:
    return s.joint_pos


def joint_vel(s: KinematicState, root: int, key: list[int]) -> Tensor:
    return s.joint_vel


def base_lin_vel_b(s: KinematicState, root: int, key: list[int]) -> Tensor:
    """Root linear velocity in the root frame."""
    return quat_apply_inverse(s.body_quat_w[:, root], s.body_lin_vel_w[:, root])


def base_ang_vel_b(s: KinematicState, root: int, key: list[int]) -> Tensor:
    """Root angular velocity in the root frame."""
    return quat_apply_inverse(s.body_quat_w[:, root], s.body_ang_vel_w[:, root])


def projected_gravity(s: KinematicState, root: int, key: list[int]) -> Tensor:
    """Root tilt: gravity's direction in the root frame."""
    q = s.body_quat_w[:, root]
    down = torch.zeros(q.shape[0], 3, dtype=q.dtype, device=q.device)
    down[:, 2] = -1.0
    return quat_apply_inverse(q, down)


def root_height(s: KinematicState, root: int, key: list[int]) -> Tensor:
    return s.body_pos_w[:, root, 2:3]


def key_body_pos_h(s: KinematicState, root: int, key: list[int]) -> Tensor:
    """Key-body positions relative to the root in its heading (yaw-only) frame, flattened."""
    rel = s.body_pos_w[:, key] - s.body_pos_w[:, root, None]
    heading = yaw_quat(s.body_quat_w[:, root])[:, None].expand(-1, len(key), 4)
    return quat_apply_inverse(heading, rel).flatten(1)


FEATURES = {f.__name__: f for f in (joint_pos, joint_vel, base_lin_vel_b, base_ang_vel_b, projected_gravity,
                                    root_height, key_body_pos_h)}


class AmpFeatureError(ValueError):
    pass


def check_features(names: list[str]) -> None:
    unknown = [n for n in names if n not in FEATURES]
    if unknown or not names:
        raise AmpFeatureError(f"observation.amp.features {list(names)}: unknown {unknown}; valid: {sorted(FEATURES)}")


def features(s: KinematicState, names: list[str], root: int, key: list[int]) -> Tensor:
    """Phi(s) [N, D]: the named features concatenated in order."""
    check_features(names)
    return torch.cat([FEATURES[n](s, root, key) for n in names], dim=-1)
