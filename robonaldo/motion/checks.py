"""Plausibility checks of a reference motion (joint limits, foot contacts, the strike).

Pure functions of a ``Motion`` and the project's G1 (``kinematics.g1_model()``: joint ranges, body masses,
foot capsules); ``robonaldo motion inspect`` prints them and ``tests/test_motion_synth.py`` asserts them:

- joint positions inside the model's joint ranges and inside the soft ranges the joint-limit reward uses
  (midpoint +- ``soft_limit_factor`` x half-range, robot.soft_joint_limit_factor, as robonaldo/task/env.py),
  joint speeds under the motor velocity limits (``scene.g1.actuator_params``: 20-37 rad/s);
- the foot sole (lowest point of the foot collision capsules) never under the floor;
- no stance-foot slide during single support;
- the CoM ground projection inside the support polygon (convex hull of the sole-capsule endpoints of the
  feet in contact) outside the strike window, as a signed margin (positive inside);
- the strike foot's closest approach to the ball and the peak kick-foot speed (paper, Introduction: "a
  high-velocity strike" with single-leg balance; the official clip peaks at 6.72 m/s,
  official-robonaldo-code.md section 8).

Contact is kinematic: a foot is in contact when its lowest sole point is below ``CONTACT_HEIGHT``. The feet
are body names passed in (robot.feet_bodies); without them, the bodies that carry sole capsules.

The ball a motion is made for (``strike_ball_position``): resting on the floor, ahead of the kick foot along
its horizontal direction of travel at the strike frame, its surface touching the foot's sole capsules there.
"""

from __future__ import annotations

import re
from dataclasses import asdict, dataclass
from typing import Sequence

import mujoco
import numpy as np

from robonaldo.motion.format import Motion
from robonaldo.motion.kinematics import g1_model, quat_rotate

CONTACT_HEIGHT = 0.02  # m: a foot whose lowest sole point is below this height is on the floor
STRIKE_WINDOW_S = 0.2  # s either side of the strike frame, exempt from the support-polygon check
MIN_STRIKE_SPEED = 1e-3  # m/s: below this the kick foot has no direction of travel to place the ball along


# --------------------------------------------------------------------------------------------- geometry

def foot_capsules(foot: str, model: mujoco.MjModel | None = None) -> tuple[np.ndarray, np.ndarray]:
    """The sole capsules of ``foot`` (a body name) in its body frame: endpoints [n, 2, 3] and radii [n].

    The capsules are the geoms matching g1.yaml's ``foot_geom_pattern`` (7 per foot)."""
    from robonaldo.sim.scene.g1 import g1_table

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


def sole_bodies(model: mujoco.MjModel | None = None) -> tuple[str, ...]:
    """The bodies that carry sole capsules (g1.yaml's ``foot_geom_pattern``), in model order: the feet."""
    from robonaldo.sim.scene.g1 import g1_table

    m = model if model is not None else g1_model()
    pattern = re.compile(g1_table()["foot_geom_pattern"])
    ids = sorted({int(m.geom_bodyid[g]) for g in range(m.ngeom) if pattern.match(m.geom(g).name)})
    return tuple(m.body(i).name for i in ids)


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

def foot_contacts(motion: Motion, feet: Sequence[str], contact_height: float = CONTACT_HEIGHT,
                  model: mujoco.MjModel | None = None) -> np.ndarray:
    """Kinematic contact [T, len(feet)]: the foot's lowest sole point is below ``contact_height``."""
    return np.stack([sole_height(motion, f, model) < contact_height for f in feet], axis=1)


def support_margin(motion: Motion, contacts: np.ndarray, feet: Sequence[str],
                   model: mujoco.MjModel | None = None) -> np.ndarray:
    """Signed distance [T] of the CoM ground projection to the support polygon (convex hull of the sole
    endpoints of the ``feet`` in contact, ``contacts`` [T, len(feet)]), positive inside; -inf where no foot
    is in contact."""
    com = com_w(motion, model)[:, :2]
    ends = [sole_endpoints_w(motion, f, model)[..., :2].reshape(motion.num_frames, -1, 2) for f in feet]
    margin = np.full(motion.num_frames, -np.inf)
    for t in range(motion.num_frames):
        pts = [ends[i][t] for i in range(len(feet)) if contacts[t, i]]
        if pts:
            margin[t] = signed_distance_to_polygon(com[t], convex_hull_2d(np.concatenate(pts)))
    return margin


def single_support_slide(motion: Motion, contacts: np.ndarray, feet: Sequence[str],
                         model: mujoco.MjModel | None = None) -> tuple[float, int, str]:
    """Largest horizontal drift of the stance foot's sole centre from where it stood at the start of each
    single-support interval of the two ``feet`` (``contacts`` [T, 2]): (metres, frame, foot); (0, -1, '')
    without single support."""
    if len(feet) != 2:
        raise ValueError(f"single support needs two feet, got {list(feet)}")
    worst = (0.0, -1, "")
    for i, foot in enumerate(feet):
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


def strike_ball_position(motion: Motion, ball_radius: float, strike_frame: int | None = None,
                         model: mujoco.MjModel | None = None) -> tuple[np.ndarray, np.ndarray]:
    """(ball centre [3], contact point [3]) of the ball the motion kicks, in the motion's world frame.

    The ball rests on the floor (centre height ``ball_radius``) on the horizontal line through the kick-foot
    body origin along the foot's horizontal direction of travel at ``strike_frame`` (default: the motion's,
    else the peak-speed frame; a foot slower than ``MIN_STRIKE_SPEED`` horizontally: along its toe (x) axis),
    as far along it as it can be while still touching the foot's sole capsules: its surface touches the foot
    at the strike, nothing of the foot is inside it, and the foot's surface normal at the contact faces it.
    The contact point is the capsule surface point nearest the centre.
    Where the line never comes within ``ball_radius`` of the foot (a foot that is too high), the ball goes
    to the line's point nearest the foot and the gap stays (``kick_foot_ball_distance`` shows it)."""
    if not ball_radius > 0:
        raise ValueError(f"ball_radius must be positive, got {ball_radius}")
    f = strike_frame if strike_frame is not None else motion.strike_frame
    if f < 0:
        f = peak_kick_foot_speed(motion)[1]
    k = _body_index(motion, motion.kick_foot)
    local, radii = foot_capsules(motion.kick_foot, model)
    pos, quat = motion.body_pos_w[f, k], motion.body_quat_w[f, k]
    a, b = (pos + quat_rotate(quat[None], local[:, i]) for i in (0, 1))  # [n, 3] each
    v = motion.body_lin_vel_w[f, k, :2]
    if np.linalg.norm(v) < MIN_STRIKE_SPEED:  # a still foot (not a kick): along its toe direction instead
        v = quat_rotate(quat, np.array([1.0, 0.0, 0.0]))[:2]
    u = np.array([*(v / max(np.linalg.norm(v), 1e-12)), 0.0])
    origin = np.array([pos[0], pos[1], ball_radius])
    # per capsule i, d_i(s) = |c(s) - segment_i| - r_i with c(s) = origin + s u is convex in s: its minimiser
    # by golden section, then the last s with d_i(s) <= ball_radius by bisection towards the front
    def gap(s: np.ndarray) -> np.ndarray:  # [n]: capsule i at s[i]
        return point_segment_distance(origin + s[:, None] * u, a, b) - radii

    lo, hi = np.full(len(a), -1.0), np.full(len(a), 1.0)  # m: every sole point is well within 1 m of the origin
    g = (np.sqrt(5.0) - 1.0) / 2.0
    for _ in range(80):
        x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
        left = gap(x1) < gap(x2)
        hi, lo = np.where(left, x2, hi), np.where(left, lo, x1)
    s_min = (lo + hi) / 2
    d_min = gap(s_min)
    touching = d_min <= ball_radius
    if not touching.any():
        s = float(s_min[d_min.argmin()])
    else:
        lo, hi = s_min.copy(), s_min + 2.0
        for _ in range(80):
            mid = (lo + hi) / 2
            inside = gap(mid) <= ball_radius
            lo, hi = np.where(inside, mid, lo), np.where(inside, hi, mid)
        s = float(lo[touching].max())
    centre = origin + s * u
    seg = int(gap(np.full(len(a), s)).argmin())
    ab = b[seg] - a[seg]
    t = np.clip((centre - a[seg]) @ ab / max(ab @ ab, 1e-18), 0.0, 1.0)
    axis = a[seg] + t * ab
    contact = axis + radii[seg] * (centre - axis) / np.linalg.norm(centre - axis)
    return centre, contact


def set_ball_nominal(motion: Motion, ball_radius: float, model: mujoco.MjModel | None = None) -> Motion:
    """Fill ``motion.ball_nominal`` (``strike_ball_position`` at its strike frame) and ``ball_radius``."""
    motion.ball_nominal, _ = strike_ball_position(motion, ball_radius, model=model)
    motion.ball_radius = float(ball_radius)
    motion.ball_nominal_derived = False
    return motion


def strike_window(motion: Motion, strike_frame: int, half_width_s: float = STRIKE_WINDOW_S) -> np.ndarray:
    """Mask [T] of the frames within ``half_width_s`` of ``strike_frame``."""
    frames = np.arange(motion.num_frames)
    return np.abs(frames - strike_frame) <= round(half_width_s * motion.fps)


def soft_joint_range(joint_names: Sequence[str], factor: float, model: mujoco.MjModel | None = None) -> np.ndarray:
    """Soft ranges [n, 2] of ``joint_names``: midpoint +- ``factor`` x half-range of the model's jnt_range
    (robot.soft_joint_limit_factor, as robonaldo/task/env.py computes them; 1: the model's ranges)."""
    if not 0.0 < factor <= 1.0:
        raise ValueError(f"soft joint limit factor must be in (0, 1], got {factor}")
    m = model if model is not None else g1_model()
    rng = np.array([m.jnt_range[m.joint(n).id] for n in joint_names])
    mid, half = rng.mean(axis=1), (rng[:, 1] - rng[:, 0]) / 2 * factor
    return np.stack([mid - half, mid + half], axis=1)


def joint_range_excess(motion: Motion, model: mujoco.MjModel | None = None, factor: float = 1.0) -> np.ndarray:
    """How far [T, 29] each joint is outside its range (rad, 0 inside): the model's ranges, or the soft
    ranges of ``factor`` (``soft_joint_range``)."""
    rng = soft_joint_range(motion.joint_names, factor, model)
    return np.maximum(rng[:, 0] - motion.joint_pos, 0.0) + np.maximum(motion.joint_pos - rng[:, 1], 0.0)


def joint_speed_ratio(motion: Motion) -> np.ndarray:
    """|joint velocity| / motor velocity limit [T, 29] (> 1: over the limit)."""
    from robonaldo.core.config import default_robot
    from robonaldo.sim.scene.g1 import actuator_params, joint_names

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
    soft_limit_factor: float | None  # the soft ranges' factor (None: soft ranges not checked)
    soft_pos_excess: float         # largest excursion outside a soft range (0: none or not checked)
    soft_pos_worst: str
    soft_pos_violations: int       # frames with any joint outside its soft range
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
    ball_source: str               # "motion": the motion's ball_nominal; "given": passed in
    closest_approach: float        # ball centre to the kick-foot sole surface
    closest_approach_frame: int
    strike_distance: float         # the same at the strike frame (= the ball radius: touching)
    feet: tuple[str, ...]          # the feet checked (contacts, support, slide)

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
            f"closest approach  {100 * s.closest_approach:.1f} cm at frame {s.closest_approach_frame},"
            f" {100 * s.strike_distance:.1f} cm at strike",
            "                  (ball centre to kick-foot sole surface;",
            f"                  {'ball_nominal' if s.ball_source == 'motion' else 'ball at'} "
            f"{', '.join(f'{v:.3f}' for v in s.ball_pos)})",
            f"CoM margin        {100 * s.com_margin:+.1f} cm at frame {s.com_margin_frame}",
            f"                  (strike window {s.strike_window[0]}-{s.strike_window[1]} exempt;",
            f"                  {s.flight_frames} frames without a foot down)",
            f"stance slide      {100 * s.max_stance_slide:.2f} cm at frame {s.max_stance_slide_frame}",
            f"min foot height   {100 * s.min_foot_height:+.2f} cm at frame {s.min_foot_height_frame}",
            f"joint pos limits  {s.joint_pos_violations} frames outside, max {s.joint_pos_excess:.4f} rad"
            + (f"\n                  ({s.joint_pos_worst})" if s.joint_pos_violations else ""),
            self._soft_limit_line(),
            f"joint vel limits  {s.joint_vel_violations} frames over, max {100 * s.joint_vel_ratio:.0f}% of limit",
            f"                  ({s.joint_vel_worst})",
        ]


    def _soft_limit_line(self) -> str:
        s = self
        if s.soft_limit_factor is None:
            return "soft limits       not checked (no factor given)"
        line = f"soft limits x{s.soft_limit_factor:g}".ljust(18)
        line += f"{s.soft_pos_violations} frames outside, max {s.soft_pos_excess:.4f} rad"
        return line + (f"\n{'':18}({s.soft_pos_worst})" if s.soft_pos_violations else "")


def check_motion(motion: Motion, ball_pos=None, *, soft_limit_factor: float | None = None,
                 feet: Sequence[str] | None = None, contact_height: float = CONTACT_HEIGHT,
                 strike_window_s: float = STRIKE_WINDOW_S, model: mujoco.MjModel | None = None) -> MotionChecks:
    """All checks of one motion. ``ball_pos``: the ball centre in the motion's world frame (default: the
    motion's ``ball_nominal``); ``soft_limit_factor``: robot.soft_joint_limit_factor (None: the soft ranges
    are not checked); ``feet``: robot.feet_bodies, two bodies (default: the bodies with sole capsules).
    The strike window is centred on ``motion.strike_frame`` (the peak-speed frame where it has none)."""
    m = model if model is not None else g1_model()
    feet = tuple(feet) if feet is not None else sole_bodies(m)
    if ball_pos is None and motion.ball_nominal is None:
        raise ValueError("no ball: pass ball_pos or give the motion a ball_nominal (set_ball_nominal)")
    source = "motion" if ball_pos is None else "given"
    ball_pos = np.asarray(motion.ball_nominal if ball_pos is None else ball_pos, dtype=float)
    peak, peak_frame = peak_kick_foot_speed(motion)
    strike = motion.strike_frame if motion.strike_frame >= 0 else peak_frame
    excess, ratio = joint_range_excess(motion, m), joint_speed_ratio(motion)
    soft = (joint_range_excess(motion, m, soft_limit_factor) if soft_limit_factor is not None
            else np.zeros_like(excess))
    heights = np.stack([sole_height(motion, f, m) for f in feet], axis=1)
    contacts = heights < contact_height
    slide, slide_frame, _ = single_support_slide(motion, contacts, feet, m)
    window = strike_window(motion, strike, strike_window_s)
    margin = support_margin(motion, contacts, feet, m)
    flight = ~window & ~contacts.any(axis=1)
    margin = np.where(window | flight, np.inf, margin)
    approach = kick_foot_ball_distance(motion, ball_pos, m)
    inside = np.flatnonzero(window)
    return MotionChecks(
        frames=motion.num_frames, duration_s=motion.duration_s, fps=motion.fps, strike_frame=motion.strike_frame,
        tau_kick=motion.tau_kick, peak_speed=peak, peak_speed_frame=peak_frame,
        joint_pos_excess=float(excess.max()), joint_pos_worst=motion.joint_names[int(excess.max(0).argmax())],
        joint_pos_violations=int((excess > 0).any(1).sum()),
        soft_limit_factor=None if soft_limit_factor is None else float(soft_limit_factor),
        soft_pos_excess=float(soft.max()), soft_pos_worst=motion.joint_names[int(soft.max(0).argmax())],
        soft_pos_violations=int((soft > 0).any(1).sum()),
        joint_vel_ratio=float(ratio.max()), joint_vel_worst=motion.joint_names[int(ratio.max(0).argmax())],
        joint_vel_violations=int((ratio > 1).any(1).sum()),
        min_foot_height=float(heights.min()), min_foot_height_frame=int(heights.min(1).argmin()),
        max_stance_slide=slide, max_stance_slide_frame=slide_frame,
        com_margin=float(margin.min()), com_margin_frame=int(margin.argmin()), flight_frames=int(flight.sum()),
        strike_window=(int(inside[0]), int(inside[-1])),
        ball_pos=tuple(float(v) for v in ball_pos), ball_source=source,
        closest_approach=float(approach.min()), closest_approach_frame=int(approach.argmin()),
        strike_distance=float(approach[strike]), feet=feet,
    )


def start_heading(motion: Motion) -> float:
    """Yaw (rad) of the root's forward (x) axis at the first frame."""
    fwd = quat_rotate(motion.body_quat_w[0, 0], np.array([1.0, 0.0, 0.0]))
    return float(np.arctan2(fwd[1], fwd[0]))

