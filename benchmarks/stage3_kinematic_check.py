"""Stage-3 interface check without a policy: replay the reference kick kinematically while the heuristic planner
watches an incoming ball, and report where the kick foot meets it.

The robot is set to the (robot-placed) reference every control step, joints and root with their velocities, so
the physics only moves the ball and resolves the foot-ball contact. The ball rolls in from the robot's right at
``speed`` m/s along a line through the motion's strike point (placed at the planner's trigger). The planner
(evaluation: entry exactly at tau_kick) must trigger on it, and the kick foot must meet the ball inside the kick
window: after the trigger, before the reference is ``window`` frames past its strike.

    python benchmarks/stage3_kinematic_check.py [--speed 2.0] [--start-y -2.5] [--motion synth_kick]
"""

from __future__ import annotations

import argparse
import json
import sys

import torch


def pose_on_reference(env, ball_pos=None, ball_vel=None) -> None:
    """Set every world's robot to the (robot-placed) reference at env.frame, joints and root with their velocities;
    the ball is kept as the physics left it, or set to ``ball_pos``/``ball_vel``."""
    from robonaldo.core.rotations import quat_apply_inverse

    ref, r, ball_q, ball_v = env.ref, env.root_idx, env._ball_q, env._ball_v
    quat = ref.body_quat_w[:, r]
    q = env.backend.qpos.to(torch.float32).clone()
    v = env.backend.qvel.to(torch.float32).clone()
    q[:, 0:3], q[:, 3:7], q[:, 7:7 + env.num_actions] = ref.body_pos_w[:, r], quat, ref.joint_pos
    v[:, 0:3] = ref.body_lin_vel_w[:, r]
    v[:, 3:6] = quat_apply_inverse(quat, ref.body_ang_vel_w[:, r])
    v[:, 6:6 + env.num_actions] = ref.joint_vel
    if ball_pos is not None:
        q[:, ball_q[0]:ball_q[1]], q[:, ball_q[1]:ball_q[1] + 4] = ball_pos, torch.tensor([1.0, 0, 0, 0])
        v[:, ball_v[0]:ball_v[1]], v[:, ball_v[1]:ball_v[1] + 3] = ball_vel, 0.0
    env.backend.reset(env.all_ids, q, v)
    env._read_state()


def reference_action(env):
    """The action whose PD targets are the reference's joints at env.frame."""
    return (env.ref.joint_pos - env.default_joint_pos) / env.action_scale


def kinematic_check(speed: float = 2.0, start_y: float = -2.5, motion: str = "synth_kick", steps: int = 200,
                    frames_out: list | None = None, overrides: tuple = ()) -> dict:
    from robonaldo.cli.compose import compose_config
    from robonaldo.task.env import SoccerEnv
    from robonaldo.task.modes import KICK, MODE_NAMES, STAB
    from robonaldo.core.rotations import quat_apply, quat_conj, quat_mul, yaw_quat

    cfg = compose_config(["stage=3", "dr=none", "regime=free_kick", f"motion={motion}", "env.num_envs=1",
                          *overrides])
    env = SoccerEnv(cfg, evaluation=True)
    lib, p, modes = env.motion, cfg.stage.planner, env.modes

    # where the strike point will be: the nominal ball relative to the reference anchor at tau_kick, placed on
    # the robot's anchor now (the robot stands still while the ball comes)
    pose_on_reference(env)
    env._plan()
    pose_on_reference(env)
    a_pos, a_quat = lib.anchor_pos_w(torch.tensor([p.tau_kick])), lib.anchor_quat_w(torch.tensor([p.tau_kick]))
    dq = yaw_quat(quat_mul(env.robot.anchor_quat_w, quat_conj(a_quat)))
    strike_point = env.robot.anchor_pos_w + quat_apply(dq, lib.ball_nominal[None] - a_pos)
    strike_point[:, 2] = env.ball.radius
    ball0 = strike_point.clone()
    ball0[:, 1] = start_y + strike_point[:, 1]
    pose_on_reference(env, ball0, torch.tensor([[0.0, speed, 0.0]]))
    env._plan()

    kick_foot = env.robot.kick_idx
    trigger_step = contact_step = contact_frame = contact_mode = None
    min_gap, min_gap_step, stab_steps = float("inf"), None, 0
    for step in range(steps):
        mode, frame = int(modes.mode[0]), int(env.frame[0])
        if frames_out is not None:
            frames_out.append({"step": step, "mode": MODE_NAMES[mode], "frame": frame,
                               "ball_speed": float(env.ball.vel[0].norm())})
        env.step(reference_action(env))
        if trigger_step is None and int(modes.trigger_step[0]) >= 0:
            trigger_step = int(modes.trigger_step[0])
        gap = float((env.robot.body_pos_w[0, kick_foot] - env.ball.pos[0]).norm()) - env.ball.radius
        if gap < min_gap:
            min_gap, min_gap_step = gap, step
        if frames_out is not None:
            frames_out[-1].update(qpos=env.backend.qpos[0, :7 + env.num_actions].double().numpy().copy(),
                                  ball=env.ball.pos[0].double().numpy().copy())
        if contact_step is None and bool(env.soccer.contacted[0]):
            contact_step, contact_frame, contact_mode = step, frame, MODE_NAMES[mode]
        if contact_step is not None:
            if int(modes.mode[0]) != STAB:
                break  # stabilization over: the clock was reset to locomotion
            stab_steps += 1
        pose_on_reference(env)  # back onto the reference, the ball as the physics left it
    strike = lib.strike_frame
    window = (p.tau_kick, strike + p.window)
    ok = (trigger_step is not None and contact_step is not None and window[0] <= contact_frame <= window[1]
          and contact_mode == MODE_NAMES[KICK])
    out = {"motion": motion, "ball_speed": speed, "trigger_step": trigger_step, "contact_step": contact_step,
           "contact_frame": contact_frame, "kick_window_frames": list(window), "stabilization_steps": stab_steps,
           "min_foot_ball_gap_m": min_gap, "min_gap_step": min_gap_step,
           "ball_speed_after": float(env.ball.vel[0].norm()), "ok": bool(ok)}
    env.close()
    return out


def filmstrip(frames: list, out_path, count: int = 8) -> None:
    """A labelled filmstrip PNG of the episode's modes: the start, the approach, the trigger, the kick, the
    contact, the stabilization and the return to locomotion."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from robonaldo.core.config import default_robot, default_scene
    from robonaldo.cli.compose import compose_config
    from robonaldo.motion.inspect import render_states

    steps = [f["step"] for f in frames]
    trig = next(i for i, f in enumerate(frames) if f["mode"] != "locomotion")
    contact = next((i for i, f in enumerate(frames) if f["ball_speed"] > 4.0), len(frames) - 1)
    picks = sorted({0, trig // 2, trig - 1, trig + (contact - trig) // 2, contact - 1, contact + 2,
                    (contact + len(frames)) // 2, len(frames) - 1})[:count]
    picks = [min(max(i, 0), len(frames) - 1) for i in picks]
    cfg = compose_config([])
    images = render_states([(frames[i]["qpos"], frames[i]["ball"]) for i in picks], 0.0, default_robot(),
                           default_scene(), cfg.sim)
    fig, axes = plt.subplots(1, len(picks), figsize=(2.6 * len(picks), 3.4))
    for ax, i, img in zip(np.atleast_1d(axes), picks, images):
        f = frames[i]
        ax.imshow(img)
        ax.set_title(f"step {steps[i]} · {f['mode']}\nref frame {f['frame']} · ball {f['ball_speed']:.1f} m/s",
                     fontsize=9)
        ax.axis("off")
    fig.suptitle("Stage-3 interface, kinematic reference replay: the heuristic planner triggers on a ball "
                 "rolling in from the right", fontsize=10)
    fig.tight_layout()
    fig.savefig(out_path, dpi=110)
    plt.close(fig)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--speed", type=float, default=2.0)
    ap.add_argument("--start-y", type=float, default=-2.5)
    ap.add_argument("--motion", default="synth_kick")
    ap.add_argument("--film", default=None, help="also write a labelled filmstrip PNG here")
    a = ap.parse_args(argv)
    frames: list = []
    out = kinematic_check(a.speed, a.start_y, a.motion, frames_out=frames)
    print(json.dumps(out, indent=2))
    if a.film:
        filmstrip(frames, a.film)
        print(f"filmstrip: {a.film}")
    return 0 if out["ok"] else 1


if __name__ == "__main__":
    sys.exit(main())
