"""RoboNaldo: a MuJoCo re-implementation of motion-guided curriculum RL for humanoid soccer shooting."""

__version__ = "0.1.0"
