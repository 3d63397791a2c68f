"""The Unitree G1 29-DOF, composed with ``mujoco.MjSpec`` from ``g1.yaml`` (no meshes).

Actuators follow BeyondMimic: position actuators with K = armature * w_n^2 and D = 2 * zeta * armature * w_n,
force-limited to the motor effort; action scale = factor * effort / K.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass
from functools import lru_cache
from importlib import resources

import mujoco
import numpy as np
import yaml

from robonaldo.core.config import RobotCfg

COLLISION_RGBA = (0.55, 0.58, 0.62, 1.0)
FOOT_RGBA = (0.15, 0.15, 0.15, 1.0)


@lru_cache(maxsize=1)
def g1_table() -> dict:
    with resources.files("robonaldo.sim.scene").joinpath("g1.yaml").open() as f:
        return yaml.safe_load(f)


def joint_names() -> list[str]:
    """The 29 hinge joints in MuJoCo depth-first order."""
    return [b["joint"]["name"] for b in g1_table()["bodies"] if "joint" in b]


def body_names() -> list[str]:
    """The 30 robot bodies in MuJoCo depth-first order (world excluded)."""
    return [b["name"] for b in g1_table()["bodies"]]


def motor_of(joint: str) -> str:
    key = re.sub(r"^(left|right)_|_joint$", "", joint)
    return g1_table()["joint_motor"][key]


@dataclass(frozen=True)
class ActuatorParams:
    """Per-joint actuator figures, in joint order."""

    armature: np.ndarray
    stiffness: np.ndarray
    damping: np.ndarray
    effort: np.ndarray
    velocity_limit: np.ndarray
    action_scale: np.ndarray


def actuator_params(robot: RobotCfg) -> ActuatorParams:
    motors = g1_table()["motors"]
    w_n = 2.0 * math.pi * robot.natural_frequency_hz
    arm = np.array([motors[motor_of(j)]["armature"] for j in joint_names()])
    effort = np.array([motors[motor_of(j)]["effort"] for j in joint_names()])
    vel = np.array([motors[motor_of(j)]["velocity"] for j in joint_names()])
    k = arm * w_n**2
    d = 2.0 * robot.damping_ratio * arm * w_n
    return ActuatorParams(arm, k, d, effort, vel, robot.action_scale_factor * effort / k)


def build_g1(spec: mujoco.MjSpec, robot: RobotCfg) -> None:
    """Add the G1 (bodies, joints, collision geoms, sites, position actuators) to ``spec``'s world."""
    table = g1_table()
    foot = re.compile(table["foot_geom_pattern"])
    spec.add_default("g1", spec.default)
    bodies: dict[str, mujoco.MjsBody] = {}
    for b in table["bodies"]:
        parent = spec.worldbody if b["parent"] is None else bodies[b["parent"]]
        pos = list(b.get("pos", [0.0, 0.0, 0.0]))
        if b["parent"] is None:
            pos[2] = robot.init_height
        body = parent.add_body(name=b["name"], pos=pos, quat=b.get("quat", [1.0, 0.0, 0.0, 0.0]))
        inr = b["inertial"]
        body.ipos, body.iquat, body.mass, body.inertia = inr["pos"], inr["quat"], inr["mass"], inr["diaginertia"]
        body.explicitinertial = True
        if b["parent"] is None:
            body.add_freejoint(name="floating_base_joint")
        if "joint" in b:
            j = b["joint"]
            body.add_joint(name=j["name"], type=mujoco.mjtJoint.mjJNT_HINGE, axis=j["axis"], range=j["range"],
                           limited=mujoco.mjtLimited.mjLIMITED_TRUE)
        for g in b.get("geoms", []):
            is_foot = bool(foot.match(g["name"]))
            gtype = mujoco.mjtGeom.mjGEOM_SPHERE if g["type"] == "sphere" else mujoco.mjtGeom.mjGEOM_CAPSULE
            geom = body.add_geom(name=g["name"], type=gtype, contype=1, conaffinity=1,
                                 rgba=FOOT_RGBA if is_foot else COLLISION_RGBA)
            size = list(g["size"]) + [0.0] * (3 - len(g["size"]))
            geom.size = size
            if "fromto" in g:
                geom.fromto = g["fromto"]
            if "pos" in g:
                geom.pos = g["pos"]
            if is_foot:
                geom.condim, geom.priority = 3, 1
                geom.friction = [table["foot_friction"], 0.005, 0.0001]
            else:
                geom.condim = 1
        for s in b.get("sites", []):
            body.add_site(name=s["name"], pos=s["pos"], size=[0.01, 0.0, 0.0], group=5)
        bodies[b["name"]] = body
    for b1, b2 in table["contact_exclude"]:
        spec.add_exclude(bodyname1=b1, bodyname2=b2)

    act = actuator_params(robot)
    for i, name in enumerate(joint_names()):
        spec.joint(name).armature = float(act.armature[i])
        a = spec.add_actuator(name=name.removesuffix("_joint"), target=name,
                              trntype=mujoco.mjtTrn.mjTRN_JOINT)
        a.gaintype = mujoco.mjtGain.mjGAIN_FIXED
        a.biastype = mujoco.mjtBias.mjBIAS_AFFINE
        a.gainprm[0] = act.stiffness[i]
        a.biasprm[0], a.biasprm[1], a.biasprm[2] = 0.0, -act.stiffness[i], -act.damping[i]
        a.forcelimited = mujoco.mjtLimited.mjLIMITED_TRUE
        a.forcerange = [-act.effort[i], act.effort[i]]
        a.ctrllimited = mujoco.mjtLimited.mjLIMITED_FALSE


def default_joint_pos(robot: RobotCfg) -> np.ndarray:
    names = joint_names()
    unknown = sorted(set(robot.default_joint_pos) - set(names))
    if unknown:
        raise ValueError(f"robot.default_joint_pos names unknown joints {unknown}; valid: {names}")
    return np.array([robot.default_joint_pos.get(n, 0.0) for n in names])
