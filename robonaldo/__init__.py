"""RoboNaldo: a MuJoCo re-implementation of motion-guided curriculum RL for humanoid soccer shooting."""

import os

# Waiting OpenMP threads spin briefly, then sleep (robonaldo.threads): read by torch's OpenMP runtime (libgomp) when
# torch is first imported, so set here, before any robonaldo module imports it. An explicit setting of either wins.
if "OMP_WAIT_POLICY" not in os.environ and "GOMP_SPINCOUNT" not in os.environ:
    os.environ["GOMP_SPINCOUNT"] = "10000"

__version__ = "0.1.0"
