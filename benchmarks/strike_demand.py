"""What the strike asks of the robot, measured.

- Per motion: the kick leg's peak joint speeds in the swing (``--window`` frames around the strike), the position
  actuator's damping torque at those speeds, and the target lead that it needs just to hold them: the PD law
  tau = kp (q* - q) - kd qd (``robonaldo.sim.scene.actuator_params``) gives q* - q = kd qd / kp, in rad and in
  action units (q* = default + action_scale * action).
- Per motion, an actuated replay (``actuated_replay``): the reference's joints as the targets, the root held on the
  reference, with no lead, the damping lead, and the lead that also gives the reference's own joint torques
  (inverse dynamics): the kick-foot speed the actuators reach at the strike, and how far the kick foot falls below
  the reference against stage 1's EEF Delta p_z termination.
- With ``--checkpoint``: how the policy's kick foot follows the reference through the strike, in free-kick
  episodes from frame 0 (the mean over the worlds still alive at each frame, and how many are), and the knee target
  the policy sets against the reference's (its lead) beside the lead that cancels the damping; over the whole
  approach, the anchor's world x against the reference's and the ball's.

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


def kick_leg(joint_names: list[str], kick_foot: str, parts=KICK_LEG) -> dict[str, int]:
    """The kick leg's joints (the kick foot's side) by name, with their index in ``joint_names``."""
    side = kick_foot.split("_")[0]
    return {f"{side}_{p}_joint": joint_names.index(f"{side}_{p}_joint") for p in parts}


def motion_demand(name: str, window: int) -> dict:
    """The kick leg's peak speeds within ``window`` frames of the strike, and the lead each needs."""
    from robonaldo.cli.compose import compose_config
    from robonaldo.motion.paths import load_motion
    from robonaldo.sim.scene import actuator_params

    cfg = compose_config([f"motion={name}"])
    m, act = load_motion(cfg.motion), actuator_params(cfg.robot)
    lo, hi = max(m.strike_frame - window, 0), min(m.strike_frame + window + 1, m.num_frames)
    feet = m.body_names.index(m.kick_foot)
    joints = {}
    for joint, j in kick_leg(m.joint_names, m.kick_foot).items():
        qd = np.abs(m.joint_vel[lo:hi, j])
        peak = float(qd.max())
        lead = float(act.damping[j]) * peak / float(act.stiffness[j])
        joints[joint] = {
            "peak_speed": peak, "peak_frame": lo + int(qd.argmax()), "damping_torque": float(act.damping[j]) * peak,
            "effort": float(act.effort[j]), "lead_rad": lead, "lead_action": lead / float(act.action_scale[j])}
    foot = np.linalg.norm(m.body_lin_vel_w[lo:hi, feet], axis=-1)
    return {"strike_frame": m.strike_frame, "window": [lo, hi - 1], "kick_foot": m.kick_foot,
            "peak_foot_speed": float(foot.max()), "peak_foot_frame": lo + int(foot.argmax()), "joints": joints}


LEADS = ("none", "damping", "inverse")


def actuated_replay(name: str, window: int, lead: str) -> dict:
    """The reference's joint positions as the actuators' targets through the swing, with the root held on the
    reference (a kinematic pelvis: only the joints are simulated, the ball moved away): the best a policy that
    follows the reference could do with these actuators. ``lead`` (``LEADS``): "none"; "damping": the targets lead
    by kd qd_ref / kp, the offset that cancels the damping at the reference's speed; "inverse": by
    (kd qd_ref + tau_ref) / kp, with tau_ref the joint torques of the reference's own motion (``reference_torques``),
    so that the PD law gives them where the robot is on the reference. Returns the kick foot's speed at the
    strike, the kick leg's peak joint speeds, the share of control steps with a kick-leg actuator at its effort
    limit, and how far below the reference the kick foot falls (``eef_margin``) against stage 1's EEF Delta p_z
    termination."""
    if lead not in LEADS:
        raise ValueError(f"lead={lead!r}; valid: {LEADS}")
    import mujoco

    from robonaldo.cli.compose import compose_config
    from robonaldo.core.rotations import quat_apply_inverse
    from robonaldo.motion.paths import load_motion
    from robonaldo.sim.scene import actuator_params, build_scene

    import torch

    cfg = compose_config([f"motion={name}"])
    m = load_motion(cfg.motion)
    scene = build_scene(cfg.robot, cfg.scene, cfg.sim)
    model, data = scene.model, mujoco.MjData(scene.model)
    nj, dec = len(scene.joint_names), cfg.sim.decimation
    kp, kd = -model.actuator_biasprm[:nj, 1], -model.actuator_biasprm[:nj, 2]
    limit = model.actuator_forcerange[:nj, 1]
    root = m.body_names.index(scene.layout.root_body)
    foot = scene.body_id(m.kick_foot)
    leg = list(kick_leg(m.joint_names, m.kick_foot).values())
    lo, hi = max(m.strike_frame - window, 0), min(m.strike_frame + window, m.num_frames - 1)
    bq, bv = scene.ball_qpos, scene.ball_qvel

    def hold_root(f: int, a: float) -> None:
        f1 = min(f + 1, m.num_frames - 1)
        data.qpos[0:3] = (1 - a) * m.body_pos_w[f, root] + a * m.body_pos_w[f1, root]
        q = m.body_quat_w[f, root] if a < 0.5 else m.body_quat_w[f1, root]
        data.qpos[3:7] = q
        data.qvel[0:3] = m.body_lin_vel_w[f, root]
        data.qvel[3:6] = quat_apply_inverse(torch.as_tensor(q, dtype=torch.float64)[None],
                                            torch.as_tensor(m.body_ang_vel_w[f, root])[None])[0].numpy()
        data.qpos[bq.start:bq.start + 3] = (50.0, 0.0, 1.0)   # the ball out of the way
        data.qvel[bv.start:bv.stop] = 0.0

    data.qpos[7:7 + nj], data.qvel[6:6 + nj] = m.joint_pos[lo], m.joint_vel[lo]
    hold_root(lo, 0.0)
    mujoco.mj_forward(model, data)
    speeds, saturated, qd_peak, err, foot_dz = {}, 0, np.zeros(len(leg)), [], {}
    kick_body = m.body_names.index(m.kick_foot)
    vel = np.zeros(6)
    tau = reference_torques(model, m, root, nj, cfg.sim.decimation * model.opt.timestep) if lead == "inverse" else None
    for f in range(lo, hi):
        if tau is None:
            offset = 0.0 if lead == "none" else kd * m.joint_vel[f + 1]
            data.ctrl[:nj] = m.joint_pos[f + 1] + offset / kp
        else:   # the interval's midpoint: its position, and the torque the reference needs there
            mid = lambda x: 0.5 * (x[f] + x[f + 1])
            data.ctrl[:nj] = mid(m.joint_pos) + (kd * mid(m.joint_vel) + mid(tau)) / kp
        for sub in range(dec):
            hold_root(f, sub / dec)
            mujoco.mj_step(model, data)
        mujoco.mj_objectVelocity(model, data, mujoco.mjtObj.mjOBJ_BODY, foot, vel, 0)
        speeds[f + 1] = float(np.linalg.norm(vel[3:]))
        saturated += bool((np.abs(data.actuator_force[leg]) >= limit[leg] - 1e-6).any())
        qd_peak = np.maximum(qd_peak, np.abs(data.qvel[6 + np.array(leg)]))
        err.append(float(np.abs(data.qpos[7 + np.array(leg)] - m.joint_pos[f + 1, leg]).max()))
        foot_dz[f + 1] = float(m.body_pos_w[f + 1, kick_body, 2] - data.xpos[foot, 2])
    ref_speed = float(np.linalg.norm(m.body_lin_vel_w[m.strike_frame, kick_body]))
    if tau is None:
        torque = {}
    else:   # the lead in action units (q* = default + action_scale * action)
        scale = actuator_params(cfg.robot).action_scale[leg]
        need = np.abs(kd[leg] * m.joint_vel[lo:hi + 1, leg] + tau[lo:hi + 1, leg]) / kp[leg] / scale
        torque = {"reference_torque_share": float((np.abs(tau[lo:hi + 1, leg]) / limit[leg]).max()),
                  "lead_action_peak": float(need.max())}
    return {"lead": lead, **torque, "foot_speed_at_strike": speeds.get(m.strike_frame),
            "reference_foot_speed": ref_speed,
            "peak_foot_speed": max(speeds.values()), "kick_leg_saturated_share": saturated / max(hi - lo, 1),
            "max_joint_error": max(err), "peak_joint_speed": {m.joint_names[j]: float(v) for j, v in zip(leg, qd_peak)},
            **eef_margin(foot_dz, cfg.stage.eef_dz_termination)}


def reference_torques(model, m, root: int, nj: int, dt: float) -> np.ndarray:
    """[F, nj] the joint torques of the reference's own motion (``mujoco.mj_inverse``, contacts off: the kick leg
    swings in the air): its joint and root positions and velocities, accelerations by central differences."""
    import mujoco

    from robonaldo.core.rotations import quat_apply_inverse

    import torch

    quat = torch.as_tensor(m.body_quat_w[:, root], dtype=torch.float64)
    ang_b = quat_apply_inverse(quat, torch.as_tensor(m.body_ang_vel_w[:, root], dtype=torch.float64)).numpy()
    qvel = np.concatenate([m.body_lin_vel_w[:, root], ang_b, m.joint_vel], axis=1)
    qacc = np.gradient(qvel, dt, axis=0)
    data = mujoco.MjData(model)
    saved = model.opt.disableflags
    model.opt.disableflags |= mujoco.mjtDisableBit.mjDSBL_CONTACT
    out = np.zeros((m.num_frames, nj))
    try:
        for f in range(m.num_frames):
            data.qpos[:] = model.qpos0
            data.qvel[:], data.qacc[:] = 0.0, 0.0
            data.qpos[0:3], data.qpos[3:7], data.qpos[7:7 + nj] = m.body_pos_w[f, root], m.body_quat_w[f, root], \
                m.joint_pos[f]
            data.qvel[:6 + nj], data.qacc[:6 + nj] = qvel[f], qacc[f]
            mujoco.mj_inverse(model, data)
            out[f] = data.qfrc_inverse[6:6 + nj]
    finally:
        model.opt.disableflags = saved
    return out


def eef_margin(foot_dz: dict[int, float], threshold: float) -> dict:
    """The kick foot's height against the reference's (z_ref - z, m; > 0: below) at its worst frame, and the frames
    on which it passes ``threshold``, the EEF Delta p_z termination of the config's stage."""
    worst = max(foot_dz, key=lambda f: abs(foot_dz[f]))
    return {"kick_foot_dz_worst": foot_dz[worst], "kick_foot_dz_worst_frame": worst, "eef_threshold": threshold,
            "frames_over_eef_threshold": [f for f, dz in sorted(foot_dz.items()) if abs(dz) > threshold]}


def policy_swing(checkpoint: str, num_envs: int, frames: tuple[int, int],
                 experiment: str = "stage1_free_kick", terminations: str = "checkpoint") -> dict:
    """Per reference frame up to ``frames[1]`` (the frame the robot's state after a step corresponds to), averaged
    over the worlds alive: the anchor's world x, the policy's against the reference's (the approach), and in
    ``frames`` the kick foot's x and z against the reference placed on the robot, its speed, and the knee target's
    lead; with the count of worlds alive. Free kicks of ``experiment``, ended as its evaluation ends them
    (``eval.terminations=terminations``: the checkpoint's or conf/'s)."""
    import torch

    from robonaldo.cli.compose import compose_config
    from robonaldo.learn.policy import open_policy
    from robonaldo.lineage import runs
    from robonaldo.results.evaluation import alive_rule_config

    cfg = compose_config([f"experiment={experiment}", f"eval.terminations={terminations}"])
    ckpt = runs.resolve_reference(checkpoint, Path(cfg.train.runs_root), cfg.train.models_root)["checkpoint"] \
        if checkpoint.startswith(runs.SHIPPED) else Path(checkpoint)
    conf_terms = dict(cfg.termination)
    tp = open_policy(cfg, Path(ckpt), num_envs=num_envs, adjust=lambda c: alive_rule_config(c, conf_terms))
    env, act = tp.env, tp.inference()
    k = env.robot.kick_idx
    knee = next(iter(kick_leg(env.scene.joint_names, env.layout.kick_foot, ("knee",)).values()))
    out = {k_: [] for k_ in ("frame", "alive", "anchor_x", "anchor_x_ref", "ball_x", "x", "x_ref", "z", "z_ref",
                             "speed", "speed_ref", "knee_lead", "knee_lead_needed")}
    kp, kd = env.kp[knee].item(), env.kd[knee].item()
    try:
        obs = env.reset_all(tp.cfg.seed)
        alive = torch.ones(num_envs, dtype=torch.bool)
        while alive.any() and int(env.frame[alive].max()) < frames[1]:
            with torch.no_grad():
                obs, _, dones, _ = env.step(act(obs))
            ctrl = env.ctrl   # the step's targets (the newest ones, where a world reset in it)
            alive &= ~dones
            if not alive.any():
                break
            ref, rob, f = env.ref, env.robot, env.frame[alive]   # the episode's frames advance together
            out["frame"].append(int(f[0]))
            out["alive"].append(int(alive.sum()))
            for key, src in (("anchor_x", rob.anchor_pos_w[:, 0]), ("anchor_x_ref", ref.anchor_pos_w[:, 0]),
                             ("ball_x", env.ball.pos[:, 0]), ("x", rob.body_pos_w[:, k, 0]),
                             ("x_ref", ref.body_pos_rel_w[:, k, 0]), ("z", rob.body_pos_w[:, k, 2]),
                             ("z_ref", ref.body_pos_rel_w[:, k, 2]), ("speed", rob.body_lin_vel_w[:, k].norm(dim=-1)),
                             ("speed_ref", ref.body_lin_vel_w[:, k].norm(dim=-1))):
                out[key].append(float(src[alive].mean()))
            out["knee_lead"].append(float((ctrl[alive, knee] - env.motion.joint_pos(f)[:, knee]).mean()))
            out["knee_lead_needed"].append(float((kd / kp * env.motion.joint_vel(f)[:, knee]).mean()))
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
    for name in args.motions:
        result["motions"][name]["replay"] = [actuated_replay(name, args.window, lead) for lead in LEADS]
    first = result["motions"][args.motions[0]]
    if args.checkpoint:
        result["policy"] = policy_swing(args.checkpoint, args.num_envs, tuple(first["window"]))
    args.out.mkdir(parents=True, exist_ok=True)
    fig, ax = plt.subplots(1, 4 if args.checkpoint else 1, figsize=(25 if args.checkpoint else 7, 4.2), squeeze=False)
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
    top = max(v["lead_action"] for d in result["motions"].values() for v in d["joints"].values())
    ax[0].set_ylim(0, 2.3 * top)   # room for the legend above the bars
    for i, name in enumerate(args.motions):   # the actuated replays' foot at the strike and its worst height
        plain, led, inv = result["motions"][name]["replay"]
        ax[0].plot([], [], " ", label=f"{name} replayed, lead none / damping / torque: foot at the strike "
                                      + " / ".join(f"{r['foot_speed_at_strike']:.1f}" for r in (plain, led, inv))
                                      + " m/s,")
        ax[0].plot([], [], " ", label="    kick foot below the reference at worst "
                                      + " / ".join(f"{r['kick_foot_dz_worst']:+.2f}" for r in (plain, led, inv))
                                      + f" m (termination {plain['eef_threshold']:g})")
    ax[0].legend(fontsize=7)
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
        ax[2].plot(p["frame"], p["knee_lead"], "g-", label="the policy's knee target - reference")
        ax[2].plot(p["frame"], p["knee_lead_needed"], "g--", label="the lead that cancels the damping (kd qd_ref / kp)")
        ax[2].axhline(0.0, color="0.6", lw=0.6)
        ax[2].axvline(first["strike_frame"], color="k", ls=":")
        ax[2].set_xlabel("reference frame")
        ax[2].set_ylabel("rad")
        ax[2].set_title("the kick knee's target lead")
        ax[2].legend(fontsize=7)
        for a in ax[1:3]:
            a.set_xlim(*first["window"])
        ax[3].plot(p["frame"], p["anchor_x"], "m-", label="anchor (torso) x: policy")
        ax[3].plot(p["frame"], p["anchor_x_ref"], "m--", label="anchor x: reference")
        ax[3].plot(p["frame"], p["ball_x"], color="0.3", ls=":", label="ball x")
        ax[3].axvline(first["strike_frame"], color="k", ls=":")
        ax[3].set_xlabel("reference frame")
        ax[3].set_ylabel("m (world)")
        ax[3].set_title("the approach: where the robot is against the reference")
        ax[3].legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(args.out / "strike_demand.png", dpi=110)
    jsonio.write(args.out / "strike_demand.json", result)
    for name, d in result["motions"].items():
        for r in d["replay"]:
            print(f"{name}: actuated replay, root held, target lead {r['lead']}: "
                  f"kick foot {r['foot_speed_at_strike']:.2f} m/s at the strike (reference {r['reference_foot_speed']:.2f}), "
                  f"kick leg at its effort limit {100 * r['kick_leg_saturated_share']:.0f} % of steps, "
                  f"max joint error {r['max_joint_error']:.2f} rad, kick foot below the reference at worst "
                  f"{r['kick_foot_dz_worst']:+.2f} m (frame {r['kick_foot_dz_worst_frame']}; over the termination's "
                  f"{r['eef_threshold']:g} m on {len(r['frames_over_eef_threshold'])} frames)"
                  + (f", torque {100 * r['reference_torque_share']:.0f} % of the limit, lead up to "
                     f"{r['lead_action_peak']:.1f} action units" if "lead_action_peak" in r else ""))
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
