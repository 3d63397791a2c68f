"""Import a reference motion into the project's format: the official RoboNaldo npz or a retargeted CSV.

Both are permuted to MuJoCo depth-first order, resampled to 50 Hz (CSV), re-oriented so the pelvis starts
at x = y = 0 facing +x, and re-derived through the project's G1 (``motion_from_trajectory``: FK and
finite-difference velocities). For an npz the FK body positions are checked against the file's own
(re-oriented) body positions, which catches a wrong ``--order``.

Orders (official-robonaldo-code.md section 8): Isaac Lab lists bodies breadth-first over the kinematic
tree (children in MJCF order) and joint i drives body i + 1; MuJoCo lists them depth-first.
CSV (beyondmimic-in-mjlab.md section 10): no header; root xyz, root quaternion xyzw, 29 joint angles.
"""

from __future__ import annotations

import os
from collections import deque
from dataclasses import dataclass
from pathlib import Path
from typing import Optional

import numpy as np

from robonaldo.core.config import default_robot, default_scene
from robonaldo.motion.checks import joint_range_excess, peak_kick_foot_speed, set_ball_nominal
from robonaldo.motion.format import ARRAYS, FPS, Motion, MotionFormatError, readable_npz, validate_arrays
from robonaldo.motion.kinematics import motion_from_trajectory, quat_mul
from robonaldo.sim.scene.g1 import body_names, g1_table, joint_names

ORDERS = ("isaaclab", "mujoco")
CSV_COLUMNS = 3 + 4 + len(joint_names())
FK_TOLERANCE_M = 0.01  # FK vs file body positions; a wrong joint order gives decimetres
# A CSV does not carry its frame rate, so it is never assumed: csv_to_npz's default is 30 Hz, the official
# right_kick_reference.csv is 50 Hz (612 frames would become 1,019 at 30).
HARD_LIMIT_REFUSE_FRACTION = 0.05   # more frames than this outside the hard joint limits: the order is wrong


# --- orders -------------------------------------------------------------------------------------------

def isaaclab_body_names() -> list[str]:
    """The 30 bodies breadth-first from the pelvis, children in MJCF order."""
    bodies = g1_table()["bodies"]
    children: dict[str, list[str]] = {b["name"]: [] for b in bodies}
    roots = []
    for b in bodies:
        (children[b["parent"]] if b["parent"] else roots).append(b["name"])
    order, queue = [], deque(roots)
    while queue:
        name = queue.popleft()
        order.append(name)
        queue.extend(children[name])
    return order


def isaaclab_joint_names() -> list[str]:
    """Joint i drives Isaac Lab body i + 1."""
    joint_of = {b["name"]: b["joint"]["name"] for b in g1_table()["bodies"] if "joint" in b}
    return [joint_of[b] for b in isaaclab_body_names() if b in joint_of]


def mujoco_from(order: str) -> tuple[np.ndarray, np.ndarray]:
    """Index arrays (joints, bodies) with ``mujoco[i] = source[perm[i]]`` for a source in ``order``."""
    if order not in ORDERS:
        raise MotionFormatError(f"unknown order {order!r}; valid: {', '.join(ORDERS)}")
    if order == "mujoco":
        return np.arange(len(joint_names())), np.arange(len(body_names()))
    il_j, il_b = isaaclab_joint_names(), isaaclab_body_names()
    return np.array([il_j.index(n) for n in joint_names()]), np.array([il_b.index(n) for n in body_names()])


# --- geometry -----------------------------------------------------------------------------------------

def yaw_of(q: np.ndarray) -> np.ndarray:
    """Heading of wxyz quaternions: atan2(2(wz + xy), 1 - 2(y^2 + z^2))."""
    w, x, y, z = np.moveaxis(q, -1, 0)
    return np.arctan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))


def quat_from_yaw(yaw: float) -> np.ndarray:
    return np.array([np.cos(yaw / 2), 0.0, 0.0, np.sin(yaw / 2)])


def reorient_positions(p: np.ndarray, yaw: float, origin_xy: np.ndarray) -> np.ndarray:
    """Rotate positions [..., 3] about z by -yaw after moving ``origin_xy`` to x = y = 0; z is kept."""
    c, s = np.cos(yaw), np.sin(yaw)
    x, y = p[..., 0] - origin_xy[0], p[..., 1] - origin_xy[1]
    return np.stack([c * x + s * y, -s * x + c * y, p[..., 2]], axis=-1)


def reorient_quats(q: np.ndarray, yaw: float) -> np.ndarray:
    """Pre-multiply orientations [..., 4] by the rotation -yaw about z."""
    return quat_mul(np.broadcast_to(quat_from_yaw(-yaw), q.shape), q)


def slerp(q0: np.ndarray, q1: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Spherical interpolation of wxyz quaternions [T, 4] at fractions a [T] (shortest arc)."""
    dot = (q0 * q1).sum(-1)
    q1 = np.where(dot[:, None] < 0, -q1, q1)
    theta = np.arccos(np.clip(np.abs(dot), 0.0, 1.0))
    sin = np.sin(theta)
    small = sin < 1e-9
    safe = np.where(small, 1.0, sin)
    w0 = np.where(small, 1.0 - a, np.sin((1.0 - a) * theta) / safe)
    w1 = np.where(small, a, np.sin(a * theta) / safe)
    q = w0[:, None] * q0 + w1[:, None] * q1
    return q / np.linalg.norm(q, axis=-1, keepdims=True)


def resample(root_pos: np.ndarray, root_quat: np.ndarray, joint_pos: np.ndarray, fps_in: float,
             fps_out: float = FPS) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """To ``fps_out`` at times arange(0, (N-1)/fps_in, 1/fps_out) (endpoint excluded): lerp positions
    and joints, slerp the root quaternion (beyondmimic-in-mjlab section 10). Equal rates: unchanged."""
    if fps_in <= 0 or not np.isfinite(fps_in):
        raise MotionFormatError(f"input fps must be a positive number, got {fps_in}")
    if fps_in == fps_out:
        return root_pos, root_quat, joint_pos
    n = root_pos.shape[0]
    duration = (n - 1) / fps_in
    phase = np.arange(0.0, duration, 1.0 / fps_out) / duration * (n - 1)
    i0 = np.floor(phase).astype(int)
    i1 = np.minimum(i0 + 1, n - 1)
    a = phase - i0
    lerp = lambda x: x[i0] + a[:, None] * (x[i1] - x[i0])  # noqa: E731
    return lerp(root_pos), slerp(root_quat[i0], root_quat[i1], a), lerp(joint_pos)


# --- readers ------------------------------------------------------------------------------------------

def _require_file(path: Path) -> None:
    if not path.is_file():
        raise MotionFormatError(f"{path}: no such file")


def _read_official_arrays(path: Path) -> tuple[dict[str, np.ndarray], float]:
    """The arrays and fps, read whole (np.load is lazy: a CRC error or an object array shows on access)."""
    with np.load(path, allow_pickle=False) as z:
        missing = [k for k in (*ARRAYS, "fps") if k not in z.files]
        if missing:
            raise MotionFormatError(f"{path}: missing keys {missing}; an official motion npz has "
                                    f"{[*ARRAYS, 'fps']} (joints [T, 29], bodies [T, 30, 3|4], quaternions wxyz)")
        return {k: np.asarray(z[k], dtype=np.float64) for k in ARRAYS}, float(np.asarray(z["fps"]).reshape(-1)[0])


def read_official_npz(path: Path) -> dict[str, np.ndarray]:
    """The arrays of an official (BeyondMimic/RoboNaldo) npz, validated: shapes, finiteness, 50 Hz."""
    _require_file(path)
    with readable_npz(path):
        arrays, fps = _read_official_arrays(path)
    validate_arrays(arrays, str(path))
    if abs(fps - FPS) > 1e-6:
        raise MotionFormatError(f"{path}: fps is {fps:g}; an official npz is consumed at {FPS:g} Hz "
                                f"(import its CSV with --fps to resample)")
    return arrays


def read_csv(path: Path) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Root position [T, 3], root quaternion [T, 4] (converted xyzw -> wxyz) and joint angles [T, 29]."""
    _require_file(path)
    layout = f"{CSV_COLUMNS} columns, no header: root xyz (3), root quaternion xyzw (4), 29 joint angles (rad)"
    try:
        data = np.loadtxt(path, delimiter=",", ndmin=2)
    except ValueError as e:
        raise MotionFormatError(f"{path}: not a numeric CSV ({e}); expected {layout}") from None
    if data.shape[1] != CSV_COLUMNS:
        raise MotionFormatError(f"{path}: {data.shape[1]} columns, expected {layout}")
    if data.shape[0] < 2:
        raise MotionFormatError(f"{path}: a motion needs at least 2 rows, got {data.shape[0]}")
    bad = ~np.isfinite(data)
    if bad.any():
        row, col = np.argwhere(bad)[0]
        raise MotionFormatError(f"{path}: {int(bad.sum())} non-finite values "
                                f"(first at row {row + 1}, column {col + 1})")
    quat = data[:, [6, 3, 4, 5]]
    norm = np.linalg.norm(quat, axis=-1)
    if (norm < 0.5).any():
        raise MotionFormatError(f"{path}: root quaternion (columns 4-7, xyzw) is near zero at row "
                                f"{int(np.argmax(norm < 0.5)) + 1}")
    return data[:, 0:3], quat / norm[:, None], data[:, 7:]


# --- import -------------------------------------------------------------------------------------------

@dataclass
class ImportReport:
    motion: Motion
    source_heading_deg: float  # pelvis yaw at frame 0 in the file (removed)
    peak_foot_speed: float
    fk_error_m: Optional[float]  # max |FK - file| body position (npz only)
    soft_limit_factor: float     # the soft joint ranges checked (robot.soft_joint_limit_factor)
    soft_limit_frames: int       # frames with a joint outside its soft range
    soft_limit_worst: str        # the joint furthest outside
    soft_limit_excess: float     # rad, how far

    def summary(self) -> list[str]:
        m = self.motion
        fk = "n/a (CSV has no body positions)" if self.fk_error_m is None else f"{self.fk_error_m:.2e} m"
        soft = "none outside"
        if self.soft_limit_frames:
            soft = (f"{self.soft_limit_frames} frames outside, worst {self.soft_limit_worst} "
                    f"{self.soft_limit_excess:+.4f} rad")
        ball = ", ".join(f"{v:.3f}" for v in m.ball_nominal)
        return [f"source: {m.source}", f"frames: {m.num_frames} at {m.fps:g} Hz ({m.duration_s:.2f} s)",
                f"start heading: {self.source_heading_deg:+.1f} deg -> +x",
                f"strike frame: {m.strike_frame} ({m.strike_frame / m.fps:.2f} s), peak {m.kick_foot} speed "
                f"{self.peak_foot_speed:.2f} m/s", f"tau_kick: {m.tau_kick}",
                f"ball nominal: ({ball}) m, r {m.ball_radius:g} m: touches the foot at the strike",
                f"soft joint limits (x{self.soft_limit_factor:g}): {soft}",
                f"FK body position error: {fk}"]


def motion_from_root_and_joints(root_pos: np.ndarray, root_quat: np.ndarray, joint_pos: np.ndarray, *, source: str,
                                tau_kick: Optional[int],
                                kick_foot: Optional[str] = None,
                                ball_radius: Optional[float] = None) -> tuple[Motion, float, np.ndarray, float]:
    """Re-orient (start at x = y = 0 facing +x), FK, label strike frame and tau_kick (None or beyond the
    clip: unknown, -1), and place the ball (``checks.set_ball_nominal`` for a ``ball_radius`` ball, default the
    packaged scene's). ``kick_foot`` None: the format's default. The CLI passes conf's stage-3
    ``planner.tau_kick``, ``robot.kick_foot`` and ``scene.ball_radius``. Returns (motion, removed yaw, removed
    xy offset, peak kick-foot speed)."""
    tau = -1 if tau_kick is None else tau_kick
    yaw, origin = float(yaw_of(root_quat[0])), root_pos[0, :2].copy()
    foot = {} if kick_foot is None else {"kick_foot": kick_foot}
    motion = motion_from_trajectory(reorient_positions(root_pos, yaw, origin), reorient_quats(root_quat, yaw),
                                    joint_pos, fps=FPS, source=source, **foot,
                                    tau_kick=tau if 0 <= tau < joint_pos.shape[0] else -1)
    peak, motion.strike_frame = peak_kick_foot_speed(motion)
    set_ball_nominal(motion, default_scene().ball_radius if ball_radius is None else ball_radius)
    return motion.validate(source), yaw, origin, peak


def soft_limit_figures(motion: Motion, factor: Optional[float]) -> dict:
    """The ``ImportReport`` soft-limit fields for ``factor`` (default: the packaged robot's
    soft_joint_limit_factor; the CLI passes conf's)."""
    factor = default_robot().soft_joint_limit_factor if factor is None else factor
    excess = joint_range_excess(motion, factor=factor)
    worst = int(excess.max(0).argmax())
    return {"soft_limit_factor": float(factor), "soft_limit_frames": int((excess > 0).any(1).sum()),
            "soft_limit_worst": motion.joint_names[worst], "soft_limit_excess": float(excess[:, worst].max())}


def import_npz(path: str | Path, order: str = "isaaclab", *, tau_kick: Optional[int] = None,
               kick_foot: Optional[str] = None, source: Optional[str] = None,
               tolerance_m: float = FK_TOLERANCE_M, soft_limit_factor: Optional[float] = None,
               ball_radius: Optional[float] = None) -> ImportReport:
    """An official npz: permute, re-orient, FK, and check FK against the file's re-oriented body positions.
    ``soft_limit_factor``, ``ball_radius``: the soft joint ranges reported and the ball placed (see above)."""
    path = Path(path)
    jperm, bperm = mujoco_from(order)
    src = read_official_npz(path)
    body_pos, body_quat = src["body_pos_w"][:, bperm], src["body_quat_w"][:, bperm]
    root = body_names().index(default_robot().root_body)
    motion, yaw, origin, peak = motion_from_root_and_joints(
        body_pos[:, root], body_quat[:, root], src["joint_pos"][:, jperm], source=source or path.name,
        tau_kick=tau_kick, kick_foot=kick_foot, ball_radius=ball_radius)
    err = np.linalg.norm(motion.body_pos_w - reorient_positions(body_pos, yaw, origin), axis=-1)
    worst = float(err.max())
    if worst > tolerance_m:
        t, b = np.unravel_index(np.argmax(err), err.shape)
        other = [o for o in ORDERS if o != order][0]
        raise MotionFormatError(f"{path}: FK of the joint angles misses the file's body positions by {worst:.3f} m "
                                f"(frame {t}, {body_names()[b]}; tolerance {tolerance_m} m): the file is not in "
                                f"{order!r} order (try --order {other})")
    return ImportReport(motion, float(np.degrees(yaw)), peak, worst, **soft_limit_figures(motion, soft_limit_factor))


def import_csv(path: str | Path, order: str = "isaaclab", fps: Optional[float] = None, *,
               tau_kick: Optional[int] = None, kick_foot: Optional[str] = None, source: Optional[str] = None,
               soft_limit_factor: Optional[float] = None, ball_radius: Optional[float] = None) -> ImportReport:
    """A retargeted CSV at ``fps`` (required: a CSV has no frame rate): permute joints, resample to 50 Hz,
    re-orient, FK. A joint order that puts many frames outside the hard joint limits is refused, naming the order
    that fits (a CSV has no body positions to check FK against)."""
    path = Path(path)
    mujoco_from(order)  # a valid order name, before the file is read
    rows = read_csv(path)
    if fps is None:
        raise MotionFormatError(f"{path}: a CSV does not say its frame rate; pass --fps (the official "
                                "right_kick_reference.csv is 50, csv_to_npz's default 30)")
    root_pos, root_quat, joints = resample(*rows, fps_in=fps)

    def build(o: str):
        jperm, _ = mujoco_from(o)
        return motion_from_root_and_joints(root_pos, root_quat, joints[:, jperm], source=source or path.name,
                                           tau_kick=tau_kick, kick_foot=kick_foot, ball_radius=ball_radius)

    def outside(m: Motion) -> int:
        return int((joint_range_excess(m, factor=1.0) > 0).any(1).sum())

    motion, yaw, _, peak = build(order)
    bad = outside(motion)
    if bad > HARD_LIMIT_REFUSE_FRACTION * motion.num_frames:
        other = [o for o in ORDERS if o != order][0]
        bad_other = outside(build(other)[0])
        hint = (f"in {other!r} order {bad_other} do: the file is likely in {other!r} order (try --order {other})"
                if bad_other < bad else f"in {other!r} order {bad_other} do; check the file's joint columns")
        raise MotionFormatError(f"{path}: {bad} of {motion.num_frames} frames leave the hard joint limits in "
                                f"{order!r} order; {hint}")
    return ImportReport(motion, float(np.degrees(yaw)), peak, None, **soft_limit_figures(motion, soft_limit_factor))


def import_motion(path: str | Path, order: str = "isaaclab", fps: Optional[float] = None, *,
                  tau_kick: Optional[int] = None, kick_foot: Optional[str] = None, source: Optional[str] = None,
                  soft_limit_factor: Optional[float] = None, ball_radius: Optional[float] = None) -> ImportReport:
    """Dispatch on the suffix: ``.npz`` (official format) or ``.csv`` (``fps``: its frame rate)."""
    path = Path(path)
    kw = dict(tau_kick=tau_kick, kick_foot=kick_foot, source=source, soft_limit_factor=soft_limit_factor,
              ball_radius=ball_radius)
    if path.suffix == ".npz":
        if fps is not None:
            raise MotionFormatError(f"{path}: an npz carries its own fps; --fps is the frame rate of a CSV")
        return import_npz(path, order, **kw)
    if path.suffix == ".csv":
        return import_csv(path, order, fps, **kw)
    _require_file(path)
    raise MotionFormatError(f"{path}: unknown motion file type {path.suffix!r}; valid: .npz (official), .csv")


def write_motion(motion: Motion, out: str | Path) -> Path:
    """Save atomically (a partial write never replaces ``out``)."""
    out = Path(out)
    if out.suffix != ".npz":
        raise MotionFormatError(f"{out}: a motion file must end in .npz")
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.stem}.partial.npz")
    try:
        motion.save(tmp)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    return out
