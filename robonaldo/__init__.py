"""RoboNaldo: a MuJoCo re-implementation of motion-guided curriculum RL for humanoid soccer shooting."""

import os

# Waiting OpenMP threads sleep rather than spin (robonaldo.threads): read by torch's OpenMP runtime when torch is
# first imported, so set here, before any robonaldo module imports it. An explicit setting wins.
os.environ.setdefault("OMP_WAIT_POLICY", "PASSIVE")

__version__ = "0.1.0"
