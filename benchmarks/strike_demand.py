"""What the strike asks of the robot, measured.

- Per motion: the kick leg's peak joint speeds in the swing (``--window`` frames around the strike), the position
  actuator's damping torque at those speeds, and the target lead that it needs just to hold them: the PD law
  tau = kp (q* - q) - kd qd (``robonaldo.sim.scene.actuator_params``) gives q* - q = kd qd / kp, in rad and in
  action units (q* = default + action_scale * action).
- With ``--checkpoint``: how the policy's kick foot follows the reference through the strike, in free-kick
  episodes from frame 0 (the mean over the worlds still alive at each frame, and how many are).

    python benchmarks/strike_demand.py --motions synth_kick right_kick --checkpoint models:stage1 --out docs/strike_demand

Writes strike_demand.json and strike_demand.png. Not a CI test (a test runs it on a tiny checkpoint).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from robonaldo.core import jsonio

KICK_LEG = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")


def motion_demand(name: str, window: int) -> dict:
    """The kick leg's peak speeds within ``window`` frames of the strike, and the lead each needs."""
    from robonaldo.cli.compose import compose_config
    from robonaldo.motion.paths import load_motion
    from robonaldo.sim.scene import actuator_params

    cfg = compose_config([f"motion={name}"])
    m, act = load_motion(cfg.motion), actuator_params(cfg.robot)
    side = m.kick_foot.split("_")[0]
    lo, hi = max(m.strike_frame - window, 0), min(m.strike_frame + window + 1, m.num_frames)
    feet = m.body_names.index(m.kick_foot)
    joints = {}
    for part in KICK_LEG:
        j = m.joint_names.index(f"{side}_{part}_joint")
        qd = np.abs(m.joint_vel[lo:hi, j])
        peak = float(qd.max())
        lead = float(act.damping[j]) * peak / float(act.stiffness[j])
        joints[f"{side}_{part}_joint"] = {
            "peak_speed": peak, "peak_frame": lo + int(qd.argmax()), "damping_torque": float(act.damping[j]) * peak,
            "effort": float(act.effort[j]), "lead_rad": lead, "lead_action": lead / float(act.action_scale[j])}
    foot = np.linalg.norm(m.body_lin_vel_w[lo:hi, feet], axis=-1)
    return {"strike_frame": m.strike_frame, "window": [lo, hi - 1], "kick_foot": m.kick_foot,
            "peak_foot_speed": float(foot.max()), "peak_foot_frame": lo + int(foot.argmax()), "joints": joints}


def policy_swing(checkpoint: str, num_envs: int, frames: tuple[int, int]) -> dict:
    """Per frame in ``frames``: the kick foot's x and z, the policy's against the reference (placed on the robot),
    averaged over the worlds alive after the step, and their count."""
    import torch

    from robonaldo.cli.compose import compose_config
    from robonaldo.learn.policy import open_policy
    from robonaldo.lineage import runs

    cfg = compose_config(["experiment=stage1_free_kick"])
    ckpt = runs.resolve_reference(checkpoint, Path(cfg.train.runs_root), cfg.train.models_root)["checkpoint"] \
        if checkpoint.startswith(runs.SHIPPED) else Path(checkpoint)
    tp = open_policy(cfg, Path(ckpt), num_envs=num_envs)
    env, act = tp.env, tp.inference()
    k = env.robot.kick_idx
    out = {k_: [] for k_ in ("frame", "alive", "x", "x_ref", "z", "z_ref", "speed", "speed_ref")}
    try:
        obs = env.reset_all(tp.cfg.seed)
        alive = torch.ones(num_envs, dtype=torch.bool)
        while alive.any() and int(env.frame[alive].max()) <= frames[1]:
            frame = env.frame.clone()
            with torch.no_grad():
                obs, _, dones, _ = env.step(act(obs))
            alive &= ~dones
            now = alive & (frame >= frames[0])
            if not now.any():
                continue
            ref, rob = env.ref, env.robot
            out["frame"].append(int(frame[now][0]))
            out["alive"].append(int(now.sum()))
            for key, src in (("x", rob.body_pos_w[:, k, 0]), ("x_ref", ref.body_pos_rel_w[:, k, 0]),
                             ("z", rob.body_pos_w[:, k, 2]), ("z_ref", ref.body_pos_rel_w[:, k, 2]),
                             ("speed", rob.body_lin_vel_w[:, k].norm(dim=-1)),
                             ("speed_ref", ref.body_lin_vel_w[:, k].norm(dim=-1))):
                out[key].append(float(src[now].mean()))
    finally:
        tp.close()
    return {"checkpoint": str(ckpt), "num_envs": num_envs, **out}


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--motions", nargs="+", default=["synth_kick"])
    ap.add_argument("--window", type=int, default=25, help="frames either side of the strike")
    ap.add_argument("--checkpoint", default=None, help="a checkpoint path or models:NAME (Stage 1, free kick)")
    ap.add_argument("--num-envs", type=int, default=64)
    ap.add_argument("--out", type=Path, default=Path("outputs/strike_demand"))
    args = ap.parse_args()
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    result = {"motions": {name: motion_demand(name, args.window) for name in args.motions}}
    first = result["motions"][args.motions[0]]
    if args.checkpoint:
        result["policy"] = policy_swing(args.checkpoint, args.num_envs, tuple(first["window"]))
    args.out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 2 if args.checkpoint else 1, figsize=(13 if args.checkpoint else 7, 4.2), squeeze=False)
    ax = ax[0]
    names = list(first["joints"])
    x = np.arange(len(names))
    width = 0.8 / len(args.motions)
    for i, name in enumerate(args.motions):
        d = result["motions"][name]["joints"]
        ax[0].bar(x + i * width, [d[n]["lead_action"] for n in names], width,
                  label=f"{name}: peak foot {result['motions'][name]['peak_foot_speed']:.1f} m/s")
    ax[0].set_xticks(x + 0.4 - width / 2, [n.split("_", 1)[1].removesuffix("_joint") for n in names], rotation=20)
    ax[0].set_ylabel("target lead to hold the peak speed (action units)")
    ax[0].set_title("what the swing asks of the kick leg's PD actuators")
    ax[0].legend(fontsize=8)
    if args.checkpoint:
        p = result["policy"]
        ax[1].plot(p["frame"], p["x"], "b-", label="kick foot x: policy")
        ax[1].plot(p["frame"], p["x_ref"], "b--", label="x: reference")
        ax[1].plot(p["frame"], p["z"], "r-", label="kick foot z: policy")
        ax[1].plot(p["frame"], p["z_ref"], "r--", label="z: reference")
        ax[1].axvline(first["strike_frame"], color="k", ls=":", label=f"strike frame {first['strike_frame']}")
        ax[1].set_xlabel("reference frame")
        ax[1].set_ylabel("m (world)")
        tw = ax[1].twinx()
        tw.plot(p["frame"], p["alive"], color="0.5", lw=0.8)
        tw.set_ylabel(f"worlds alive (of {p['num_envs']})", color="0.5")
        ax[1].set_title(f"the policy's kick foot through the strike ({Path(p['checkpoint']).name})")
        ax[1].legend(fontsize=7, loc="upper left")
    fig.tight_layout()
    fig.savefig(args.out / "strike_demand.png", dpi=110)
    jsonio.write(args.out / "strike_demand.json", result)
    for name, d in result["motions"].items():
        print(name, f"peak foot {d['peak_foot_speed']:.2f} m/s at frame {d['peak_foot_frame']};",
              ", ".join(f"{j.split('_', 1)[1].removesuffix('_joint')} {v['peak_speed']:.1f} rad/s "
                        f"(lead {v['lead_action']:.1f})" for j, v in d["joints"].items()))
    if args.checkpoint:
        p = result["policy"]
        at = p["frame"].index(first["strike_frame"]) if first["strike_frame"] in p["frame"] else None
        if at is not None:
            print(json.dumps({k: (round(v[at], 3) if isinstance(v[at], float) else v[at])
                              for k, v in p.items() if isinstance(v, list)}))


if __name__ == "__main__":
    main()
