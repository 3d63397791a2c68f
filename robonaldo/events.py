"""Resets and domain randomization (paper appendix "Domain randomization"; BeyondMimic RSI)."""

from __future__ import annotations

import math
from typing import TYPE_CHECKING

import torch

from robonaldo.rotations import quat_apply_inverse, quat_from_euler_xyz, quat_mul

if TYPE_CHECKING:
    from robonaldo.env import SoccerEnv


def uniform(gen: torch.Generator, shape, low, high, device="cpu") -> torch.Tensor:
    low = torch.as_tensor(low, dtype=torch.float32, device=device)
    high = torch.as_tensor(high, dtype=torch.float32, device=device)
    return low + (high - low) * torch.rand(shape, generator=gen, device=device)


def sym(gen, shape, bound, device="cpu") -> torch.Tensor:
    b = torch.as_tensor(bound, dtype=torch.float32, device=device)
    return uniform(gen, shape, -b, b, device)


def reference_state(env: "SoccerEnv", ids: torch.Tensor, frames: torch.Tensor):
    """RSI: the reference pelvis pose and joints at ``frames`` plus BeyondMimic's noise."""
    lib, rsi, gen, dev = env.motion, env.cfg.env.rsi, env.gen, env.device
    n = ids.numel()
    pos = lib.body_pos_w(frames)[:, 0].clone()
    quat = lib.body_quat_w(frames)[:, 0]
    pos[:, :2] += sym(gen, (n, 2), rsi.pos_xy, dev)
    pos[:, 2] += sym(gen, (n,), rsi.pos_z, dev)
    rpy = sym(gen, (n, 3), [rsi.roll_pitch, rsi.roll_pitch, rsi.yaw], dev)
    quat = quat_mul(quat_from_euler_xyz(rpy[:, 0], rpy[:, 1], rpy[:, 2]), quat)
    lin = lib.body_lin_vel_w(frames)[:, 0] + sym(gen, (n, 3), rsi.lin_vel, dev)
    ang_w = lib.body_ang_vel_w(frames)[:, 0] + sym(gen, (n, 3), rsi.ang_vel, dev)
    jp = lib.joint_pos(frames) + sym(gen, (n, env.num_actions), rsi.joint_pos, dev)
    jp = torch.maximum(torch.minimum(jp, env.soft_limits[:, 1]), env.soft_limits[:, 0])
    jv = lib.joint_vel(frames)
    qpos = torch.cat([pos, quat, jp], dim=-1)
    qvel = torch.cat([lin, quat_apply_inverse(quat, ang_w), jv], dim=-1)  # free joint: angular in body frame
    return qpos, qvel


def ball_and_target(env: "SoccerEnv", n: int):
    """Ball around the nominal position with the stage's range and speed (Table "Three-stage curriculum");
    target uniform on the goal plane's 8 m x 2 m area."""
    sc, st, gen, dev = env.cfg.scene, env.cfg.stage, env.gen, env.device
    ball = torch.tensor(sc.ball_nominal, dtype=torch.float32, device=dev).repeat(n, 1)
    ball[:, :2] += sym(gen, (n, 2), st.ball_spawn_xy, dev)
    speed = uniform(gen, (n,), 0.0, st.ball_speed_xy, dev)
    heading = uniform(gen, (n,), -math.pi, math.pi, dev)
    vel = torch.stack([speed * torch.cos(heading), speed * torch.sin(heading), torch.zeros_like(speed)], -1)
    width, height = sc.target_area
    target = torch.stack([torch.full((n,), sc.goal_plane_x, device=dev), sym(gen, (n,), width / 2, dev),
                          uniform(gen, (n,), 0.0, height, dev)], dim=-1)
    return ball, vel, target


def regime_ball(env: "SoccerEnv", n: int, start_frames: torch.Tensor):
    """Evaluation ball (paper "Setup and metrics"): free-kick, a stationary ball in a ``ball_square`` square
    around the nominal ball; moving, a ground ball launched at U(ball_speed) toward a random point of that
    square, arriving at the reference's strike time (+- jitter) from within +-incoming_half_angle of -x."""
    sc, rg, gen, dev = env.cfg.scene, env.cfg.regime, env.gen, env.device
    aim = torch.tensor(sc.ball_nominal, dtype=torch.float32, device=dev).repeat(n, 1)
    aim[:, :2] += sym(gen, (n, 2), rg.ball_square / 2, dev)
    speed = uniform(gen, (n,), rg.ball_speed[0], rg.ball_speed[1], dev)
    heading = math.pi + sym(gen, (n,), math.radians(rg.incoming_half_angle_deg), dev)
    direction = torch.stack([torch.cos(heading), torch.sin(heading), torch.zeros_like(heading)], -1)
    strike = env.motion_strike_frame if env.motion_strike_frame >= 0 else 0
    t_arrive = ((strike - start_frames).clamp(min=0).float() * env.step_dt + sym(gen, (n,), rg.arrival_jitter_s, dev))
    ball = aim - direction * (speed * t_arrive.clamp(min=0.0))[:, None]
    ball[:, 2] = sc.ball_radius
    return ball, direction * speed[:, None]


def restitution_to_dampratio(e: torch.Tensor) -> torch.Tensor:
    """MuJoCo has no restitution: a spring-damper contact with damping ratio z bounces with
    e = exp(-z pi / sqrt(1 - z^2)), so z = -ln e / sqrt(pi^2 + ln^2 e) (e -> 0 gives critical damping)."""
    ln = torch.log(e.clamp(min=1e-6))
    return (-ln / torch.sqrt(math.pi**2 + ln**2)).clamp(max=1.0)


def startup_randomization(env: "SoccerEnv") -> None:
    """Per-world model variations, made once: robot friction and restitution, torso CoM offset.
    (The paper samples per episode; rebuilding models at every reset would cost more than the step.)"""
    dr, m, gen, n = env.cfg.dr, env.scene.model, env.gen, env.num_envs
    ids = torch.arange(n)
    robot_geoms = [g for g in range(m.ngeom) if m.geom_bodyid[g] != 0 and m.body_rootid[m.geom_bodyid[g]] ==
                   m.body("pelvis").id]
    fr = m.geom_friction[robot_geoms].copy()
    fric = uniform(gen, (n, 1), *dr.dynamic_friction)
    vals = torch.as_tensor(fr, dtype=torch.float32).repeat(n, 1, 1)
    vals[:, :, 0] = fric
    env.backend.set_model_field("geom_friction", ids, vals, index=robot_geoms)
    solref = torch.as_tensor(m.geom_solref[robot_geoms], dtype=torch.float32).repeat(n, 1, 1)
    solref[:, :, 1] = restitution_to_dampratio(uniform(gen, (n, 1), *dr.restitution))
    env.backend.set_model_field("geom_solref", ids, solref, index=robot_geoms)
    torso = m.body("torso_link").id
    ipos = torch.as_tensor(m.body_ipos[torso], dtype=torch.float32) + sym(gen, (n, 3), dr.torso_com_offset)
    env.backend.set_model_field("body_ipos", ids, ipos, index=torso)


def episode_randomization(env: "SoccerEnv", ids: torch.Tensor) -> None:
    """Per episode: joint default offsets (encoder bias) and the actuator command delay."""
    dr, n = env.cfg.dr, ids.numel()
    env.encoder_bias[ids] = sym(env.gen, (n, env.num_actions), dr.joint_default_offset, env.device)
    lo, hi = dr.actuator_delay_steps
    env.delay[ids] = torch.randint(lo, hi + 1, (n,), generator=env.gen, device=env.device)
    env.push_timer[ids] = uniform(env.gen, (n,), *dr.push_interval_s, env.device)


def push_robots(env: "SoccerEnv") -> None:
    """Random base pushes every 1-3 s: root velocity += U(ranges) (world linear, body angular)."""
    dr = env.cfg.dr
    env.push_timer -= env.step_dt
    due = (env.push_timer <= 0).nonzero().flatten()
    if due.numel() == 0:
        return
    n = due.numel()
    qvel = env.backend.qvel[due].clone()
    qvel[:, 0:3] += sym(env.gen, (n, 3), dr.push_lin_vel).double()
    qvel[:, 3:6] += sym(env.gen, (n, 3), dr.push_ang_vel).double()
    env.backend.set_qvel(due, qvel)
    env.push_timer[due] = uniform(env.gen, (n,), *dr.push_interval_s, env.device)
