"""``robonaldo motion inspect``: the checks of a motion file (``checks``), plots and a rendered filmstrip.

Writes ``<stem>_inspect.png`` (leg joints, foot tracks side and top view, kick-foot speed, CoM support
margin, joint-speed use, and ~8 frames rendered offscreen in the project's soccer scene) and a JSON summary
beside it. The figures come from ``motion.checks``.

Rendering (``robonaldo.sim.render``) needs an OpenGL backend; without one the plots are still written, with a
printed note.
"""

from __future__ import annotations

import json
from pathlib import Path
from typing import Optional

import numpy as np

from robonaldo.motion import checks
from robonaldo.motion.format import Motion
from robonaldo.motion.paths import read_motion
from robonaldo.sim.render import Renderer, RenderUnavailable

FILM_FRAMES = 8
FILM_OFFSETS_S = (0.0, -0.12, 0.14, -0.6, -1.6, 1.0)  # from the strike: strike, backswing, follow-through,
                                                      # plant, run-up, recovery (+ first and last frame)
FILM_SIZE = (400, 320)  # height, width in pixels per frame
CAMERA = (105.0, -10.0, 2.6)  # azimuth (from the start heading), elevation (deg), distance (m): from the
                              # right (kicking) side, a bit in front
LOOK_AHEAD = 0.25             # m: the camera follows a point this far ahead of the pelvis (start heading)
LEG_JOINTS = ("hip_pitch", "hip_roll", "hip_yaw", "knee", "ankle_pitch", "ankle_roll")


def film_frames(motion: Motion, count: int = FILM_FRAMES) -> list[int]:
    """Frames to render: around the strike (run-up, plant, backswing, strike, follow-through, recovery)
    when the strike is known, else evenly spaced."""
    last = motion.num_frames - 1
    s = motion.strike_frame
    if s < 0:
        return [int(round(x)) for x in np.linspace(0, last, count)]
    offsets_s = FILM_OFFSETS_S[:max(count - 2, 1)]
    return sorted({0, last, *(int(np.clip(s + round(o * motion.fps), 0, last)) for o in offsets_s)})


def render_film(motion: Motion, ball_pos, frames: list[int], robot_cfg, scene_cfg, sim_cfg,
                size: tuple[int, int] = FILM_SIZE) -> list[np.ndarray]:
    """RGB images [H, W, 3] of ``frames`` in the soccer scene of ``robot_cfg``/``scene_cfg``/``sim_cfg``, the
    ball at ``ball_pos``, a camera following the pelvis from the right (kicking) side of the start heading."""
    states = [(np.concatenate([motion.body_pos_w[f, 0], motion.body_quat_w[f, 0], motion.joint_pos[f]]), ball_pos)
              for f in frames]
    return render_states(states, checks.start_heading(motion), robot_cfg, scene_cfg, sim_cfg, size)


def render_states(states, heading: float, robot_cfg, scene_cfg, sim_cfg,
                  size: tuple[int, int] = FILM_SIZE) -> list[np.ndarray]:
    """RGB images of robot states ``(qpos [7 + 29], ball position [3])``, the camera following the pelvis from the
    right (kicking) side of ``heading`` (rad)."""
    azimuth, elevation, distance = CAMERA
    ahead = LOOK_AHEAD * np.array([np.cos(heading), np.sin(heading)])
    with Renderer(robot_cfg, scene_cfg, sim_cfg, size, (azimuth + np.degrees(heading), elevation, distance)) as r:
        return [r.frame(qpos, ball, [*(np.asarray(qpos[:2]) + ahead), 0.45]) for qpos, ball in states]


def _events(ax, motion: Motion) -> None:
    if motion.tau_kick >= 0:
        ax.axvline(motion.tau_kick / motion.fps, color="0.4", ls="--", lw=0.8)
    if motion.strike_frame >= 0:
        ax.axvline(motion.strike_frame / motion.fps, color="crimson", lw=0.8)


def start_frame_xy(motion: Motion, points: np.ndarray) -> np.ndarray:
    """World points [..., 2+] -> horizontal coordinates [..., 2] in the robot's start frame (origin at the
    first root position, x along the start heading)."""
    yaw = checks.start_heading(motion)
    d = points[..., :2] - motion.body_pos_w[0, 0, :2]
    c, s = np.cos(yaw), np.sin(yaw)
    return np.stack([c * d[..., 0] + s * d[..., 1], -s * d[..., 0] + c * d[..., 1]], axis=-1)


def plot_motion(motion: Motion, summary: checks.MotionChecks, images: Optional[list[np.ndarray]],
                frames: list[int], out: Path, title: str, ball_radius: float) -> Path:
    """The inspection figure (see the module docstring); positions in the robot's start frame."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    t = np.arange(motion.num_frames) / motion.fps
    fig = plt.figure(figsize=(20, 16), dpi=100)
    grid = fig.add_gridspec(4, 3, height_ratios=[1.05, 1, 1, 1], hspace=0.3, wspace=0.16,
                            left=0.04, right=0.99, top=0.95, bottom=0.04)
    fig.suptitle(title, fontsize=15)
    film = grid[0, :].subgridspec(1, len(frames), wspace=0.02)
    for i, f in enumerate(frames):
        ax = fig.add_subplot(film[0, i])
        if images is not None:
            ax.imshow(images[i])
        else:
            ax.text(0.5, 0.5, "no OpenGL:\nnot rendered", ha="center", va="center", transform=ax.transAxes)
        label = " strike" if f == motion.strike_frame else (" tau_kick" if f == motion.tau_kick else "")
        ax.set_title(f"frame {f}  {f / motion.fps:.2f} s{label}", fontsize=11,
                     color="crimson" if f == motion.strike_frame else "black")
        ax.set_xticks([]), ax.set_yticks([])

    colors = plt.cm.tab10.colors
    for col, side in enumerate(("left", "right")):
        ax = fig.add_subplot(grid[1, col])
        for k, j in enumerate(LEG_JOINTS):
            ax.plot(t, motion.joint_pos[:, motion.joint_names.index(f"{side}_{j}_joint")], color=colors[k], label=j)
        _events(ax, motion)
        lo, hi = ax.get_ylim()
        ax.set_ylim(lo, hi + 0.3 * (hi - lo))  # room for the legend
        ax.set_title(f"{side} leg joints (rad)"), ax.set_xlabel("time (s)")
        ax.legend(fontsize=9, ncol=6, loc="upper center", columnspacing=1.0, handlelength=1.5)
        ax.grid(alpha=0.3)

    speed = checks.kick_foot_speed(motion)
    ax = fig.add_subplot(grid[1, 2])
    ax.plot(t, speed, color="crimson")
    ax.plot(summary.peak_speed_frame / motion.fps, summary.peak_speed, "o", color="crimson")
    ax.annotate(f" {summary.peak_speed:.2f} m/s @ {summary.peak_speed_frame}",
                (summary.peak_speed_frame / motion.fps, summary.peak_speed), fontsize=10)
    _events(ax, motion)
    ax.set_title(f"kick-foot speed (m/s), {motion.kick_foot}"), ax.set_xlabel("time (s)"), ax.grid(alpha=0.3)

    feet = {f: motion.body_pos_w[:, motion.body_names.index(f)] for f in summary.feet}
    foot_colors = dict(zip(summary.feet, ("tab:blue", "tab:red", "tab:green", "tab:purple")))
    ax_x, ax_z, ax_top = (fig.add_subplot(grid[2, i]) for i in range(3))
    com = start_frame_xy(motion, checks.com_w(motion))
    for f, p in feet.items():
        name, xy = f.split("_")[0], start_frame_xy(motion, p)
        ax_x.plot(t, xy[:, 0], color=foot_colors[f], label=f"{name} ankle")
        ax_z.plot(t, p[:, 2], color=foot_colors[f], label=f"{name} ankle")
        ax_z.plot(t, checks.sole_height(motion, f), color=foot_colors[f], ls=":", label=f"{name} sole (lowest)")
        ax_top.plot(xy[:, 0], xy[:, 1], color=foot_colors[f], label=f"{name} ankle")
    ax_x.plot(t, com[:, 0], color="k", lw=1, label="CoM")
    ax_x.plot(t, start_frame_xy(motion, motion.body_pos_w[:, 0])[:, 0], color="0.5", lw=1, ls="--", label="pelvis")
    ax_top.plot(com[:, 0], com[:, 1], color="k", lw=1, label="CoM")
    ball = start_frame_xy(motion, np.array([summary.ball_pos]))[0]
    ax_top.add_patch(matplotlib.patches.Circle(ball, ball_radius, fill=False, color="green", lw=1.5, label="ball"))
    for ax, what in ((ax_x, "forward (m)"), (ax_z, "height (m)")):
        _events(ax, motion)
        ax.set_title(f"feet {what} vs time"), ax.set_xlabel("time (s)"), ax.legend(fontsize=9), ax.grid(alpha=0.3)
    ax_x.axhline(ball[0], color="green", lw=0.8, ls=":")
    ax_top.set_aspect("equal", adjustable="datalim")
    ax_top.set_title("top view (m), start frame"), ax_top.set_xlabel("forward"), ax_top.set_ylabel("left")
    ax_top.legend(fontsize=9), ax_top.grid(alpha=0.3)

    contacts = checks.foot_contacts(motion, summary.feet)
    margin = checks.support_margin(motion, contacts, summary.feet)
    window = checks.strike_window(motion, motion.strike_frame if motion.strike_frame >= 0 else summary.peak_speed_frame)
    ax = fig.add_subplot(grid[3, 0])
    ax.plot(t, 100 * np.where(np.isfinite(margin), margin, np.nan), color="k")
    ax.axhline(0, color="crimson", lw=0.8)
    ax.axvspan(t[window][0], t[window][-1], color="crimson", alpha=0.12, label="strike window (exempt)")
    for i, f in enumerate(summary.feet):
        ax.fill_between(t, -2 - 2 * i, -3 - 2 * i, where=contacts[:, i], color=foot_colors[f], step="mid",
                        label=f"{f.split('_')[0]} foot down")
    ax.set_title(f"CoM support margin (cm), min {100 * summary.com_margin:+.1f}"), ax.set_xlabel("time (s)")
    ax.legend(fontsize=9), ax.grid(alpha=0.3)

    ratio = checks.joint_speed_ratio(motion)
    ax = fig.add_subplot(grid[3, 1])
    for k, j in enumerate(("hip_pitch", "hip_roll", "knee", "ankle_pitch")):
        ax.plot(t, ratio[:, motion.joint_names.index(f"right_{j}_joint")], color=colors[k], label=f"right {j}")
    ax.plot(t, ratio.max(axis=1), color="k", lw=0.8, label="max over joints")
    ax.axhline(1.0, color="crimson", lw=0.8)
    _events(ax, motion)
    ax.set_title("|joint speed| / motor limit"), ax.set_xlabel("time (s)"), ax.legend(fontsize=9), ax.grid(alpha=0.3)

    ax = fig.add_subplot(grid[3, 2])
    ax.axis("off")
    ax.text(-0.02, 1.0, "\n".join(summary.lines()), family="monospace", fontsize=10, va="top", transform=ax.transAxes)
    fig.savefig(out)
    plt.close(fig)
    return out


def inspect_file(path: Path, out: Optional[Path] = None, ball=None, render: bool = True, *, robot_cfg, scene_cfg,
                 sim_cfg) -> tuple[checks.MotionChecks, dict]:
    """Check, plot and summarize the motion file ``path``: (the checks, the JSON report also written beside
    the PNG). ``ball``: the ball centre in the motion's world frame (default: the motion's ``ball_nominal``,
    the ball resting on the floor that the kick foot touches at the strike frame). ``robot_cfg`` (soft joint
    limit factor, feet), ``scene_cfg``, ``sim_cfg``: the scene (the CLI passes conf's)."""
    motion = read_motion(path)
    if motion.ball_nominal_derived:
        print(f"{path} has no ball_nominal (written before the field): derived on load for a "
              f"{motion.ball_radius:g} m ball; re-import or re-synthesize the motion to store it")
    summary = checks.check_motion(motion, ball, soft_limit_factor=robot_cfg.soft_joint_limit_factor,
                                  feet=list(robot_cfg.feet_bodies))
    ball = summary.ball_pos
    png = Path(out) if out is not None else Path(path).with_name(Path(path).stem + "_inspect.png")
    png.parent.mkdir(parents=True, exist_ok=True)
    frames = film_frames(motion)
    images, note = None, "not requested"
    if render:
        try:
            images, note = render_film(motion, ball, frames, robot_cfg, scene_cfg, sim_cfg), "rendered"
        except RenderUnavailable as e:
            note = str(e)
            print(f"filmstrip not rendered: {e}; writing the plots only")
    plot_motion(motion, summary, images, frames, png, f"{Path(path).name}: {motion.source or 'motion'}",
                scene_cfg.ball_radius)
    report = {"file": str(path), "source": motion.source, "kick_foot": motion.kick_foot, **summary.as_dict(),
              "ball_nominal": [float(v) for v in motion.ball_nominal], "ball_radius": motion.ball_radius,
              "ball_nominal_derived": motion.ball_nominal_derived,
              "png": str(png), "filmstrip_frames": frames, "filmstrip": note}
    png.with_suffix(".json").write_text(json.dumps(report, indent=2))
    return summary, report
