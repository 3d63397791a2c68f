"""Resets and domain randomization (paper appendix "Domain randomization"; BeyondMimic RSI).

Three kinds of term, each selected by a table in conf/ and called with its ``params``:
- samplers (conf/events, replaced per evaluation regime by conf/regime): ``start_frame(env, n)``,
  ``robot_state(env, frames)``, ``ball(env, n, frames)``, ``target(env, n)``; they return new state and
  change nothing;
- reset randomizations (conf/dr ``reset``): ``fn(env, ids, **params)``, drawn per episode;
- interval randomizations (conf/dr ``interval``): ``fn(env, due, **params)`` with ``due`` a bool mask [N].
Every random draw comes from the drawing worlds' own streams (``env.random``, robonaldo/core/streams.py): a reset draws
for the reset worlds only, so it never changes another world's draws.
"""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import torch

from robonaldo.core.rotations import quat_apply_inverse, quat_from_euler_xyz, quat_from_yaw, quat_mul, yaw_from_quat

if TYPE_CHECKING:
    from robonaldo.task.context import TaskContext


def uniform(env: "TaskContext", shape, low, high, where: torch.Tensor | None = None) -> torch.Tensor:
    """U(low, high) of ``shape`` from the drawing worlds' streams (``env.random``; ``where``: which of them consume
    it); scalar bounds stay Python numbers, per-axis bounds become tensors once."""
    u = env.random.rand(shape, where)
    if isinstance(low, (int, float)) and isinstance(high, (int, float)):
        return u.mul_(high - low).add_(low)
    low, span = _bounds(low, high, env.device)
    return low + span * u


_BOUNDS: dict = {}


def _bounds(low, high, device: torch.device) -> tuple[torch.Tensor, torch.Tensor]:
    """(low, high - low) as float32 tensors; made once per list of bounds (a table's ranges)."""
    key = (tuple(map(float, low)) if hasattr(low, "__len__") else float(low),
           tuple(map(float, high)) if hasattr(high, "__len__") else float(high), device)
    if key not in _BOUNDS:
        low_t = torch.as_tensor(low, dtype=torch.float32, device=device)
        _BOUNDS[key] = (low_t, torch.as_tensor(high, dtype=torch.float32, device=device) - low_t)
    return _BOUNDS[key]


def sym(env: "TaskContext", shape, bound, where: torch.Tensor | None = None) -> torch.Tensor:
    """U(-bound, bound); ``bound`` a number or one per axis."""
    if isinstance(bound, (int, float)):
        return uniform(env, shape, -bound, bound, where)
    return uniform(env, shape, [-float(b) for b in bound], [float(b) for b in bound], where)


# -- samplers: start frame -------------------------------------------------------------------------------------

def sampled_start_frame(env: "TaskContext", n: int) -> torch.Tensor:
    """BeyondMimic's start-frame sampling (motion.sampling: adaptive, uniform or start)."""
    return env.motion.sample_start(n, env.random)


def fixed_start_frame(env: "TaskContext", n: int, frame: int) -> torch.Tensor:
    return torch.full((n,), frame, dtype=torch.long, device=env.device)


def frames_before_strike(env: "TaskContext", n: int, lead_s: float) -> torch.Tensor:
    """Start ``lead_s`` before the reference's strike frame (frame 0 for a motion without one)."""
    strike = env.motion.strike_frame
    frame = max(strike - int(round(lead_s / env.step_dt)), 0) if strike >= 0 else 0
    return fixed_start_frame(env, n, frame)


# -- samplers: robot -----------------------------------------------------------------------------------------------

def reference_state_init(env: "TaskContext", frames: torch.Tensor, pos_xy: float, pos_z: float, roll_pitch: float,
                         yaw: float, lin_vel, ang_vel, joint_pos: float):
    """RSI: the reference root pose and joints at ``frames`` plus BeyondMimic's uniform noise. Returns the
    robot's (qpos [n, 7 + nj], qvel [n, 6 + nj]), float32 on the env device."""
    lib, n, root = env.motion, frames.numel(), env.root_idx
    pos = lib.body_pos_w(frames)[:, root].clone()
    quat = lib.body_quat_w(frames)[:, root]
    pos[:, :2] += sym(env, (n, 2), pos_xy)
    pos[:, 2] += sym(env, (n,), pos_z)
    rpy = sym(env, (n, 3), [roll_pitch, roll_pitch, yaw])
    quat = quat_mul(quat_from_euler_xyz(rpy[:, 0], rpy[:, 1], rpy[:, 2]), quat)
    lin = lib.body_lin_vel_w(frames)[:, root] + sym(env, (n, 3), lin_vel)
    ang_w = lib.body_ang_vel_w(frames)[:, root] + sym(env, (n, 3), ang_vel)
    jp = lib.joint_pos(frames) + sym(env, (n, env.num_actions), joint_pos)
    jp = torch.maximum(torch.minimum(jp, env.soft_limits[:, 1]), env.soft_limits[:, 0])
    jv = lib.joint_vel(frames)
    qpos = torch.cat([pos, quat, jp], dim=-1)
    qvel = torch.cat([lin, quat_apply_inverse(quat, ang_w), jv], dim=-1)  # free joint: angular in body frame
    return qpos, qvel


def default_pose_init(env: "TaskContext", frames: torch.Tensor, pos_xy: float, yaw: float, joint_pos: float):
    """The default standing pose (robot.default_joint_pos at robot.init_height, at rest) where the reference's
    root stands at ``frames``, facing its heading, plus uniform noise: the start of a method that learns without
    the reference (baselines.md section 5a, "default-pose init, no reference-state init")."""
    lib, n, root = env.motion, frames.numel(), env.root_idx
    pos = lib.body_pos_w(frames)[:, root].clone()
    pos[:, :2] += sym(env, (n, 2), pos_xy)
    pos[:, 2] = env.cfg.robot.init_height
    heading = yaw_from_quat(lib.body_quat_w(frames)[:, root]) + sym(env, (n,), yaw)
    jp = env.default_joint_pos.expand(n, -1) + sym(env, (n, env.num_actions), joint_pos)
    jp = torch.maximum(torch.minimum(jp, env.soft_limits[:, 1]), env.soft_limits[:, 0])
    qpos = torch.cat([pos, quat_from_yaw(heading), jp], dim=-1)
    return qpos, torch.zeros(n, 6 + env.num_actions, device=env.device)


# -- samplers: ball and target -------------------------------------------------------------------------------------

def stage_ball(env: "TaskContext", n: int, frames: torch.Tensor, spawn_xy: float, speed_xy: float):
    """Ball around the nominal ball within +-spawn_xy, rolling at U(0, speed_xy) in a uniform heading
    (Table "Three-stage curriculum")."""
    ball = env.ball.nominal.repeat(n, 1)
    ball[:, :2] += sym(env, (n, 2), spawn_xy)
    speed = uniform(env, (n,), 0.0, speed_xy)
    heading = uniform(env, (n,), -math.pi, math.pi)
    vel = torch.stack([speed * torch.cos(heading), speed * torch.sin(heading), torch.zeros_like(speed)], -1)
    return ball, vel


def regime_ball(env: "TaskContext", n: int, frames: torch.Tensor, half_width: float, speed, incoming_half_angle_deg: float,
                arrival_jitter_s: float, arrival_s: float | None = None):
    """A launched ball (paper "Setup and metrics"; Stage 3's training ball): aimed at a random point of a
    square of +-``half_width`` around the nominal ball, launched at U(speed) from within +-incoming_half_angle of -x, arriving
    ``arrival_s`` after the episode start (None: at the reference's strike time from ``frames``), +- jitter.
    A zero speed gives the free kick's stationary ball at the aim point."""
    aim = env.ball.nominal.repeat(n, 1)
    aim[:, :2] += sym(env, (n, 2), half_width)
    v = uniform(env, (n,), speed[0], speed[1])
    heading = math.pi + sym(env, (n,), math.radians(incoming_half_angle_deg))
    direction = torch.stack([torch.cos(heading), torch.sin(heading), torch.zeros_like(heading)], -1)
    strike = max(env.motion.strike_frame, 0)
    if arrival_s is None:
        t_arrive = (strike - frames).clamp(min=0).float() * env.step_dt
    else:
        t_arrive = torch.full((n,), float(arrival_s), device=env.device)
    t_arrive = t_arrive + sym(env, (n,), arrival_jitter_s)
    ball = aim - direction * (v * t_arrive.clamp(min=0.0))[:, None]
    ball[:, 2] = env.ball.radius
    return ball, direction * v[:, None]


def goal_area_target(env: "TaskContext", n: int) -> torch.Tensor:
    """Uniform on the goal plane's target area (scene.target_area: width along y centred on 0, height from 0)."""
    width, height = env.target_area
    return torch.stack([torch.full((n,), env.goal_plane_x, device=env.device), sym(env, (n,), width / 2),
                        uniform(env, (n,), 0.0, height)], dim=-1)


# -- reset randomizations (per episode) ------------------------------------------------------------------------------

def restitution_to_dampratio(e: torch.Tensor) -> torch.Tensor:
    """MuJoCo has no restitution: a spring-damper contact with damping ratio z bounces with
    e = exp(-z pi / sqrt(1 - z^2)), so z = -ln e / sqrt(pi^2 + ln^2 e) (e -> 0 gives critical damping)."""
    ln = torch.log(e.clamp(min=1e-30))
    return torch.where(e > 0, (-ln / torch.sqrt(math.pi**2 + ln**2)).clamp(max=1.0), 1.0)


def nominal(env: "TaskContext", field: str, index) -> torch.Tensor:
    """The compiled model's ``field[index]`` as float32 on the env device (what a randomization varies around),
    converted once per field and index."""
    cache = env.scene.__dict__.setdefault("_nominal_cache", {})
    key = (field, tuple(index) if isinstance(index, list) else index, env.device)
    if key not in cache:
        cache[key] = torch.as_tensor(getattr(env.scene.model, field)[index], dtype=torch.float32, device=env.device)
    return cache[key]


def randomize_robot_contact(env: "TaskContext", ids: torch.Tensor, static_friction, dynamic_friction,
                            restitution) -> None:
    """Robot geoms' friction and bounce. MuJoCo has one sliding coefficient: the dynamic draw, kept <= the
    static one (PhysX's consistent materials); restitution becomes the contact's damping ratio."""
    n, geoms = ids.numel(), env.scene.robot_geoms
    static = uniform(env, (n, 1), *static_friction)
    mu = torch.minimum(uniform(env, (n, 1), *dynamic_friction), static)
    friction = nominal(env, "geom_friction", geoms).repeat(n, 1, 1)
    friction[:, :, 0] = mu
    env.backend.set_model_field("geom_friction", ids, friction, index=geoms)
    solref = nominal(env, "geom_solref", geoms).repeat(n, 1, 1)
    solref[:, :, 1] = restitution_to_dampratio(uniform(env, (n, 1), *restitution))
    env.backend.set_model_field("geom_solref", ids, solref, index=geoms)


def randomize_torso_com(env: "TaskContext", ids: torch.Tensor, offset) -> None:
    """Torso (anchor body) centre of mass moved by U(+-offset) in its body frame."""
    torso = env.scene.body_id(env.layout.anchor_body)
    ipos = nominal(env, "body_ipos", torso)
    env.backend.set_model_field("body_ipos", ids, ipos + sym(env, (ids.numel(), 3), offset), index=torso)


def randomize_joint_default_offset(env: "TaskContext", ids: torch.Tensor, bound: float) -> None:
    """Joint default offsets (an encoder bias the policy must tolerate)."""
    env.encoder_bias[ids] = sym(env, (ids.numel(), env.num_actions), bound)


def randomize_actuator_delay(env: "TaskContext", ids: torch.Tensor, steps) -> None:
    """The command reaches the actuators U{steps} control steps late."""
    env.delay[ids] = env.random.randint(steps[0], steps[1] + 1, (ids.numel(),))


def max_delay_steps(dr_reset: dict) -> int:
    """The longest command delay the reset table can draw (sizes the command history)."""
    delays = [t.params["steps"][1] for k, t in dr_reset.items()
              if (t.fn or k) == randomize_actuator_delay.__name__]
    return int(max(delays, default=0))


# -- interval randomizations -----------------------------------------------------------------------------------------

def push_robot(env: "TaskContext", due: torch.Tensor, lin_vel, ang_vel) -> None:
    """Random base pushes: root velocity += U(ranges) (world linear, body angular) where ``due``."""
    n = env.num_envs
    delta = torch.cat([sym(env, (n, 3), lin_vel, due), sym(env, (n, 3), ang_vel, due)], dim=-1) * due[:, None]
    qvel = env.backend.qvel.clone()  # the backend's precision: worlds not due are written back unchanged
    qvel[:, 0:6] += delta.to(qvel)
    env.backend.set_qvel(env.all_ids, qvel)
