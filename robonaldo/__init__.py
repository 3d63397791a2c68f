"""RoboNaldo: a MuJoCo re-implementation of motion-guided curriculum RL for humanoid soccer shooting."""

from robonaldo.core.threads import set_openmp_wait

# Waiting OpenMP threads spin briefly, then sleep: read by torch's OpenMP runtime (libgomp) when torch is first
# imported, so set here, before any robonaldo module imports it. An explicit setting wins.
set_openmp_wait()

__version__ = "0.1.0"
