"""``robonaldo sim2sim``: the paper's hardware protocol in simulation (Sec. "Experimental Results", Table
"Real-world shooting results"), with an exported policy run through the deploy loop (``robonaldo.deploy.loop``).

Free-kick trials from 3 m at left, centre and right targets (the ball placed by hand at the strike spot), and
moving-ball trials (a pass from ``pass_distance_m`` at ``pass_speed_mps``, released when the policy starts, to a
random target); perception on or off (``deploy.perception.enabled``). A trial is scored with the evaluator's
metrics (``robonaldo.task.soccer_state`` and ``metrics.episode_table``, from the simulator's truth), written as the
trials CSV that ``robonaldo report --trials`` reads, summarised in the hardware table's layout
(``report_tables.real_world_rows`` / ``real_world_latex``), and one trial is rendered (``play.video_frames``).
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pandas as pd
import torch

from robonaldo.core import jsonio
from robonaldo.core.config import Config
from robonaldo.core.tex import escape
from robonaldo.deploy.export import DeployError, PolicyFile

CSV_NAME, TABLE_NAME, SUMMARY_NAME = "trials.csv", "hardware_table.tex", "summary.json"


def substeps_of(cfg: Config) -> int:
    n = 1.0 / (cfg.deploy.control_hz * cfg.sim.timestep)
    if abs(n - round(n)) > 1e-6:
        raise DeployError(f"deploy.control_hz {cfg.deploy.control_hz:g} is not a whole number of physics steps of "
                          f"sim.timestep {cfg.sim.timestep:g}")
    return int(round(n))


def check_motion(policy: PolicyFile, cfg: Config):
    """The motion the policy was trained on (the file names it; ``motion=`` must be the same file)."""
    from robonaldo.motion.paths import load_motion, resolve_motion_path

    want = policy.motion
    if cfg.motion.name != want["name"]:
        raise DeployError(f"{policy.path} was trained on motion {want['name']!r}, not {cfg.motion.name!r}; drop the "
                          f"motion override")
    path = resolve_motion_path(cfg.motion)
    if jsonio.sha256_of(path) != want["sha256"]:
        raise DeployError(f"{path} is not the motion file {policy.path} was trained on (sha256 differs)")
    motion = load_motion(cfg.motion)
    if motion.ball_nominal is None or motion.strike_frame < 0:
        raise DeployError(f"motion {want['name']!r} has no strike frame or nominal ball to place the ball at")
    return motion


def trial_plan(cfg: Config) -> list[dict]:
    """The trials in order: free kicks round-robin over the targets (left, centre, right, ...), then moving balls."""
    t = cfg.deploy.trials
    plan = [{"regime": "free_kick", "side": side, "target_y": y}
            for _ in range(t.per_target) for side, y in t.targets_y.items()]
    plan += [{"regime": "moving", "side": "random", "target_y": None} for _ in range(t.moving)]
    for i, p in enumerate(plan):
        p["trial"], p["seed"] = i, t.seed * 100003 + i
    return plan


def run_trial(policy: PolicyFile, cfg: Config, scene, motion, plan: dict, record: bool = False):
    """One trial: stand, policy, (damping); returns its CSV row and, with ``record``, the steps for a video."""
    import mujoco

    from robonaldo.deploy.loop import DeployLoop, SimRobot
    from robonaldo.results.metrics import episode_table
    from robonaldo.sim.scene import reset_qpos
    from robonaldo.task.soccer_state import SoccerState

    t = cfg.deploy.trials
    rng = np.random.default_rng(plan["seed"])
    moving = plan["regime"] == "moving"
    robot = SimRobot(scene, substeps_of(cfg))
    robot.data.qpos[:] = reset_qpos(scene, cfg.robot, cfg.scene)
    mujoco.mj_forward(robot.model, robot.data)
    loop = DeployLoop(policy, cfg, robot, motion, rng, gate=moving)
    r0 = robot.read()
    body0 = loop.bodies(r0, r0.base_pos, r0.imu_quat)
    lead = int(round(cfg.deploy.moving_gate.lead_s * cfg.deploy.control_hz))
    spot = loop.strike_spot(max(motion.strike_frame - lead, 0) if moving else 0, body0)
    spot[2] = cfg.scene.ball_radius
    ball_vel = np.zeros(3)
    if moving:
        heading = math.pi + rng.uniform(-1, 1) * math.radians(t.pass_angle_deg)
        direction = np.array([math.cos(heading), math.sin(heading), 0.0])
        speed = rng.uniform(*t.pass_speed_mps)
        ball = spot - direction * t.pass_distance_m
        ball_vel = direction * speed
        target = np.array([spot[0] + t.kick_distance_m, rng.uniform(*t.moving_target_y), t.target_z])
    else:
        speed = 0.0
        ball = spot + np.array([*rng.uniform(-t.ball_jitter_m, t.ball_jitter_m, 2), 0.0])
        target = np.array([ball[0] + t.kick_distance_m, plan["target_y"], t.target_z])
    bq, bv = scene.ball_qpos, scene.ball_qvel
    robot.data.qpos[bq] = [*ball, 1.0, 0.0, 0.0, 0.0]
    mujoco.mj_forward(robot.model, robot.data)

    dt = 1.0 / cfg.deploy.control_hz
    stand = int(round(cfg.deploy.fsm.stand_s / dt))
    total = stand + int(round(t.duration_s / dt))
    soccer = SoccerState.zeros(1, "cpu")
    fell, steps = False, []
    tgt = torch.as_tensor(target, dtype=torch.float32)[None]
    for k in range(total):
        if moving and k == stand:          # the pass, released when the policy starts
            robot.data.qvel[bv.start:bv.start + 3] = ball_vel
        if record:
            steps.append({"qpos": robot.data.qpos[:7 + robot.nj].copy(), "ball": robot.ball_pos,
                          "target": target.copy(), "mode": loop.state})
        found, force = loop.step(robot.ball_pos, target)
        soccer.update(step=torch.tensor([k + 1]), ball_pos=torch.as_tensor(robot.ball_pos, dtype=torch.float32)[None],
                      ball_vel=torch.as_tensor(robot.ball_vel, dtype=torch.float32)[None], target=tgt,
                      kick_contact_found=torch.tensor([found]), kick_force=torch.tensor([force]),
                      goal_plane_x=float(target[0]), shot_threshold=cfg.eval.success_thresholds[0], burst_steps=0,
                      direction_delay=cfg.eval.direction_delay_steps)
        fell |= bool(robot.data.qpos[2] < t.fall_height_m)
    fell |= loop.state == "damping"
    s = soccer
    rec = {"contacted": s.contacted.numpy(), "min_dist_post": s.min_dist_post.numpy(),
           "min_dist_all": s.min_dist_all.numpy(), "peak_speed": s.peak_speed_any.numpy(),
           "peak_speed_post": s.peak_speed.numpy(), "fell": np.array([fell]), "crossed": s.crossed.numpy(),
           "cross_point": s.cross_point.numpy(), "target": target[None], "direction_cos": s.direction_cos.numpy(),
           "length": np.array([total]), "trigger_step": np.array([-1]), "contact_step": s.contact_step.numpy()}
    row = episode_table(rec, cfg).iloc[0].to_dict()
    row.update({"trial": plan["trial"], "regime": plan["regime"], "side": plan["side"],
                "perception": cfg.deploy.perception.enabled, "pass_speed": speed,
                "ball_invalid_pct": 100.0 * loop.invalid_steps / max(loop.policy_steps, 1),
                "damping": any(st == "damping" for _, st in loop.log), "gate_opened": loop.triggered})
    return row, steps


CSV_FIRST = ["trial", "regime", "side", "target_y", "contact", "alive", "shot_error", "peak_speed_post"]


def run_sim2sim(policy_path: Path, cfg: Config, out: Path, video: Path | None) -> dict:
    """All trials of ``cfg.deploy.trials``: trials CSV, hardware table (LaTeX), summary, one trial's video."""
    from robonaldo.deploy.export import read_policy_file
    from robonaldo.results.report_tables import real_world_latex, real_world_rows
    from robonaldo.sim.scene import build_scene

    policy = read_policy_file(policy_path, cfg.deploy.joint_order)
    if video is not None:
        from robonaldo.deploy.play import check_video_path

        check_video_path(video)
    motion = check_motion(policy, cfg)
    scene = build_scene(cfg.robot, cfg.scene, cfg.sim)
    plan = trial_plan(cfg)
    if not plan:
        raise DeployError("no trials: deploy.trials.per_target and deploy.trials.moving are both 0")
    rows, recorded = [], []
    which = min(cfg.deploy.trials.video_trial, len(plan) - 1)
    for p in plan:
        row, steps = run_trial(policy, cfg, scene, motion, p, record=video is not None and p["trial"] == which)
        rows.append(row)
        recorded = steps or recorded
        shot = (f"shot error {row['shot_error']:.2f} m, speed {row['peak_speed_post']:.2f} m/s" if row["contact"]
                else "no contact")
        print(f"trial {p['trial'] + 1}/{len(plan)} {p['regime']} {p['side']}: alive {row['alive']}, {shot}", flush=True)
    df = pd.DataFrame(rows)
    df["source"] = "sim2sim"   # simulated trials (robonaldo report --trials titles them so)
    df = df[CSV_FIRST + [c for c in df.columns if c not in CSV_FIRST]]
    out.mkdir(parents=True, exist_ok=True)
    jsonio.write_text(out / CSV_NAME, df.to_csv(index=False))
    free, moving = df[df.regime == "free_kick"], df[df.regime == "moving"]
    rw = real_world_rows(free if len(free) else None, moving if len(moving) else None, cfg.report.launch_speed,
                         cfg.scene.target_area[0])
    source = (f"sim-to-sim, {policy.path.name} ({policy.order} order) through the deploy loop, perception "
              f"{'on' if cfg.deploy.perception.enabled else 'off'}")
    tex = real_world_latex(rw, escape(source), "sim2sim")
    jsonio.write_text(out / TABLE_NAME, tex)
    summary = {"policy": str(policy.path), "joint_order": policy.order, "checkpoint": policy.meta.get("checkpoint"),
               "perception": cfg.deploy.perception.enabled, "trials": len(df),
               "table": jsonio.finite_or_none(rw.to_dict(orient="index"))}
    if video is not None and recorded:
        summary.update(write_trial_video(recorded, cfg, video, rows[which], out))
    jsonio.write(out / SUMMARY_NAME, summary)
    return {**summary, "latex": tex, "out": str(out)}


def write_trial_video(steps: list[dict], cfg: Config, video: Path, row: dict, out: Path) -> dict:
    """The trial's video (``play.video_frames`` / ``write_video``) and, in ``out``, a PNG of its contact frame
    (without a contact: the end of the warm-up)."""
    from PIL import Image

    from robonaldo.deploy.play import video_frames, write_video

    frames = video_frames(steps, cfg)
    path = write_video(frames, video, cfg.deploy.control_hz)
    stand = int(round(cfg.deploy.fsm.stand_s * cfg.deploy.control_hz))
    shown = row["contact_step"] if row["contact_step"] >= 0 else stand + cfg.deploy.warmup_steps
    i = int(min(max(shown, 0), len(frames) - 1))
    png = Path(out) / (Path(video).stem + "_frame.png")
    Image.fromarray(frames[i]).save(png)
    return {"video": str(path), "frame": str(png), "video_trial": int(row["trial"]), "frame_step": i}
