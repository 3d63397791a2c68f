"""The project's own right-foot kick, synthesized offline by inverse kinematics (mink).

Stage 1 of the paper tracks one reference kick, a side-foot kick retargeted from human video (RoboNaldo,
Sec. "Curriculum Design"); this module gives the project a kick of its own with the official clip's structure
and timing (stand, run-up, left plant, strike at 5.30 s, follow-through, recovery, stand), built on the
project's G1 with mink. It strikes with the toe-down instep moving along +x, not the side of the foot:

1. key-framed task-space targets (``plan_targets``), smooth between keyframes (quintic, zero acceleration
   at every key, i.e. minimum jerk where the key velocities are zero): both feet, the CoM ground projection
   (carried over the stance foot in single support, so the clip is quasi-statically balanced outside the
   strike), the pelvis height, an upright pelvis and torso, and a posture (default pose, arms out for the
   kick);
2. the kick swing as two Bezier arcs (backswing apex -> strike point -> follow-through apex) traversed with
   a smoothstep speed profile that peaks at ``kick.strike_speed`` on the strike point;
3. differential IK at 50 Hz (``solve_ik``): mink FrameTasks (feet, root, anchor), ComTask, PostureTask,
   joint-range limits on the model's ranges shrunk to the soft ranges of the joint-limit reward
   (robot.soft_joint_limit_factor, ``checks.soft_joint_range``) and motor-velocity limits, daqp; a few
   sub-steps per frame, warm-started;
4. ``kinematics.motion_from_trajectory`` -> ``Motion`` (body states by FK, velocities by differences), with
   the ball it was made for (``checks.set_ball_nominal``: resting on the floor, touching the kick foot at
   the strike frame).

Every number is in ``synth_kick.yaml`` (package data), every body name comes from the robot config
(robot.feet_bodies = [left, right], robot.kick_foot, robot.anchor_body) or the model (the root: the body of
the free joint). The recipe is a right-foot kick (``kick.side``). The result is deterministic.
"""

from __future__ import annotations

from dataclasses import dataclass
from importlib import resources
from pathlib import Path
from typing import Optional

import numpy as np
import yaml

from robonaldo.core.config import RobotCfg
from robonaldo.motion.format import FPS, Motion

NAME = "synth_kick"  # conf/motion/synth_kick.yaml's motion name
PARAMS_FILE = "synth_kick.yaml"
SIDES = ("left", "right")  # robot.feet_bodies order


def load_params(path: Optional[Path] = None) -> dict:
    """The synthesis parameters: ``path`` or the packaged ``synth_kick.yaml``."""
    if path is not None:
        return yaml.safe_load(Path(path).read_text())
    with resources.files("robonaldo.motion").joinpath(PARAMS_FILE).open() as f:
        return yaml.safe_load(f)


def shipped_path() -> Path:
    """Where the packaged synthesized kick lives (``robonaldo/motion/data/synth_kick.npz``)."""
    from robonaldo.motion.paths import packaged_motion_path

    return packaged_motion_path(NAME)


# ------------------------------------------------------------------------------------------ interpolation

def quintic(p0, v0, p1, v1, duration: float, tau: np.ndarray) -> np.ndarray:
    """Quintic Hermite from (p0, v0) to (p1, v1) over ``duration`` with zero end accelerations, at
    normalized times ``tau`` in [0, 1] (minimum jerk when v0 = v1 = 0). Returns [len(tau), dim]."""
    p0, v0, p1, v1 = (np.atleast_1d(np.asarray(x, dtype=float)) for x in (p0, v0, p1, v1))
    s = np.asarray(tau, dtype=float)[:, None]
    h_p = 10 * s**3 - 15 * s**4 + 6 * s**5
    h_v0 = s - 6 * s**3 + 8 * s**4 - 3 * s**5
    h_v1 = -4 * s**3 + 7 * s**4 - 3 * s**5
    return p0 + (p1 - p0) * h_p + duration * (v0 * h_v0 + v1 * h_v1)


def keyed_track(keys: list[tuple], t: np.ndarray) -> np.ndarray:
    """A track through ``keys`` = [(time, value) or (time, value, velocity)], quintic between consecutive
    keys, held constant before the first and after the last. Returns [len(t), dim]."""
    keys = sorted(keys, key=lambda k: k[0])
    times = np.array([k[0] for k in keys])
    if np.any(np.diff(times) <= 0):
        raise ValueError(f"track keys need increasing times, got {times.tolist()}")
    vals = [np.atleast_1d(np.asarray(k[1], dtype=float)) for k in keys]
    vels = [np.atleast_1d(np.asarray(k[2], dtype=float)) if len(k) > 2 else np.zeros_like(vals[i])
            for i, k in enumerate(keys)]
    out = np.empty((len(t), len(vals[0])))
    out[t <= times[0]] = vals[0]
    out[t >= times[-1]] = vals[-1]
    for i in range(len(keys) - 1):
        sel = (t >= times[i]) & (t <= times[i + 1])
        if sel.any():
            d = times[i + 1] - times[i]
            out[sel] = quintic(vals[i], vels[i], vals[i + 1], vels[i + 1], d, (t[sel] - times[i]) / d)
    return out


def bezier(ctrl: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Cubic Bezier with control points [4, dim] at parameters ``s`` -> [len(s), dim]."""
    s = np.asarray(s, dtype=float)[:, None]
    return ((1 - s) ** 3 * ctrl[0] + 3 * (1 - s) ** 2 * s * ctrl[1] + 3 * (1 - s) * s**2 * ctrl[2]
            + s**3 * ctrl[3])


def arc_length_table(ctrl: np.ndarray, samples: int = 4001) -> tuple[np.ndarray, np.ndarray]:
    """(cumulative arc length, Bezier parameter) tables of a cubic Bezier, to invert the arc length."""
    s = np.linspace(0.0, 1.0, samples)
    pts = bezier(ctrl, s)
    length = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(pts, axis=0), axis=1))])
    return length, s


# --------------------------------------------------------------------------------------------- the plan

@dataclass
class StandPose:
    """The knees-bent default pose standing with flat soles on the floor at the origin."""

    qpos: np.ndarray          # [36] root pos, root quat (wxyz), 29 joints
    feet: np.ndarray          # [2, 3] ankle-roll-link origins (left, right)
    com: np.ndarray           # [3]
    flat_height: float        # ankle-roll-link origin height over the floor with the foot flat
    joint_pos: np.ndarray     # [29] the default joint pose


def feet_of(robot: RobotCfg) -> tuple[str, str]:
    """(left, right) foot bodies: robot.feet_bodies."""
    if len(robot.feet_bodies) != len(SIDES):
        raise ValueError(f"robot.feet_bodies must name the {' and '.join(SIDES)} foot, got {robot.feet_bodies}")
    return tuple(robot.feet_bodies)


def root_body(model) -> str:
    """The body of the model's free joint (the G1's pelvis)."""
    import mujoco

    free = [j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE]
    if len(free) != 1:
        raise ValueError(f"expected one free joint in the robot model, found {len(free)}")
    return model.body(int(model.jnt_bodyid[free[0]])).name


def stand_pose(robot: RobotCfg) -> StandPose:
    """FK of the robot's default joint pose (conf/robot/g1.yaml: knees bent), lifted so the lowest sole
    point touches z = 0."""
    import mujoco

    from robonaldo.motion.checks import foot_capsules
    from robonaldo.motion.kinematics import g1_model
    from robonaldo.sim.scene.g1 import default_joint_pos

    m = g1_model()
    d = mujoco.MjData(m)
    names = feet_of(robot)
    ends, radii = foot_capsules(names[0], m)
    flat_height = float(-(ends[..., 2].min(axis=-1) - radii).min())
    d.qpos[:3], d.qpos[3:7], d.qpos[7:] = [0.0, 0.0, robot.init_height], [1.0, 0.0, 0.0, 0.0], default_joint_pos(robot)
    mujoco.mj_kinematics(m, d)
    lift = flat_height - float(np.mean([d.body(f).xpos[2] for f in names]))
    d.qpos[2] += lift
    mujoco.mj_forward(m, d)
    feet = np.array([d.body(f).xpos.copy() for f in names])
    feet[:, 2] = flat_height
    return StandPose(qpos=d.qpos.copy(), feet=feet, com=d.subtree_com[m.body(root_body(m)).id].copy(),
                     flat_height=flat_height, joint_pos=default_joint_pos(robot))


@dataclass
class Targets:
    """Per-frame IK targets [T, ...]: ankle-roll-link positions and pitches (yaw = roll = 0), the CoM
    ground projection, pelvis height, the posture (joint angles), the kick foot's orientation cost."""

    t: np.ndarray
    foot_pos: np.ndarray      # [T, 2, 3] left, right (robot.feet_bodies)
    foot_pitch: np.ndarray    # [T, 2]
    com_xy: np.ndarray        # [T, 2]
    pelvis_z: np.ndarray      # [T]
    posture: np.ndarray       # [T, 29]
    kick_foot: int            # 0 left, 1 right: the kicking foot
    kick_orientation_cost: np.ndarray  # [T] the kick foot's orientation cost (lower during the swing)
    strike_frame: int         # planned


@dataclass(frozen=True)
class Swing:
    """A regular step of one foot: lift-off and touch-down times, landing ankle xy."""

    foot: int                 # 0 left, 1 right
    lift_s: float
    land_s: float
    xy: np.ndarray


def side_index(side: str, where: str) -> int:
    """0 (left) or 1 (right): the index into robot.feet_bodies of a recipe's ``foot``/``side`` value."""
    if side not in SIDES:
        raise ValueError(f"synth_kick.yaml {where}={side!r}; valid: {', '.join(SIDES)}")
    return SIDES.index(side)


def footsteps(p: dict, ball: np.ndarray) -> tuple[list[Swing], Swing, Swing]:
    """(run-up steps including the plant, the kick swing's lift/land, the recovery step) from the params:
    the kick by ``kick.side``, the plant and the recovery step by the other foot."""
    steps = [Swing(side_index(s["foot"], "run_up.steps.foot"), s["lift_s"], s["land_s"], np.array(s["xy"], float))
             for s in p["run_up"]["steps"]]
    k, r, plant = p["kick"], p["recovery"], p["run_up"]["plant"]
    kicking = side_index(k["side"], "kick.side")
    steps.append(Swing(1 - kicking, plant["lift_s"], plant["land_s"], ball[:2] + np.array(plant["ball_offset"], float)))
    kick = Swing(kicking, k["lift_s"], k["land_s"], np.array(k["land_xy"], float))
    recovery = Swing(1 - kicking, r["lift_s"], r["land_s"], np.array(r["xy"], float))
    schedule = [*steps, kick, recovery]
    for a, b in zip(schedule, schedule[1:]):
        if not a.lift_s < a.land_s <= b.lift_s:
            raise ValueError(f"synth_kick.yaml: steps overlap or go back in time ({a} then {b})")
    return steps, kick, recovery


@dataclass(frozen=True)
class KickSwing:
    """The strike: Bezier arcs backswing apex -> strike -> follow-through apex with their timing."""

    arcs: tuple[np.ndarray, np.ndarray]            # control points [4, 3] each
    tables: tuple[tuple[np.ndarray, np.ndarray], tuple[np.ndarray, np.ndarray]]
    backswing_s: float
    strike_s: float
    follow_s: float
    speed: float

    def position(self, t: np.ndarray) -> np.ndarray:
        """Ankle positions [len(t), 3] for ``backswing_s <= t <= follow_s``: arc length sigma(t) with
        speed V * smoothstep rising to the strike and falling after it (zero acceleration at both ends
        and at the strike, so the speed peaks there)."""
        out = np.empty((len(t), 3))
        for i, (ctrl, (length, s)) in enumerate(zip(self.arcs, self.tables)):
            t0, t1 = (self.backswing_s, self.strike_s) if i == 0 else (self.strike_s, self.follow_s)
            sel = (t >= t0) & (t <= t1) if i == 0 else (t > t0) & (t <= t1)
            tau = (t[sel] - t0) / (t1 - t0)
            dur = t1 - t0
            sigma = self.speed * dur * (tau**3 - tau**4 / 2 if i == 0 else tau - tau**3 + tau**4 / 2)
            out[sel] = bezier(ctrl, np.interp(sigma, length, s))
        return out


def kick_swing(p: dict, ball: np.ndarray) -> KickSwing:
    """The two arcs from ``kick`` params: leave the backswing apex downward, cross the strike point along
    +x, arrive at the follow-through apex upward; each half lasts 2 * arc length / strike speed."""
    k = p["kick"]
    back = ball + np.array(k["backswing_offset"], float)
    strike = ball + np.array(k["strike_offset"], float)
    follow = ball + np.array(k["follow_offset"], float)
    pull = k["bezier_pull"]
    down = np.array([0.0, 0.0, back[2] - strike[2]])
    arc1 = np.array([back, back - pull * down, strike - pull * np.array([strike[0] - back[0], 0, 0]), strike])
    up = np.array([0.0, 0.0, follow[2] - strike[2]])
    arc2 = np.array([strike, strike + pull * np.array([follow[0] - strike[0], 0, 0]), follow - pull * up, follow])
    tables = (arc_length_table(arc1), arc_length_table(arc2))
    v = float(k["strike_speed"])
    t_s = float(k["strike_s"])
    return KickSwing(arcs=(arc1, arc2), tables=tables, backswing_s=t_s - 2 * tables[0][0][-1] / v, strike_s=t_s,
                     follow_s=t_s + 2 * tables[1][0][-1] / v, speed=v)


def _foot_track(foot: int, start: np.ndarray, swings: list[Swing], flat: float, clearance: float,
                t: np.ndarray) -> np.ndarray:
    """Ankle positions [T, 3] of a foot that only steps: xy min-jerk lift -> land, z a bump to ``clearance``."""
    xy_keys, z_keys, at = [(0.0, start[:2])], [(0.0, flat)], start[:2]
    for s in swings:
        if s.foot != foot:
            continue
        xy_keys += [(s.lift_s, at), (s.land_s, s.xy)]
        z_keys += [(s.lift_s, flat), ((s.lift_s + s.land_s) / 2, flat + clearance), (s.land_s, flat)]
        at = s.xy
    return np.concatenate([keyed_track(xy_keys, t), keyed_track(z_keys, t)], axis=1)


def _com_keys(p: dict, stand: StandPose, swings: list[Swing], kick: Swing, settle_s: float,
              start_s: float) -> list[tuple]:
    """CoM ground-projection keys (time, xy, velocity): over the stance foot (rear -> front) in each
    single support, the plant foot during the kick, between the feet at the start and after ``settle_s``.
    The forward (x) motion flows through the keys (``monotone_slopes``); the sideways sway stops at each
    key, like a walking CoM at the extremes of its sway."""
    c = p["com"]
    feet = [stand.feet[0, :2].copy(), stand.feet[1, :2].copy()]
    offset0 = stand.com[:2] - stand.feet[:, :2].mean(axis=0)
    keys = [(0.0, stand.com[:2]), (start_s, stand.com[:2])]
    for s in swings:
        stance = feet[1 - s.foot]
        inset = np.array([0.0, c["inset_y"] if s.foot == 0 else -c["inset_y"]])
        if s is kick:
            keys += [(s.lift_s, stance + [c["kick_x"], 0] + inset), (s.land_s, stance + [c["kick_x"], 0] + inset)]
        else:
            keys += [(s.lift_s, stance + [c["rear_x"], 0] + inset), (s.land_s, stance + [c["front_x"], 0] + inset)]
        feet[s.foot] = s.xy
    keys.append((settle_s, np.mean(feet, axis=0) + offset0))
    times, xy = np.array([k[0] for k in keys]), np.array([k[1] for k in keys])
    vx = monotone_slopes(times, xy[:, 0])
    return [(ti, v, [u, 0.0]) for ti, v, u in zip(times, xy, vx)]


def monotone_slopes(times: np.ndarray, values: np.ndarray) -> np.ndarray:
    """Key velocities that keep a track monotone between keys (Fritsch-Carlson: the harmonic mean of the
    neighbouring secant slopes where they agree in sign, else 0; 0 at the ends)."""
    d = np.diff(values) / np.diff(times)
    v = np.zeros_like(values)
    same = d[:-1] * d[1:] > 0
    v[1:-1][same] = 2.0 * d[:-1][same] * d[1:][same] / (d[:-1][same] + d[1:][same])
    return v


def _kick_foot_track(stand: StandPose, steps: list[Swing], kick: Swing, swing: KickSwing, clearance: float,
                     t: np.ndarray) -> np.ndarray:
    """Kick-foot ankle [T, 3]: the run-up steps, then lift to the backswing apex (min jerk), the strike arcs,
    lower to the landing spot (min jerk), stand."""
    flat = stand.flat_height
    track = _foot_track(kick.foot, stand.feet[kick.foot], steps, flat, clearance, t)
    last = np.array([*([stand.feet[kick.foot, :2]] + [s.xy for s in steps if s.foot == kick.foot])[-1], flat])
    land = np.array([*kick.xy, flat])
    back, follow = swing.position(np.array([swing.backswing_s, swing.follow_s]))
    air = keyed_track([(kick.lift_s, last), (swing.backswing_s, back), (swing.follow_s, follow),
                       (kick.land_s, land)], t)
    track = np.where(((t > kick.lift_s) & (t < kick.land_s))[:, None], air, track)
    arcs = (t >= swing.backswing_s) & (t <= swing.follow_s)
    track[arcs] = swing.position(t[arcs])
    track[t >= kick.land_s] = land
    return track


def _kick_foot_pitch(k: dict, kick: Swing, swing: KickSwing, t: np.ndarray) -> np.ndarray:
    """Kick-foot pitch [T]: flat, toe down at the backswing, ``strike_pitch`` at the strike (turning at the
    mean rate of the swing), toe up at the follow-through apex, flat on landing."""
    rate = (k["follow_pitch"] - k["backswing_pitch"]) / (swing.follow_s - swing.backswing_s)
    return keyed_track([(kick.lift_s, 0.0), (swing.backswing_s, k["backswing_pitch"]),
                        (swing.strike_s, k["strike_pitch"], rate), (swing.follow_s, k["follow_pitch"]),
                        (kick.land_s, 0.0)], t)[:, 0]


def _kick_orientation_cost(ik: dict, kick: Swing, swing: KickSwing, t: np.ndarray) -> np.ndarray:
    """Kick-foot orientation cost [T]: ``kick_foot_orientation_cost`` over the strike arcs, blended from
    and back to ``foot_orientation_cost`` over the lift and the landing."""
    foot, kicking = ik["foot_orientation_cost"], ik["kick_foot_orientation_cost"]
    return keyed_track([(kick.lift_s, foot), (swing.backswing_s, kicking), (swing.follow_s, kicking),
                        (kick.land_s, foot)], t)[:, 0]


def _pelvis_height(p: dict, stand: StandPose, first: Swing, last: Swing, t: np.ndarray) -> np.ndarray:
    """Pelvis height [T]: standing, ``height_drop`` lower from the first lift to the last landing."""
    z0, drop = stand.qpos[2], p["pelvis"]["height_drop"]
    return keyed_track([(p["run_up"]["start_s"], z0), (first.lift_s, z0 - drop), (last.land_s, z0 - drop),
                        (p["recovery"]["settle_s"], z0)], t)[:, 0]


def _posture(arms: dict, stand: StandPose, t: np.ndarray) -> np.ndarray:
    """Posture targets [T, 29]: the default pose plus the arm offsets, blended in and out around the kick."""
    from robonaldo.sim.scene.g1 import joint_names

    names = joint_names()
    unknown = sorted(set(arms["offsets"]) - set(names))
    if unknown:
        raise ValueError(f"synth_kick.yaml arms.offsets: unknown joints {unknown}; valid: {names}")
    offsets = np.array([arms["offsets"].get(n, 0.0) for n in names])
    blend = keyed_track([(arms["in_s"][0], 0.0), (arms["in_s"][1], 1.0), (arms["out_s"][0], 1.0),
                         (arms["out_s"][1], 0.0)], t)[:, 0]
    return stand.joint_pos[None] + blend[:, None] * offsets[None]


def plan_targets(p: dict, ball, stand: StandPose, fps: float = FPS) -> Targets:
    """The task-space plan of the whole clip (stand, run-up, plant, kick, recovery, stand)."""
    ball = np.asarray(ball, dtype=float)
    t = np.arange(p["num_frames"]) / fps
    steps, kick, recovery = footsteps(p, ball)
    swing = kick_swing(p, ball)
    if not kick.lift_s < swing.backswing_s or not swing.follow_s < kick.land_s:
        raise ValueError(f"synth_kick.yaml: the kick swing {swing.backswing_s:.3f}-{swing.follow_s:.3f} s must fit "
                         f"between kick.lift_s {kick.lift_s} and kick.land_s {kick.land_s}")
    swings, clearance = [*steps, kick, recovery], p["run_up"]["swing_height"]
    support = 1 - kick.foot
    foot_pos, foot_pitch = np.empty((len(t), 2, 3)), np.zeros((len(t), 2))
    foot_pos[:, support] = _foot_track(support, stand.feet[support], swings, stand.flat_height, clearance, t)
    foot_pos[:, kick.foot] = _kick_foot_track(stand, steps, kick, swing, clearance, t)
    foot_pitch[:, kick.foot] = _kick_foot_pitch(p["kick"], kick, swing, t)
    com_keys = _com_keys(p, stand, swings, kick, p["recovery"]["settle_s"], p["run_up"]["start_s"])
    return Targets(t=t, foot_pos=foot_pos, foot_pitch=foot_pitch,
                   com_xy=keyed_track(com_keys, t), pelvis_z=_pelvis_height(p, stand, steps[0], recovery, t),
                   posture=_posture(p["arms"], stand, t), kick_foot=kick.foot,
                   kick_orientation_cost=_kick_orientation_cost(p["ik"], kick, swing, t),
                   strike_frame=int(round(swing.strike_s * fps)))


# ---------------------------------------------------------------------------------------------------- IK

def joint_group(name: str) -> str:
    """'legs', 'waist' or 'arms' for a G1 joint name."""
    if name.startswith("waist"):
        return "waist"
    return "legs" if any(k in name for k in ("hip", "knee", "ankle")) else "arms"


def posture_costs(groups: dict) -> np.ndarray:
    """PostureTask cost per dof [6 + 29] (the free joint's entries are unused) from per-group costs."""
    from robonaldo.sim.scene.g1 import joint_names

    missing = {"legs", "waist", "arms"} - set(groups)
    if missing:
        raise ValueError(f"synth_kick.yaml ik.posture_cost needs legs, waist and arms; missing {sorted(missing)}")
    return np.concatenate([np.zeros(6), [float(groups[joint_group(n)]) for n in joint_names()]])


def soft_limited_model(factor: float):
    """A copy of the G1 model whose hinge ranges are the soft ranges of ``factor`` (``checks.soft_joint_range``):
    what mink's ConfigurationLimit keeps the IK inside."""
    import copy

    from robonaldo.motion.checks import soft_joint_range
    from robonaldo.motion.kinematics import g1_model
    from robonaldo.sim.scene.g1 import joint_names

    model = copy.deepcopy(g1_model())
    ids = [model.joint(n).id for n in joint_names()]
    model.jnt_range[ids] = soft_joint_range(joint_names(), factor, g1_model())
    return model


def solve_ik(targets: Targets, stand: StandPose, ik: dict, robot: RobotCfg, fps: float = FPS) -> np.ndarray:
    """Track ``targets`` frame by frame with mink (daqp) inside the soft joint ranges of
    robot.soft_joint_limit_factor (less ``ik.limit_margin``) and ``ik.velocity_limit_scale`` of the motor
    limits; feet robot.feet_bodies, upright root and robot.anchor_body. Returns qpos [T, 36]."""
    import mink

    from robonaldo.sim.scene.g1 import actuator_params, joint_names

    model = soft_limited_model(robot.soft_joint_limit_factor)
    cfg = mink.Configuration(model, stand.qpos.copy())
    feet = [mink.FrameTask(f, "body", position_cost=ik["foot_position_cost"],
                           orientation_cost=ik["foot_orientation_cost"]) for f in feet_of(robot)]
    pelvis = mink.FrameTask(root_body(model), "body", position_cost=[0.0, 0.0, ik["pelvis_height_cost"]],
                            orientation_cost=ik["pelvis_orientation_cost"])
    torso = mink.FrameTask(robot.anchor_body, "body", position_cost=0.0,
                           orientation_cost=ik["torso_orientation_cost"])
    com = mink.ComTask(cost=[ik["com_cost"], ik["com_cost"], 0.0])
    posture = mink.PostureTask(model, cost=posture_costs(ik["posture_cost"]))
    tasks = [*feet, pelvis, torso, com, posture]
    vmax = ik["velocity_limit_scale"] * actuator_params(robot).velocity_limit
    limits = [mink.ConfigurationLimit(model, min_distance_from_limits=ik["limit_margin"]),
              mink.VelocityLimit(model, dict(zip(joint_names(), vmax)))]
    upright = mink.SO3.identity()
    qpos = np.empty((len(targets.t), model.nq))
    dt = 1.0 / fps
    for i in range(len(targets.t)):
        for j, task in enumerate(feet):
            rot = mink.SO3.from_y_radians(float(targets.foot_pitch[i, j]))
            task.set_target(mink.SE3.from_rotation_and_translation(rot, targets.foot_pos[i, j]))
        feet[targets.kick_foot].set_orientation_cost(targets.kick_orientation_cost[i])
        pelvis.set_target(mink.SE3.from_rotation_and_translation(upright, np.array([0.0, 0.0, targets.pelvis_z[i]])))
        torso.set_target(mink.SE3.from_rotation(upright))
        com.set_target(np.array([*targets.com_xy[i], 0.0]))
        posture.set_target(np.concatenate([stand.qpos[:7], targets.posture[i]]))
        steps, step_dt = (ik["settle_iterations"], 1.0) if i == 0 else (ik["iterations"], dt / ik["iterations"])
        for _ in range(steps):
            v = mink.solve_ik(cfg, tasks, step_dt, "daqp", damping=ik["damping"], limits=limits)
            cfg.integrate_inplace(v, step_dt)
        qpos[i] = cfg.q
    return qpos


# ---------------------------------------------------------------------------------------------- the clip

def synthesize(params: Optional[dict] = None, *, robot: RobotCfg, ball, ball_radius: float, tau_kick: int,
               seed: int = 0) -> Motion:
    """The synthesized kick as a ``Motion``: ``robot`` (default pose, soft joint limit factor, feet, kick foot,
    anchor), ``ball`` the ball the plan aims at (the sole sweeps through its centre), ``ball_radius`` for the
    motion's own ``ball_nominal`` (the ball resting on the floor that the foot touches at the strike frame),
    ``tau_kick`` labelled. The CLI passes conf's ``robot``, ``scene.ball_nominal``, ``scene.ball_radius`` and
    conf/stage/3.yaml's ``planner.tau_kick``. ``seed`` 0 is the nominal (shipped) clip; another seed jitters
    the run-up footsteps and the strike speed by ``seed_jitter`` for variants."""
    p = load_params() if params is None else params
    if seed:
        p = jitter(p, seed)
    kicking = side_index(p["kick"]["side"], "kick.side")
    if feet_of(robot)[kicking] != robot.kick_foot:
        raise ValueError(f"synth_kick.yaml is a {SIDES[kicking]}-foot kick ({feet_of(robot)[kicking]}), but "
                         f"robot.kick_foot is {robot.kick_foot!r}")
    stand = stand_pose(robot)
    targets = plan_targets(p, ball, stand)
    qpos = solve_ik(targets, stand, p["ik"], robot)
    from robonaldo.motion.checks import set_ball_nominal
    from robonaldo.motion.kinematics import motion_from_trajectory

    motion = motion_from_trajectory(qpos[:, :3], qpos[:, 3:7], qpos[:, 7:], fps=FPS, tau_kick=int(tau_kick),
                                    kick_foot=robot.kick_foot,
                                    source=f"robonaldo motion synth (synth_kick.yaml, seed {seed})")
    motion.strike_frame = strike_frame(motion, targets.strike_frame)
    if not 0 <= motion.tau_kick < motion.strike_frame:
        raise ValueError(f"tau_kick {motion.tau_kick} must come before the strike frame {motion.strike_frame}")
    return set_ball_nominal(motion, ball_radius).validate("synthesized kick")


def strike_frame(motion: Motion, planned: int, search: int = 5) -> int:
    """The kick-foot peak-speed frame within ``search`` frames of the planned strike."""
    from robonaldo.motion.checks import kick_foot_speed

    lo = max(planned - search, 0)
    return lo + int(kick_foot_speed(motion)[lo:planned + search + 1].argmax())


def jitter(p: dict, seed: int) -> dict:
    """A copy of the params with the run-up landing spots and the strike speed perturbed uniformly by
    ``seed_jitter`` (footstep_xy m, strike_speed m/s)."""
    import copy

    rng = np.random.default_rng(seed)
    j = p["seed_jitter"]
    q = copy.deepcopy(p)
    for s in q["run_up"]["steps"]:
        s["xy"] = (np.array(s["xy"]) + rng.uniform(-1, 1, 2) * j["footstep_xy"]).tolist()
    q["kick"]["strike_speed"] = float(q["kick"]["strike_speed"] + rng.uniform(-1, 1) * j["strike_speed"])
    return q


def synth_command(out: Optional[Path] = None, seed: int = 0, *, robot: RobotCfg, ball, ball_radius: float,
                  tau_kick: int) -> tuple[Path, Motion]:
    """``robonaldo motion synth``: synthesize and save, by default into the user's motion cache as
    ``synth_kick_seed<seed>.npz`` (``motion=synth_kick_seed<seed>``). The packaged ``data/synth_kick.npz`` is
    never overwritten: it is what every checkpoint's ``motion=synth_kick`` means."""
    from robonaldo.motion.format import MotionFormatError
    from robonaldo.motion.paths import cached_motion_path

    out = Path(out) if out is not None else cached_motion_path(f"{NAME}_seed{seed}")
    if out.resolve() == shipped_path().resolve():
        raise MotionFormatError(f"--out {out} is the packaged {NAME}.npz, which trained checkpoints refer to; write "
                                "the new motion elsewhere (its tests regenerate it bit for bit)")
    from robonaldo.motion.importer import write_motion

    motion = synthesize(seed=seed, robot=robot, ball=ball, ball_radius=ball_radius, tau_kick=tau_kick)
    return write_motion(motion, out), motion   # atomic
