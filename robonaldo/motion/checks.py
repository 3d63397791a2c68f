"""Plausibility checks of a reference motion (issue 3, item 4).

Pure functions of a ``Motion`` and the project's G1 (``kinematics.g1_model()``: joint ranges, body masses,
foot capsules); ``robonaldo motion inspect`` prints them and ``tests/test_motion_synth.py`` asserts them:

- joint positions inside the model's joint ranges, joint speeds under the motor velocity limits
  (``scene.g1.actuator_params``: 20-37 rad/s);
- the foot sole (lowest point of the foot collision capsules) never under the floor;
- no stance-foot slide during single support;
- the CoM ground projection inside the support polygon (convex hull of the sole-capsule endpoints of the
  feet in contact) outside the strike window, as a signed margin (positive inside);
- the strike foot's closest approach to the ball and the peak kick-foot speed (paper, Introduction: "a
  high-velocity strike" with single-leg balance; the official clip peaks at 6.72 m/s,
  official-robonaldo-code.md section 8).

Contact is kinematic: a foot is in contact when its lowest sole point is below ``CONTACT_HEIGHT``.
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass

import mujoco
import numpy as np

from robonaldo.motion.format import Motion
from robonaldo.motion.kinematics import g1_model, quat_rotate

FEET = ("left_ankle_roll_link", "right_ankle_roll_link")
CONTACT_HEIGHT = 0.02  # m: a foot whose lowest sole point is below this height is on the floor
STRIKE_WINDOW_S = 0.2  # s either side of the strike frame, exempt from the support-polygon check


# --------------------------------------------------------------------------------------------- geometry

def foot_capsules(foot: str, model: mujoco.MjModel | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The sole capsules of ``foot`` (a body name) in its body frame: endpoints [n, 2, 3] and radii [n].

    The capsules are the geoms matching g1.yaml's ``foot_geom_pattern`` (7 per foot)."""
    from robonaldo.scene.g1 import g1_table

    m = model if model is not None else g1_model()
    body = m.body(foot).id
    pattern = re.compile(g1_table()["foot_geom_pattern"])
    ends, radii = [], []
    for g in range(m.ngeom):
        if m.geom_bodyid[g] != body or not pattern.match(m.geom(g).name):
            continue
        if m.geom_type[g] != mujoco.mjtGeom.mjGEOM_CAPSULE:
            raise ValueError(f"foot geom {m.geom(g).name} is not a capsule")
        half = quat_rotate(m.geom_quat[g], np.array([0.0, 0.0, m.geom_size[g, 1]]))
        ends.append([m.geom_pos[g] - half, m.geom_pos[g] + half])
        radii.append(m.geom_size[g, 0])
    if not ends:
        raise ValueError(f"body {foot!r} has no sole capsules (foot_geom_pattern {pattern.pattern})")
    return np.array(ends), np.array(radii)


def _body_index(motion: Motion, body: str) -> int:
    if body not in motion.body_names:
        raise ValueError(f"{body!r} is not a body of the motion; valid: {motion.body_names}")
    return motion.body_names.index(body)


def sole_endpoints_w(motion: Motion, foot: str, model: mujoco.MjModel | None = None) -> np.ndarray:
    """World positions [T, n, 2, 3] of the sole-capsule endpoints of ``foot``."""
    ends, _ = foot_capsules(foot, model)
    b = _body_index(motion, foot)
    pos, quat = motion.body_pos_w[:, b], motion.body_quat_w[:, b]
    return pos[:, None, None] + quat_rotate(quat[:, None, None], ends[None])


def sole_height(motion: Motion, foot: str, model: mujoco.MjModel | None = None) -> np.ndarray:
    """Height [T] of the lowest point of ``foot``'s sole capsules (0 = touching a floor at z = 0)."""
    _, radii = foot_capsules(foot, model)
    z = sole_endpoints_w(motion, foot, model)[..., 2].min(axis=-1)  # [T, n]
    return (z - radii[None]).min(axis=-1)


def sole_centre_w(motion: Motion, foot: str, model: mujoco.MjModel | None = None) -> np.ndarray:
    """World position [T, 3] of the centroid of ``foot``'s sole-capsule endpoints."""
    return sole_endpoints_w(motion, foot, model).reshape(motion.num_frames, -1, 3).mean(axis=1)


def com_w(motion: Motion, model: mujoco.MjModel | None = None) -> np.ndarray:
    """Whole-body centre of mass [T, 3] from the body poses and the model's masses and inertial offsets."""
    m = model if model is not None else g1_model()
    ids = [m.body(n).id for n in motion.body_names]
    mass, ipos = m.body_mass[ids], m.body_ipos[ids]
    centres = motion.body_pos_w + quat_rotate(motion.body_quat_w, ipos[None])
    return (centres * mass[None, :, None]).sum(axis=1) / mass.sum()


def convex_hull_2d(points: np.ndarray) -> np.ndarray:
    """Counter-clockwise convex hull [k, 2] of points [n, 2] (Andrew's monotone chain)."""
    pts = np.unique(np.round(np.asarray(points, dtype=float), 12), axis=0)
    if len(pts) < 3:
        return pts

    def cross(o, a, b):
        return (a[0] - o[0]) * (b[1] - o[1]) - (a[1] - o[1]) * (b[0] - o[0])

    lower, upper = [], []
    for p in pts:
        while len(lower) >= 2 and cross(lower[-2], lower[-1], p) <= 0:
            lower.pop()
        lower.append(p)
    for p in pts[::-1]:
        while len(upper) >= 2 and cross(upper[-2], upper[-1], p) <= 0:
            upper.pop()
        upper.append(p)
    return np.array(lower[:-1] + upper[:-1])


def point_segment_distance(p: np.ndarray, a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Distance from points ``p`` to segments ``a``-``b`` (any dimension, broadcast over leading axes)."""
    ab, ap = b - a, p - a
    s = np.clip((ap * ab).sum(-1) / np.maximum((ab * ab).sum(-1), 1e-18), 0.0, 1.0)
    return np.linalg.norm(ap - s[..., None] * ab, axis=-1)


def signed_distance_to_polygon(p: np.ndarray, hull: np.ndarray) -> float:
    """Signed distance from a 2-D point to a CCW convex polygon: positive inside, negative outside."""
    if len(hull) == 0:
        return -np.inf
    if len(hull) < 3:  # a point or a segment: no interior
        b = hull[(np.arange(len(hull)) + 1) % len(hull)]
        return -float(point_segment_distance(p, hull, b).min())
    a, b = hull, np.roll(hull, -1, axis=0)
    edge = b - a
    inside = (edge[:, 0] * (p[1] - a[:, 1]) - edge[:, 1] * (p[0] - a[:, 0])) / np.linalg.norm(edge, axis=1)
    if (inside >= 0).all():
        return float(inside.min())
    return -float(point_segment_distance(p, a, b).min())


# ----------------------------------------------------------------------------------------- per-frame tracks

def foot_contacts(motion: Motion, contact_height: float = CONTACT_HEIGHT,
                  model: mujoco.MjModel | None = None) -> np.ndarray:
    """Kinematic contact [T, 2] (left, right): the foot's lowest sole point is below ``contact_height``."""
    return np.stack([sole_height(motion, f, model) < contact_height for f in FEET], axis=1)


def support_margin(motion: Motion, contacts: np.ndarray, model: mujoco.MjModel | None = None) -> np.ndarray:
    """Signed distance [T] of the CoM ground projection to the support polygon (convex hull of the sole
    endpoints of the feet in contact), positive inside; -inf where no foot is in contact."""
    com = com_w(motion, model)[:, :2]
    ends = [sole_endpoints_w(motion, f, model)[..., :2].reshape(motion.num_frames, -1, 2) for f in FEET]
    margin = np.full(motion.num_frames, -np.inf)
    for t in range(motion.num_frames):
        pts = [ends[i][t] for i in range(len(FEET)) if contacts[t, i]]
        if pts:
            margin[t] = signed_distance_to_polygon(com[t], convex_hull_2d(np.concatenate(pts)))
    return margin


def single_support_slide(motion: Motion, contacts: np.ndarray,
                         model: mujoco.MjModel | None = None) -> tuple[float, int, str]:
    """Largest horizontal drift of the stance foot's sole centre from where it stood at the start of each
    single-support interval: (metres, frame, foot); (0, -1, '') without single support."""
    worst = (0.0, -1, "")
    for i, foot in enumerate(FEET):
        single = contacts[:, i] & ~contacts[:, 1 - i]
        if not single.any():
            continue
        centre = sole_centre_w(motion, foot, model)[:, :2]
        edges = np.diff(np.concatenate([[0], single.astype(int), [0]]))
        for start, stop in zip(np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)):
            drift = np.linalg.norm(centre[start:stop] - centre[start], axis=1)
            k = int(drift.argmax())
            if drift[k] > worst[0]:
                worst = (float(drift[k]), int(start + k), foot)
    return worst


def kick_foot_speed(motion: Motion) -> np.ndarray:
    """Linear speed [T] of the kick-foot body (``motion.kick_foot``) in m/s."""
    return np.linalg.norm(motion.body_lin_vel_w[:, _body_index(motion, motion.kick_foot)], axis=-1)


def peak_kick_foot_speed(motion: Motion) -> tuple[float, int]:
    """(peak speed in m/s, its frame) of the kick foot."""
    speed = kick_foot_speed(motion)
    k = int(speed.argmax())
    return float(speed[k]), k


def kick_foot_ball_distance(motion: Motion, ball_pos, model: mujoco.MjModel | None = None) -> np.ndarray:
    """Distance [T] from the ball centre to the kick foot's sole-capsule surface (< ball radius: the foot
    reaches into the ball)."""
    ball = np.asarray(ball_pos, dtype=float)
    _, radii = foot_capsules(motion.kick_foot, model)
    ends = sole_endpoints_w(motion, motion.kick_foot, model)  # [T, n, 2, 3]
    return (point_segment_distance(ball, ends[..., 0, :], ends[..., 1, :]) - radii[None]).min(axis=-1)


def strike_window(motion: Motion, strike_frame: int, half_width_s: float = STRIKE_WINDOW_S) -> np.ndarray:
    """Mask [T] of the frames within ``half_width_s`` of ``strike_frame``."""
    frames = np.arange(motion.num_frames)
    return np.abs(frames - strike_frame) <= round(half_width_s * motion.fps)


def joint_range_excess(motion: Motion, model: mujoco.MjModel | None = None) -> np.ndarray:
    """How far [T, 29] each joint is outside its model range (rad, 0 inside)."""
    m = model if model is not None else g1_model()
    rng = np.array([m.jnt_range[m.joint(n).id] for n in motion.joint_names])
    return np.maximum(rng[:, 0] - motion.joint_pos, 0.0) + np.maximum(motion.joint_pos - rng[:, 1], 0.0)


def joint_speed_ratio(motion: Motion) -> np.ndarray:
    """|joint velocity| / motor velocity limit [T, 29] (> 1: over the limit)."""
    from robonaldo.config import default_robot
    from robonaldo.scene.g1 import actuator_params, joint_names

    limit = dict(zip(joint_names(), actuator_params(default_robot()).velocity_limit))
    return np.abs(motion.joint_vel) / np.array([limit[n] for n in motion.joint_names])


# ------------------------------------------------------------------------------------------------ summary

@dataclass(frozen=True)
class MotionChecks:
    """The figures of ``check_motion``; lengths in m, speeds in m/s, angles in rad, frames at ``fps``."""

    frames: int
    duration_s: float
    fps: float
    strike_frame: int              # metadata (-1: unknown)
    tau_kick: int                  # metadata (-1: unknown)
    peak_speed: float              # kick-foot peak speed
    peak_speed_frame: int
    joint_pos_excess: float        # largest excursion outside a joint range (0: none)
    joint_pos_worst: str
    joint_pos_violations: int      # frames with any joint outside its range
    joint_vel_ratio: float         # largest |qdot| / motor limit
    joint_vel_worst: str
    joint_vel_violations: int      # frames with any joint over its velocity limit
    min_foot_height: float         # lowest sole point over the clip (negative: under the floor)
    min_foot_height_frame: int
    max_stance_slide: float        # single-support stance-foot drift
    max_stance_slide_frame: int
    com_margin: float              # smallest CoM support-polygon margin outside the strike window (feet down)
    com_margin_frame: int
    flight_frames: int             # frames outside the strike window with no foot on the floor
    strike_window: tuple[int, int]
    ball_pos: tuple[float, float, float]
    closest_approach: float        # ball centre to the kick-foot sole surface
    closest_approach_frame: int

    def as_dict(self) -> dict:
        return asdict(self)

    def lines(self) -> list[str]:
        """Human-readable summary lines (at most ~64 characters)."""
        s = self
        at = lambda f: f"frame {f} ({f / s.fps:.2f} s)" if f >= 0 else "unknown"  # noqa: E731
        return [
            f"frames            {s.frames} = {s.duration_s:.2f} s at {s.fps:g} Hz",
            f"strike frame      {at(s.strike_frame)}",
            f"tau_kick          {at(s.tau_kick)}",
            f"peak foot speed   {s.peak_speed:.2f} m/s at {at(s.peak_speed_frame)}",
            f"closest approach  {100 * s.closest_approach:.1f} cm at frame {s.closest_approach_frame}",
            f"                  (ball centre to kick-foot sole surface;",
            f"                  ball at {', '.join(f'{v:.3f}' for v in s.ball_pos)})",
            f"CoM margin        {100 * s.com_margin:+.1f} cm at frame {s.com_margin_frame}",
            f"                  (strike window {s.strike_window[0]}-{s.strike_window[1]} exempt;",
            f"                  {s.flight_frames} frames without a foot down)",
            f"stance slide      {100 * s.max_stance_slide:.2f} cm at frame {s.max_stance_slide_frame}",
            f"min foot height   {100 * s.min_foot_height:+.2f} cm at frame {s.min_foot_height_frame}",
            f"joint pos limits  {s.joint_pos_violations} frames outside, max {s.joint_pos_excess:.4f} rad"
            + (f"\n                  ({s.joint_pos_worst})" if s.joint_pos_violations else ""),
            f"joint vel limits  {s.joint_vel_violations} frames over, max {100 * s.joint_vel_ratio:.0f}% of limit",
            f"                  ({s.joint_vel_worst})",
        ]


def check_motion(motion: Motion, ball_pos, *, contact_height: float = CONTACT_HEIGHT,
                 strike_window_s: float = STRIKE_WINDOW_S, model: mujoco.MjModel | None = None) -> MotionChecks:
    """All checks of one motion. ``ball_pos``: the ball centre in the motion's world frame; the strike
    window is centred on ``motion.strike_frame`` (the peak-speed frame where the metadata has none)."""
    m = model if model is not None else g1_model()
    peak, peak_frame = peak_kick_foot_speed(motion)
    strike = motion.strike_frame if motion.strike_frame >= 0 else peak_frame
    excess, ratio = joint_range_excess(motion, m), joint_speed_ratio(motion)
    heights = np.stack([sole_height(motion, f, m) for f in FEET], axis=1)
    contacts = heights < contact_height
    slide, slide_frame, _ = single_support_slide(motion, contacts, m)
    window = strike_window(motion, strike, strike_window_s)
    margin = support_margin(motion, contacts, m)
    flight = ~window & ~contacts.any(axis=1)
    margin = np.where(window | flight, np.inf, margin)
    approach = kick_foot_ball_distance(motion, ball_pos, m)
    inside = np.flatnonzero(window)
    return MotionChecks(
        frames=motion.num_frames, duration_s=motion.duration_s, fps=motion.fps, strike_frame=motion.strike_frame,
        tau_kick=motion.tau_kick, peak_speed=peak, peak_speed_frame=peak_frame,
        joint_pos_excess=float(excess.max()), joint_pos_worst=motion.joint_names[int(excess.max(0).argmax())],
        joint_pos_violations=int((excess > 0).any(1).sum()),
        joint_vel_ratio=float(ratio.max()), joint_vel_worst=motion.joint_names[int(ratio.max(0).argmax())],
        joint_vel_violations=int((ratio > 1).any(1).sum()),
        min_foot_height=float(heights.min()), min_foot_height_frame=int(heights.min(1).argmin()),
        max_stance_slide=slide, max_stance_slide_frame=slide_frame,
        com_margin=float(margin.min()), com_margin_frame=int(margin.argmin()), flight_frames=int(flight.sum()),
        strike_window=(int(inside[0]), int(inside[-1])),
        ball_pos=tuple(float(v) for v in ball_pos),
        closest_approach=float(approach.min()), closest_approach_frame=int(approach.argmin()),
    )


def start_heading(motion: Motion) -> float:
    """Yaw (rad) of the root's forward (x) axis at the first frame."""
    fwd = quat_rotate(motion.body_quat_w[0, 0], np.array([1.0, 0.0, 0.0]))
    return float(np.arctan2(fwd[1], fwd[0]))


def ball_in_start_frame(motion: Motion, ball_nominal) -> np.ndarray:
    """The nominal ball (given in the robot's start frame: x forward, z up) in the motion's world frame,
    placed by the root's initial position and heading (identity for a motion that starts at the origin
    facing +x)."""
    ball = np.asarray(ball_nominal, dtype=float)
    root, yaw = motion.body_pos_w[0, 0], start_heading(motion)
    c, s = np.cos(yaw), np.sin(yaw)
    return np.array([root[0] + c * ball[0] - s * ball[1], root[1] + s * ball[0] + c * ball[1], ball[2]])
