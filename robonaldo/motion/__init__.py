"""Reference motions: the file format, import, synthesis, inspection and the batched motion library."""

from robonaldo.motion.format import Motion, MotionFormatError

__all__ = ["Motion", "MotionFormatError"]
