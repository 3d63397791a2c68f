"""Reference motions: the file format, import, synthesis, inspection and the batched motion library. Imports core
and the simulator's scene (the G1's bodies and joints, forward kinematics)."""

from robonaldo.motion.format import Motion, MotionFormatError

__all__ = ["Motion", "MotionFormatError"]
