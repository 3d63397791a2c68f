"""Scene: the project's G1, the soccer ball, the goal plane and the sensors (paper appendix "Simulation")."""

from robonaldo.sim.scene.g1 import actuator_params, body_names, default_joint_pos, joint_names
from robonaldo.sim.scene.soccer import SensorBlock, SoccerScene, build_scene, reset_qpos

__all__ = ["SensorBlock", "SoccerScene", "actuator_params", "body_names", "build_scene", "default_joint_pos",
           "joint_names", "reset_qpos"]
