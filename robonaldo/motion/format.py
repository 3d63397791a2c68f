"""The reference-motion file: RoboNaldo/BeyondMimic npz at 50 Hz, stored in the project's MuJoCo
(depth-first) joint and body order, with metadata.

Arrays: ``joint_pos``, ``joint_vel`` [T, 29]; ``body_pos_w``, ``body_lin_vel_w``, ``body_ang_vel_w`` [T, 30, 3];
``body_quat_w`` [T, 30, 4] (wxyz), all world frame, robot starting to face +x.
Metadata: ``fps``, ``joint_names``, ``body_names``, ``source``, ``strike_frame``, ``tau_kick`` (the
locomotion-to-kick boundary frame), ``kick_foot``, and the ball the motion was made for:
``ball_nominal`` [3] (m, the motion's own world frame, like ``body_pos_w``): the centre of a ball of radius
``ball_radius`` resting on the floor and touching the kick foot's sole capsules at ``strike_frame``, ahead of
the foot along its horizontal direction of travel (``checks.strike_ball_position``). Files written before
these two fields get them derived on load, for the scene schema's ball radius (``SceneCfg.ball_radius``),
and ``ball_nominal_derived`` says so.
"""

from __future__ import annotations

import contextlib
from dataclasses import dataclass, field
from pathlib import Path
from typing import Iterator, Optional

import numpy as np

from robonaldo.sim.scene.g1 import body_names as g1_body_names
from robonaldo.sim.scene.g1 import joint_names as g1_joint_names

FPS = 50.0
ARRAYS = ("joint_pos", "joint_vel", "body_pos_w", "body_quat_w", "body_lin_vel_w", "body_ang_vel_w")


class MotionFormatError(ValueError):
    """A motion file that is missing, malformed or inconsistent; the message says what and where."""


@dataclass
class Motion:
    joint_pos: np.ndarray
    joint_vel: np.ndarray
    body_pos_w: np.ndarray
    body_quat_w: np.ndarray
    body_lin_vel_w: np.ndarray
    body_ang_vel_w: np.ndarray
    fps: float = FPS
    joint_names: list[str] = field(default_factory=g1_joint_names)
    body_names: list[str] = field(default_factory=g1_body_names)
    source: str = ""
    strike_frame: int = -1
    tau_kick: int = -1
    kick_foot: str = field(default_factory=lambda: _default_kick_foot())
    ball_nominal: Optional[np.ndarray] = None  # [3] m, motion frame; None: not derived yet
    ball_radius: Optional[float] = None        # m, the ball ``ball_nominal`` was derived for
    ball_nominal_derived: bool = False         # True: the file had no ball_nominal, it was derived on load

    @property
    def num_frames(self) -> int:
        return int(self.joint_pos.shape[0])

    @property
    def duration_s(self) -> float:
        return (self.num_frames - 1) / self.fps

    def validate(self, where: str = "motion") -> "Motion":
        validate_arrays({k: getattr(self, k) for k in ARRAYS}, where)
        if abs(self.fps - FPS) > 1e-6:
            raise MotionFormatError(f"{where}: fps is {self.fps}, the environment consumes one frame per 50 Hz "
                                    f"control step; resample to {FPS:g} Hz (robonaldo motion import --fps)")
        if list(self.joint_names) != g1_joint_names():
            raise MotionFormatError(f"{where}: joint_names are not the project's MuJoCo order; expected "
                                    f"{g1_joint_names()}, got {list(self.joint_names)}")
        if list(self.body_names) != g1_body_names():
            raise MotionFormatError(f"{where}: body_names are not the project's MuJoCo order; expected "
                                    f"{g1_body_names()}, got {list(self.body_names)}")
        t = self.num_frames
        for key in ("strike_frame", "tau_kick"):
            v = getattr(self, key)
            if not (-1 <= v < t):
                raise MotionFormatError(f"{where}: {key}={v} is outside the clip's frames [0, {t - 1}] (or -1: unknown)")
        if self.kick_foot not in self.body_names:
            raise MotionFormatError(f"{where}: kick_foot {self.kick_foot!r} is not a body; valid: {self.body_names}")
        if (self.ball_nominal is None) != (self.ball_radius is None):
            raise MotionFormatError(f"{where}: ball_nominal and ball_radius go together (got ball_nominal="
                                    f"{self.ball_nominal}, ball_radius={self.ball_radius})")
        if self.ball_nominal is not None:
            ball = np.asarray(self.ball_nominal, dtype=float)
            if ball.shape != (3,) or not np.isfinite(ball).all():
                raise MotionFormatError(f"{where}: ball_nominal must be 3 finite numbers (x, y, z in m), got {ball}")
            if not (np.isfinite(self.ball_radius) and self.ball_radius > 0):
                raise MotionFormatError(f"{where}: ball_radius must be a positive length (m), got {self.ball_radius}")
        return self

    def save(self, path: str | Path) -> Path:
        self.validate(str(path))
        path = Path(path)
        path.parent.mkdir(parents=True, exist_ok=True)
        np.savez(path, **{k: getattr(self, k).astype(np.float32) for k in ARRAYS},
                 fps=np.array([self.fps], dtype=np.float32), joint_names=np.array(self.joint_names),
                 body_names=np.array(self.body_names), source=np.array(self.source),
                 strike_frame=np.array(self.strike_frame), tau_kick=np.array(self.tau_kick),
                 kick_foot=np.array(self.kick_foot),
                 **({} if self.ball_nominal is None else
                    {"ball_nominal": np.asarray(self.ball_nominal, dtype=np.float64),
                     "ball_radius": np.array(float(self.ball_radius))}))
        return path

    @classmethod
    def load(cls, path: str | Path) -> "Motion":
        path = Path(path)
        if not path.exists():
            raise MotionFormatError(f"motion file {path} does not exist")
        with readable_npz(path, "; a torn or altered file: import, fetch or synthesize it again"):
            arrays, meta, stored = _read_npz(path)
        validate_arrays(arrays, str(path))
        return cls(**arrays, **meta).validate(str(path))   # without ball_nominal: paths.read_motion derives it


@contextlib.contextmanager
def readable_npz(path: Path, advice: str = "") -> Iterator[None]:
    """Reading an npz in the block: its zip, CRC or pickle errors (an object array) become one
    ``MotionFormatError`` naming the file (np.load is lazy, so read the arrays inside the block)."""
    try:
        yield
    except MotionFormatError:
        raise
    except Exception as e:  # noqa: BLE001 - whatever numpy's zip reader raises: say which file
        raise MotionFormatError(f"{path}: not a readable npz file ({type(e).__name__}: "
                                f"{(str(e).splitlines() or [''])[0]}){advice}") from None


def _read_npz(path: Path) -> tuple[dict, dict, bool]:
    """The arrays, metadata and whether ``ball_nominal`` is stored, read whole (so a CRC error shows here)."""
    z = np.load(path, allow_pickle=False)
    with z:
        missing = [k for k in (*ARRAYS, "fps", "joint_names", "body_names") if k not in z.files]
        if missing:
            hint = (" (an official Isaac Lab npz? import it: robonaldo motion import FILE --order isaaclab)"
                    if "joint_names" in missing and not set(ARRAYS) - set(z.files) else "")
            raise MotionFormatError(f"{path}: missing keys {missing}; a motion file has {list(ARRAYS)} "
                                    f"and metadata fps, joint_names, body_names{hint}")
        arrays = {k: np.asarray(z[k], dtype=np.float64) for k in ARRAYS}
        meta = {
            "fps": float(np.asarray(z["fps"]).reshape(-1)[0]),
            "joint_names": [str(s) for s in z["joint_names"]],
            "body_names": [str(s) for s in z["body_names"]],
            "source": str(z["source"]) if "source" in z.files else "",
            "strike_frame": int(z["strike_frame"]) if "strike_frame" in z.files else -1,
            "tau_kick": int(z["tau_kick"]) if "tau_kick" in z.files else -1,
            "kick_foot": str(z["kick_foot"]) if "kick_foot" in z.files else _default_kick_foot(),
        }
        stored = "ball_nominal" in z.files and "ball_radius" in z.files
        if stored:
            meta["ball_nominal"] = np.asarray(z["ball_nominal"], dtype=np.float64).reshape(-1)
            meta["ball_radius"] = float(z["ball_radius"])
    return arrays, meta, stored


def validate_arrays(arrays: dict[str, np.ndarray], where: str) -> None:
    """Shapes [T, 29] / [T, 30, 3|4], T >= 2, all finite, unit quaternions."""
    t = arrays["joint_pos"].shape[0] if arrays["joint_pos"].ndim >= 1 else 0
    nj, nb = len(g1_joint_names()), len(g1_body_names())
    expect = {"joint_pos": (t, nj), "joint_vel": (t, nj), "body_pos_w": (t, nb, 3), "body_quat_w": (t, nb, 4),
              "body_lin_vel_w": (t, nb, 3), "body_ang_vel_w": (t, nb, 3)}
    for k, shape in expect.items():
        if arrays[k].shape != shape:
            raise MotionFormatError(f"{where}: {k} has shape {arrays[k].shape}, expected {shape} "
                                    f"(T frames, {nj} joints, {nb} bodies)")
    if t < 2:
        raise MotionFormatError(f"{where}: a motion needs at least 2 frames, got {t}")
    for k in ARRAYS:
        bad = ~np.isfinite(arrays[k])
        if bad.any():
            frame = int(np.argwhere(bad)[0][0])
            raise MotionFormatError(f"{where}: {k} has {int(bad.sum())} non-finite values (first at frame {frame})")
    norms = np.linalg.norm(arrays["body_quat_w"], axis=-1)
    if np.abs(norms - 1.0).max() > 1e-3:
        frame = int(np.argwhere(np.abs(norms - 1.0) > 1e-3)[0][0])
        raise MotionFormatError(f"{where}: body_quat_w is not unit-norm (first at frame {frame}); quaternions are wxyz")


def _default_kick_foot() -> str:
    """The packaged robot's kick foot (conf/robot/g1.yaml), for motions that do not name one."""
    from robonaldo.core.config import default_robot

    return default_robot().kick_foot
