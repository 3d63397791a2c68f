"""``robonaldo play``: watch a policy. Evaluation episodes of a checkpoint (as ``robonaldo eval`` runs them: its
regime, the deterministic policy, Stage 3's high-level controller), rendered offscreen into a video with the
ball, its trail and the target, or shown in MuJoCo's passive viewer; the episodes' metrics are printed and written
to ``play.json``.
"""

from __future__ import annotations

import json
import logging
import os
import sys
import time
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np
import torch

from robonaldo.core import jsonio
from robonaldo.core.config import Config
from robonaldo.results.metrics import termination_names

if TYPE_CHECKING:
    from robonaldo.results.evaluation import ConfTerminations


class PlayError(RuntimeError):
    pass


def record_batch(env, policy, seed: int) -> list[tuple[list[dict], dict]]:
    """Each world's first episode after a reseeded reset, in world order: per control step its robot qpos, ball,
    target, mode and reference frame, and its episode record."""
    from robonaldo.task.modes import MODE_NAMES

    obs = env.reset_all(seed)
    nq = 7 + env.num_actions
    snaps: list[dict] = []
    ended: dict[int, tuple[int, dict]] = {}
    while len(ended) < env.num_envs:
        snaps.append({"qpos": env.backend.qpos[:, :nq].double().cpu().numpy().copy(),
                      "ball": env.ball.pos.double().cpu().numpy().copy(),
                      "target": env.target_pos.double().cpu().numpy().copy(),
                      "mode": None if env.modes is None else env.modes.mode.cpu().numpy().copy(),
                      "frame": env.frame.cpu().numpy().copy()})
        obs, _, _, extras = env.step(policy(obs))
        eps = extras.get("episodes")
        for i, w in enumerate([] if eps is None else eps["world"].tolist()):
            if w not in ended:
                rec = {k: v[i:i + 1].cpu().numpy() for k, v in eps.items() if k != "world"}
                rec["ended_by"] = termination_names(rec["ended_by"], list(env.terminations.terms), rec["fell"])
                ended[w] = (len(snaps), rec)
    return [([{"qpos": s["qpos"][w], "ball": s["ball"][w], "target": s["target"][w], "frame": int(s["frame"][w]),
               "mode": None if s["mode"] is None else MODE_NAMES[int(s["mode"][w])]} for s in snaps[:length]], rec)
            for w, (length, rec) in sorted(ended.items())]


# the episode metrics ``play.where`` may ask for: each true of an episode, or not (success, contact, alive)
SELECTABLE = ("success_05", "success_10", "contact", "alive")


def check_where(where: list[str]) -> None:
    unknown = [w for w in where if w not in SELECTABLE]
    if unknown:
        raise PlayError(f"play.where {list(where)}: {', '.join(map(repr, unknown))} is not an episode metric that "
                        f"holds or not; valid: {', '.join(SELECTABLE)}")


def video_frames(steps: list[dict], cfg: Config, only: list[int] | None = None) -> list[np.ndarray]:
    """A rendered frame of each step (of the steps ``only``, when given), with the ball's trail and the target."""
    from robonaldo.sim.render import Marker, Renderer

    p = cfg.play
    frames = []
    with Renderer(cfg.robot, cfg.scene, cfg.sim, tuple(p.size), tuple(p.camera)) as r:
        for i in (range(len(steps)) if only is None else only):
            s = steps[i]
            trail = [Marker(tuple(steps[j]["ball"]), p.trail_radius, (1.0, 0.85, 0.2, 0.6))
                     for j in range(max(0, i - p.trail_steps), i)]
            # look from behind the robot towards its target, so the robot, the ball and the goal stay in view
            look = 0.6 * np.asarray(s["qpos"][:3]) + 0.4 * np.asarray(s["target"])
            frames.append(r.frame(s["qpos"], s["ball"], [look[0], look[1], 0.5], trail, target=s["target"]))
    return frames


# where play.strip_steps count from: the episode's first step, or its first ball contact (offsets such as -8)
STRIP_FROM = ("start", "contact")


def check_strip(p) -> None:
    if p.strip_from not in STRIP_FROM:
        raise PlayError(f"play.strip_from={p.strip_from}: valid: {', '.join(STRIP_FROM)}")
    if p.strip_from == "contact" and not p.strip_steps:
        raise PlayError("play.strip_from=contact counts play.strip_steps from the first ball contact: give the "
                        "offsets, for example 'play.strip_steps=[-26,-8,0,8,24]'")


def strip_steps(length: int, p, contact_step: int = -1) -> list[int]:
    """The control steps of the strip: ``play.strip_steps`` within the episode (from its first ball contact
    ``contact_step`` with ``play.strip_from=contact``), else ``play.strip_count`` evenly spaced from the first to
    the last."""
    if p.strip_from == "contact":
        if contact_step < 0:
            raise PlayError("play.strip_from=contact: the first episode shown never touches the ball; show only "
                            "those that do: 'play.where=[contact]'")
        return [contact_step + s for s in p.strip_steps if 0 <= contact_step + s < length]
    if p.strip_steps:
        return [s for s in p.strip_steps if 0 <= s < length]
    return sorted({int(round(x)) for x in np.linspace(0, length - 1, max(p.strip_count, 1))})


def write_strip(frames: list[np.ndarray], labels: list[str], path: Path) -> Path:
    """The frames side by side, each labelled in its corner, as a PNG (written atomically)."""
    import io

    from PIL import Image, ImageDraw

    h, w = frames[0].shape[:2]
    sheet = Image.new("RGB", (w * len(frames), h))
    for i, (f, label) in enumerate(zip(frames, labels)):
        tile = Image.fromarray(f)
        ImageDraw.Draw(tile).text((6, 4), label, fill=(255, 255, 255))
        sheet.paste(tile, (i * w, 0))
    buf = io.BytesIO()
    sheet.save(buf, format="PNG")
    path.parent.mkdir(parents=True, exist_ok=True)
    return jsonio.write_bytes(path, buf.getvalue())


def check_video_path(path: Path) -> None:
    """Fail before any work on a video that cannot be written."""
    suffix = path.suffix.lower()
    if suffix not in (".mp4", ".gif"):
        raise PlayError(f"--video {path}: write .mp4 or .gif")
    if suffix == ".mp4":
        try:
            import imageio.v3  # noqa: F401
            import imageio_ffmpeg  # noqa: F401 - the encoder
        except ImportError:
            raise PlayError("--video *.mp4 needs the video extra: pip install 'robonaldo[video]' (imageio with its "
                            "ffmpeg); or write a GIF: --video out.gif") from None


def write_video(frames: list[np.ndarray], path: Path, fps: float) -> Path:
    """MP4 through imageio-ffmpeg (the ``video`` extra) or GIF through Pillow; written atomically."""
    import io

    path.parent.mkdir(parents=True, exist_ok=True)
    if path.suffix.lower() == ".gif":
        from PIL import Image

        images = [Image.fromarray(f) for f in frames]
        buf = io.BytesIO()
        images[0].save(buf, format="GIF", save_all=True, append_images=images[1:], duration=1000 / fps, loop=0)
        return jsonio.write_bytes(path, buf.getvalue())
    check_video_path(path)
    import imageio.v3 as iio

    tmp = path.with_name(f".{path.name}.tmp.mp4")
    iio.imwrite(tmp, np.stack(frames), fps=fps, codec="libx264", macro_block_size=1)
    os.replace(tmp, path)
    return path


def has_display() -> bool:
    return sys.platform == "darwin" or bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))


def show_in_viewer(steps: list[dict], cfg: Config, step_dt: float) -> None:
    """Replay the recorded episode in MuJoCo's passive viewer, at the control rate."""
    import mujoco
    import mujoco.viewer

    from robonaldo.sim.scene import build_scene

    scene = build_scene(cfg.robot, cfg.scene, cfg.sim)
    model = scene.model
    data = mujoco.MjData(model)
    with mujoco.viewer.launch_passive(model, data) as viewer:
        for s in steps:
            if not viewer.is_running():
                break
            data.qpos[scene.robot_qpos] = s["qpos"]
            data.qpos[scene.ball_qpos] = [*s["ball"], 1.0, 0.0, 0.0, 0.0]
            mujoco.mj_kinematics(model, data)
            viewer.sync()
            time.sleep(step_dt)


def play(cfg: Config, run_dir: Path, conf_terminations: ConfTerminations) -> dict:
    """Episodes of a checkpoint ended as eval ends them (``conf_terminations``: as ``run_eval``'s), shown."""
    from robonaldo.learn.policy import open_policy
    from robonaldo.results.evaluation import as_evaluated, resolve_checkpoint
    from robonaldo.results.metrics import episode_table, summarize

    p = cfg.play
    if p.viewer and not has_display():
        raise PlayError("--viewer needs a display, and this machine has none (DISPLAY is unset); write a video "
                        "instead: --video out.gif")
    if not p.viewer and p.video is None and p.strip is None:
        raise PlayError("say what to show: --video out.gif|out.mp4 or --strip out.png (offscreen, MUJOCO_GL=egl on a "
                        "headless machine) or --viewer")
    if p.strip is not None and Path(p.strip).suffix.lower() != ".png":
        raise PlayError(f"--strip {p.strip}: write .png")
    check_strip(p)
    if p.video is not None:
        check_video_path(Path(p.video))
    logging.getLogger("OpenGL").setLevel(logging.WARNING)
    ckpt = resolve_checkpoint(cfg, Path(cfg.train.runs_root), newest=True)
    print(f"playing {ckpt} in regime {cfg.regime.name}", flush=True)
    check_where(p.where)
    trained = open_policy(cfg, ckpt, num_envs=p.worlds, adjust=as_evaluated(conf_terminations))
    cfg, env = trained.cfg, trained.env
    where = list(p.where)
    out: dict = {"checkpoint": str(ckpt), "regime": cfg.regime.name, "worlds": p.worlds, "where": where,
                 "terminations": sorted(cfg.termination), "episodes": []}
    all_steps, first, tried, held = [], [], 0, 0
    try:
        policy = trained.inference()
        with torch.inference_mode():
            batch = 0
            while len(out["episodes"]) < p.episodes and (not where or tried < p.max_tries):
                for w, (steps, rec) in enumerate(record_batch(env, policy, cfg.seed + batch)):
                    tried += 1
                    metrics = summarize(episode_table(rec, cfg))
                    if any(not metrics[k] for k in where):
                        continue
                    held += 1
                    if len(out["episodes"]) == p.episodes:   # the rest of the batch is counted, not shown
                        continue
                    e = len(out["episodes"])
                    out["episodes"].append({"seed": cfg.seed + batch, "world": w, "tried": tried, "steps": len(steps),
                                            "contact_step": int(rec["contact_step"][0]), **metrics})
                    print(f"episode {e + 1}/{p.episodes}" + (f" (episode {tried} tried)" if where else "")
                          + f": {len(steps)} steps | " + json.dumps(jsonio.finite_or_none(
                              {k: metrics[k] for k in ("success_05", "success_10", "shot_error", "peak_speed",
                                                       "contact", "alive")})), flush=True)
                    all_steps += steps
                    first = first or steps
                batch += 1
        step_dt = env.step_dt
    finally:
        env.close()
    out["tried"], out["held"] = tried, held
    if where:
        matched = len(out["episodes"])
        print(f"play.where {where}: {held} of the {tried} episodes tried held; showing the first {matched} (the "
              "share that holds is robonaldo eval's to measure)", flush=True)
        if not matched:
            raise PlayError(f"none of the {tried} episodes tried had {' and '.join(where)} (play.max_tries="
                            f"{p.max_tries}); nothing to show. Raise play.max_tries, or drop play.where")
    if p.video is not None:
        video = Path(p.video)
        path = write_video(video_frames(all_steps, cfg), video if video.is_absolute() else Path.cwd() / video,
                           1.0 / step_dt)
        out["video"] = str(path)
        print(f"video: {path} ({len(all_steps)} frames at {1.0 / step_dt:g} fps)")
    if p.strip is not None:
        contact = out["episodes"][0]["contact_step"]
        picked = strip_steps(len(first), p, contact)
        if not picked:
            raise PlayError(f"play.strip_steps {list(p.strip_steps)}" + (f" from the contact at step {contact}"
                            if p.strip_from == "contact" else "") + f": the first episode has steps 0-{len(first) - 1}")
        labels = [f"step {s} (frame {first[s]['frame']}" + (f", contact {s - contact:+d})" if contact >= 0 else ")")
                  for s in picked]
        strip = Path(p.strip)
        path = write_strip(video_frames(first, cfg, picked), labels, strip if strip.is_absolute() else Path.cwd() / strip)
        out["strip"] = {"path": str(path), "steps": picked}
        print(f"strip: {path} (steps {picked} of the first episode)")
    if p.viewer:
        show_in_viewer(all_steps, cfg, step_dt)
    jsonio.write(run_dir / "play.json", out)
    print(f"wrote {run_dir / 'play.json'}")
    return out
