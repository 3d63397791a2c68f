"""Where a configured motion lives: an explicit file, the packaged data, or the user cache."""

from __future__ import annotations

import os
from importlib import resources
from pathlib import Path

from robonaldo.core.config import MotionCfg
from robonaldo.motion.format import Motion, MotionFormatError

CACHE_ENV = "ROBONALDO_CACHE"
FETCHABLE = ("right_kick",)


def cache_dir() -> Path:
    """``$ROBONALDO_CACHE`` if set, else ``~/.cache/robonaldo``."""
    env = os.environ.get(CACHE_ENV)
    return Path(env).expanduser() if env else Path.home() / ".cache" / "robonaldo"


def cached_motion_path(name: str) -> Path:
    return cache_dir() / "motions" / f"{name}.npz"


def packaged_motion_path(name: str) -> Path:
    return Path(str(resources.files("robonaldo.motion").joinpath("data", f"{name}.npz")))


def resolve_motion_path(motion_cfg: MotionCfg) -> Path:
    """``motion.file`` if set, else the packaged ``robonaldo/motion/data/<name>.npz``, else the cached
    ``<cache>/motions/<name>.npz``."""
    if motion_cfg.file:
        path = Path(motion_cfg.file).expanduser()
        if not path.is_file():
            raise MotionFormatError(f"motion.file={motion_cfg.file} does not exist")
        return path
    return named_motion_path(motion_cfg.name, from_config=True)


def named_motion_path(name: str, from_config: bool = False) -> Path:
    """The packaged ``robonaldo/motion/data/<name>.npz``, else the cached ``<cache>/motions/<name>.npz``; the error
    of a missing one also points at ``motion.file`` where the name came from the config."""
    candidates = [packaged_motion_path(name), cached_motion_path(name)]
    for path in candidates:
        if path.is_file():
            return path
    how = ("fetch it: robonaldo motion fetch (offline: download right_kick.npz elsewhere and run robonaldo motion "
           "import right_kick.npz --order isaaclab --name right_kick)" if name in FETCHABLE
           else "make it: robonaldo motion synth, or robonaldo motion import FILE --name " + name)
    unset, or_file = (" (motion.file is unset)", ", or set motion.file=PATH") if from_config else ("", "")
    raise MotionFormatError(f"motion {name!r} not found; searched {', '.join(map(str, candidates))}{unset}; "
                            f"{how}{or_file}")


def read_motion(path: str | Path) -> Motion:
    """``Motion.load``, and for a file from before the ``ball_nominal`` field, the nominal ball derived for the scene
    schema's ball radius (``checks.set_ball_nominal``; none for a kick foot without sole capsules)."""
    from robonaldo.core.config import default_scene
    from robonaldo.motion.checks import set_ball_nominal

    motion = Motion.load(path)
    if motion.ball_nominal is None:
        try:
            set_ball_nominal(motion, default_scene().ball_radius)
            motion.ball_nominal_derived = True
        except ValueError:  # a kick foot without sole capsules: no ball (MotionLibrary.ball_nominal says so)
            motion.ball_nominal, motion.ball_radius = None, None
    return motion


def load_motion(motion_cfg: MotionCfg) -> Motion:
    return read_motion(resolve_motion_path(motion_cfg))
