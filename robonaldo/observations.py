"""Observation terms (paper appendix Table "Policy observation vector", 547 dims) and the privileged critic.

Every history term is kept noise-free in a [N, history, dim] buffer (oldest first, filled with the first
sample after a reset); the actor view adds fresh uniform noise, the critic view does not.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import TYPE_CHECKING

import torch

from robonaldo.rotations import quat_apply_inverse, quat_conj, quat_mul, rot6d

if TYPE_CHECKING:
    from robonaldo.env import SoccerEnv


def ref_joint_pos(env: "SoccerEnv") -> torch.Tensor:
    return env.ref.joint_pos


def ref_joint_vel(env: "SoccerEnv") -> torch.Tensor:
    return env.ref.joint_vel


def anchor_pos_b(env: "SoccerEnv") -> torch.Tensor:
    """Reference anchor (torso) position in the robot anchor frame."""
    return quat_apply_inverse(env.robot.anchor_quat_w, env.ref.anchor_pos_w - env.robot.anchor_pos_w)


def anchor_ori_b(env: "SoccerEnv") -> torch.Tensor:
    """6-D rotation of q_rob^-1 q_ref (first two columns, row-major)."""
    return rot6d(quat_mul(quat_conj(env.robot.anchor_quat_w), env.ref.anchor_quat_w))


def base_ang_vel(env: "SoccerEnv") -> torch.Tensor:
    return env.imu_ang_vel


def joint_pos_rel(env: "SoccerEnv") -> torch.Tensor:
    """q + encoder bias - default pose."""
    return env.joint_pos + env.encoder_bias - env.default_joint_pos


def joint_vel(env: "SoccerEnv") -> torch.Tensor:
    return env.joint_vel


def last_action(env: "SoccerEnv") -> torch.Tensor:
    return env.actions


def ball_pos_b(env: "SoccerEnv") -> torch.Tensor:
    """Ball position in the robot frame (pelvis by default, ``env.ball_frame``)."""
    return quat_apply_inverse(env.obs_frame_quat, env.ball_pos - env.obs_frame_pos)


def target_pos_b(env: "SoccerEnv") -> torch.Tensor:
    return quat_apply_inverse(env.obs_frame_quat, env.target_pos - env.obs_frame_pos)


def body_pos_b(env: "SoccerEnv") -> torch.Tensor:
    r = env.robot
    rel = r.body_pos_w - r.anchor_pos_w[:, None]
    return quat_apply_inverse(r.anchor_quat_w[:, None].expand_as(r.body_quat_w), rel).flatten(1)


def body_ori_b(env: "SoccerEnv") -> torch.Tensor:
    r = env.robot
    q = quat_mul(quat_conj(r.anchor_quat_w)[:, None].expand_as(r.body_quat_w), r.body_quat_w)
    return rot6d(q).flatten(1)


def body_lin_vel_b(env: "SoccerEnv") -> torch.Tensor:
    r = env.robot
    return quat_apply_inverse(r.anchor_quat_w[:, None].expand(-1, r.body_lin_vel_w.shape[1], -1),
                              r.body_lin_vel_w).flatten(1)


def body_ang_vel_b(env: "SoccerEnv") -> torch.Tensor:
    r = env.robot
    return quat_apply_inverse(r.anchor_quat_w[:, None].expand(-1, r.body_ang_vel_w.shape[1], -1),
                              r.body_ang_vel_w).flatten(1)


def base_lin_vel(env: "SoccerEnv") -> torch.Tensor:
    return env.imu_lin_vel


@dataclass(frozen=True)
class ObsTerm:
    name: str
    fn: object
    dim: int
    history: bool
    noise: str | None  # key of env.noise


def actor_terms(nj: int = 29) -> list[ObsTerm]:
    """Table "Policy observation vector" in order: 29+29+3+6 + 5x(3+29+29+29) + 5x(3+3) = 547."""
    return [ObsTerm("ref_joint_pos", ref_joint_pos, nj, False, None),
            ObsTerm("ref_joint_vel", ref_joint_vel, nj, False, None),
            ObsTerm("anchor_pos_b", anchor_pos_b, 3, False, "anchor_pos"),
            ObsTerm("anchor_ori_b", anchor_ori_b, 6, False, "anchor_ori"),
            ObsTerm("base_ang_vel", base_ang_vel, 3, True, "base_ang_vel"),
            ObsTerm("joint_pos", joint_pos_rel, nj, True, "joint_pos"),
            ObsTerm("joint_vel", joint_vel, nj, True, "joint_vel"),
            ObsTerm("actions", last_action, nj, True, None),
            ObsTerm("ball_pos_b", ball_pos_b, 3, True, "ball_pos"),
            ObsTerm("target_pos_b", target_pos_b, 3, True, "target_pos")]


def critic_extra_terms(nb: int = 14) -> list[ObsTerm]:
    return [ObsTerm("body_pos_b", body_pos_b, 3 * nb, False, None),
            ObsTerm("body_ori_b", body_ori_b, 6 * nb, False, None),
            ObsTerm("body_lin_vel_b", body_lin_vel_b, 3 * nb, False, None),
            ObsTerm("body_ang_vel_b", body_ang_vel_b, 3 * nb, False, None),
            ObsTerm("base_lin_vel", base_lin_vel, 3, False, None)]


def layout(terms: list[ObsTerm], history: int) -> dict[str, slice]:
    """Name -> slice of the concatenated vector."""
    out, i = {}, 0
    for t in terms:
        n = t.dim * (history if t.history else 1)
        out[t.name] = slice(i, i + n)
        i += n
    return out


class ObservationBuffer:
    """Histories of the history terms; assembles the actor (noisy) and critic (clean) vectors."""

    def __init__(self, env: "SoccerEnv", history: int):
        self.env, self.h = env, history
        self.actor = actor_terms()
        self.critic_extra = critic_extra_terms()
        n, dev = env.num_envs, env.device
        self.buf = {t.name: torch.zeros(n, history, t.dim, device=dev) for t in self.actor if t.history}

    def push(self, reset_ids: torch.Tensor | None = None) -> None:
        """Append the current sample; worlds in ``reset_ids`` are filled with it."""
        for t in self.actor:
            if not t.history:
                continue
            x = t.fn(self.env)
            b = self.buf[t.name]
            b[:] = torch.cat([b[:, 1:], x[:, None]], dim=1)
            if reset_ids is not None and reset_ids.numel():
                b[reset_ids] = x[reset_ids, None].expand(-1, self.h, -1)

    def compute(self) -> tuple[torch.Tensor, torch.Tensor]:
        env = self.env
        actor, critic = [], []
        for t in self.actor:
            x = self.buf[t.name].flatten(1) if t.history else t.fn(env)
            critic.append(x)
            if t.noise is not None:
                bound = getattr(env.cfg.env.noise, t.noise)
                x = x + (torch.rand(x.shape, generator=env.gen, device=x.device) * 2 - 1) * bound
            actor.append(x)
        critic += [t.fn(env) for t in self.critic_extra]
        return torch.cat(actor, dim=-1), torch.cat(critic, dim=-1)
