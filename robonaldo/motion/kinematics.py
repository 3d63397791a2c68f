"""Body states of a joint trajectory through the project's G1: forward kinematics and finite-difference
velocities (root and joints differentiated, body velocities from MuJoCo at those generalized velocities)."""

from __future__ import annotations

from functools import lru_cache

import mujoco
import numpy as np

from robonaldo.motion.format import FPS, Motion
from robonaldo.sim.scene.g1 import body_names, build_g1, joint_names


@lru_cache(maxsize=1)
def g1_model() -> mujoco.MjModel:
    """The G1 alone (no scene): the kinematic model motions are defined on."""
    from robonaldo.core.config import default_robot

    spec = mujoco.MjSpec()
    spec.compiler.degree = False  # g1.yaml ranges are in rad (MjSpec defaults to degrees)
    build_g1(spec, default_robot())
    return spec.compile()


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product of wxyz quaternions, batched over leading axes."""
    aw, ax, ay, az = np.moveaxis(a, -1, 0)
    bw, bx, by, bz = np.moveaxis(b, -1, 0)
    return np.stack([aw * bw - ax * bx - ay * by - az * bz, aw * bx + ax * bw + ay * bz - az * by,
                     aw * by - ax * bz + ay * bw + az * bx, aw * bz + ax * by - ay * bx + az * bw], axis=-1)


def quat_conj(q: np.ndarray) -> np.ndarray:
    return q * np.array([1.0, -1.0, -1.0, -1.0])


def quat_rotate(q: np.ndarray, v: np.ndarray) -> np.ndarray:
    """Rotate vectors ``v`` [..., 3] by wxyz quaternions ``q`` [..., 4] (broadcast over leading axes)."""
    w, u = q[..., :1], q[..., 1:]
    t = 2.0 * np.cross(u, v)
    return v + w * t + np.cross(u, t)


def quat_to_rotvec(q: np.ndarray) -> np.ndarray:
    q = np.where(q[..., :1] < 0, -q, q)
    v = q[..., 1:]
    s = np.linalg.norm(v, axis=-1, keepdims=True)
    angle = 2.0 * np.arctan2(s, q[..., :1])
    return np.where(s > 1e-12, v / np.maximum(s, 1e-12) * angle, 2.0 * v)


def angular_velocity_fd(quat: np.ndarray, dt: float) -> np.ndarray:
    """World-frame angular velocity of a wxyz quaternion track [T, 4]: central differences inside,
    one-sided at the ends."""
    omega = np.zeros(quat.shape[:-1] + (3,))
    omega[1:-1] = quat_to_rotvec(quat_mul(quat[2:], quat_conj(quat[:-2]))) / (2 * dt)
    omega[0] = quat_to_rotvec(quat_mul(quat[1], quat_conj(quat[0]))) / dt
    omega[-1] = quat_to_rotvec(quat_mul(quat[-1], quat_conj(quat[-2]))) / dt
    return omega


def motion_from_trajectory(root_pos: np.ndarray, root_quat: np.ndarray, joint_pos: np.ndarray, *,
                           fps: float = FPS, source: str = "", strike_frame: int = -1, tau_kick: int = -1,
                           kick_foot: str | None = None) -> Motion:
    """Root pose [T,3]/[T,4] (wxyz) and MuJoCo-order joint angles [T,29] -> a full ``Motion`` (``kick_foot``
    None: the packaged robot's)."""
    from robonaldo.core.config import default_robot

    m = g1_model()
    d = mujoco.MjData(m)
    dt = 1.0 / fps
    root_quat = root_quat / np.linalg.norm(root_quat, axis=-1, keepdims=True)
    joint_vel = np.gradient(joint_pos, dt, axis=0)
    root_lin = np.gradient(root_pos, dt, axis=0)
    root_ang_w = angular_velocity_fd(root_quat, dt)
    t_len, nb = joint_pos.shape[0], len(body_names())
    ids = [m.body(n).id for n in body_names()]
    out = {k: np.zeros((t_len, nb, 3)) for k in ("body_pos_w", "body_lin_vel_w", "body_ang_vel_w")}
    out["body_quat_w"] = np.zeros((t_len, nb, 4))
    vel = np.zeros(6)
    for t in range(t_len):
        d.qpos[0:3], d.qpos[3:7], d.qpos[7:] = root_pos[t], root_quat[t], joint_pos[t]
        # free joint: linear velocity in world, angular velocity in the body frame
        rot = np.zeros(9)
        mujoco.mju_quat2Mat(rot, root_quat[t])
        d.qvel[0:3], d.qvel[3:6], d.qvel[6:] = root_lin[t], rot.reshape(3, 3).T @ root_ang_w[t], joint_vel[t]
        mujoco.mj_forward(m, d)
        out["body_pos_w"][t] = d.xpos[ids]
        out["body_quat_w"][t] = d.xquat[ids]
        for i, b in enumerate(ids):
            mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, b, vel, 0)
            out["body_ang_vel_w"][t, i], out["body_lin_vel_w"][t, i] = vel[:3], vel[3:]
    return Motion(joint_pos=joint_pos, joint_vel=joint_vel, fps=fps, source=source, strike_frame=strike_frame,
                  tau_kick=tau_kick, kick_foot=kick_foot or default_robot().kick_foot,
                  joint_names=joint_names(), body_names=body_names(),
                  **out).validate(source or "trajectory")
