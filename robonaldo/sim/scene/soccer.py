"""The soccer scene: floor, G1, ball, goal plane with its target area, target marker, and the sensors
that give every per-step quantity in one batched read (paper appendix "Simulation")."""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np
import torch

from robonaldo.core.config import RobotCfg, SceneCfg, SimCfg
from robonaldo.sim.scene.g1 import build_g1, joint_names

BALL = "ball"
FLOOR = "floor"
TARGET = "target"

_INTEGRATORS = {"implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST, "euler": mujoco.mjtIntegrator.mjINT_EULER,
                "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT, "rk4": mujoco.mjtIntegrator.mjINT_RK4}
_CONES = {"pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL, "elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC}
_SOLVERS = {"newton": mujoco.mjtSolver.mjSOL_NEWTON, "cg": mujoco.mjtSolver.mjSOL_CG, "pgs": mujoco.mjtSolver.mjSOL_PGS}

# contact sensor intprm: [data bits (found=1, force=2), reduce (netforce=3), num]
_CONTACT_FOUND_FORCE_NET = [3, 3, 1]


@dataclass(frozen=True)
class SensorBlock:
    """A contiguous run of ``count`` sensors of ``dim`` values each, starting at ``start`` in sensordata."""

    start: int
    count: int
    dim: int

    @property
    def stop(self) -> int:
        return self.start + self.count * self.dim


@dataclass
class SceneReading:
    """One batched read of the scene's sensors, decoded (float32 on the reader's device)."""

    body_pos_w: torch.Tensor         # [N, B, 3] tracked bodies, in robot.tracked_bodies order
    body_quat_w: torch.Tensor        # [N, B, 4] wxyz
    body_lin_vel_w: torch.Tensor     # [N, B, 3]
    body_ang_vel_w: torch.Tensor     # [N, B, 3]
    imu_ang_vel: torch.Tensor        # [N, 3] gyro, IMU frame
    imu_lin_vel: torch.Tensor        # [N, 3] velocimeter, IMU frame
    ball_pos: torch.Tensor           # [N, 3]
    ball_vel: torch.Tensor           # [N, 3]
    feet_floor_contact: torch.Tensor  # [N, 2] bool, robot.feet_bodies order
    undesired_contact: torch.Tensor  # [N] bool: a robot-floor contact other than feet and hands
    kick_contact_found: torch.Tensor  # [N] bool: kick foot touched the ball in any substep of the last step
    kick_contact_force: torch.Tensor  # [N] largest kick-foot/ball net force over those substeps


@dataclass
class BodyStates:
    """Tracked-body states in the world frame: [N, B, .], plus the anchor (torso); the environment's, and the
    deploy loop's by forward kinematics."""

    body_pos_w: torch.Tensor
    body_quat_w: torch.Tensor
    body_lin_vel_w: torch.Tensor
    body_ang_vel_w: torch.Tensor
    anchor_idx: int
    derived: dict = field(default_factory=dict, repr=False)   # quantities computed once per reading (cleared on a re-read)

    @property
    def anchor_pos_w(self) -> torch.Tensor:
        return self.body_pos_w[:, self.anchor_idx]

    @property
    def anchor_quat_w(self) -> torch.Tensor:
        return self.body_quat_w[:, self.anchor_idx]


@dataclass
class SceneLayout:
    """Where everything is: the sensor blocks of sensordata and the name-to-index maps of the robot's bodies.
    The only place that decodes sensors or turns a body name into an index."""

    blocks: dict[str, SensorBlock]
    tracked_bodies: list[str]
    feet_bodies: list[str]
    ee_bodies: list[str]
    kick_foot: str
    root_body: str
    anchor_body: str

    def tracked_index(self, body: str) -> int:
        if body not in self.tracked_bodies:
            raise KeyError(f"body {body!r} is not tracked; tracked bodies (robot.tracked_bodies): {self.tracked_bodies}")
        return self.tracked_bodies.index(body)

    def tracked_indices(self, bodies: list[str]) -> list[int]:
        return [self.tracked_index(b) for b in bodies]

    def block(self, name: str, sens: torch.Tensor) -> torch.Tensor:
        b = self.blocks[name]
        x = sens[..., b.start:b.stop]
        return x.reshape(*x.shape[:-1], b.count, b.dim) if b.count > 1 else x

    FLOOR_COUNTS = (("contact_left_foot_floor", -1.0), ("contact_right_foot_floor", -1.0),
                    ("contact_robot_floor", 1.0), ("contact_left_hand_floor", -1.0), ("contact_right_hand_floor", -1.0))

    def _floor_counts(self, device) -> tuple[torch.Tensor, torch.Tensor]:
        """The sensordata columns of the floor contacts' found counts (feet first) and their signs in the count
        of undesired contacts; made once per device."""
        cache = self.__dict__.setdefault("_floor_count_cache", {})
        if device not in cache:
            cache[device] = (torch.tensor([self.blocks[n].start for n, _ in self.FLOOR_COUNTS], device=device),
                             torch.tensor([w for _, w in self.FLOOR_COUNTS], device=device))
        return cache[device]

    SUBSTEP_BLOCK = "contact_kick_foot_ball"   # the one sensor read at every substep (contacts last only a few)

    def substep_columns(self, substeps: torch.Tensor) -> torch.Tensor:
        """[N, k, 4] of ``substeps`` [N, k, nsensordata]: the kick-foot/ball contact (found, force xyz), the only
        block ``read`` needs of every substep (a view: the rest is never copied)."""
        b = self.blocks[self.SUBSTEP_BLOCK]
        return substeps[..., b.start:b.stop]

    def read(self, sens: torch.Tensor, kick_substeps: torch.Tensor) -> SceneReading:
        """Decode ``sens`` [N, nsensordata] (last substep) and ``kick_substeps`` [N, k, 4] (``substep_columns``)
        as float32 on the device of ``sens``; every field but the contacts (``contacts``) is a view of ``sens``."""
        sens = sens.to(torch.float32)
        return SceneReading(self.block("body_pos", sens), self.block("body_quat", sens),
                            self.block("body_lin_vel", sens), self.block("body_ang_vel", sens),
                            self.block("imu_ang_vel", sens), self.block("imu_lin_vel", sens),
                            self.block("ball_pos", sens), self.block("ball_lin_vel", sens),
                            *self.contacts(sens, kick_substeps))

    def contacts(self, sens: torch.Tensor, kick_substeps: torch.Tensor) -> tuple[torch.Tensor, ...]:
        """(feet on the floor [N, 2], an undesired robot-floor contact [N], the kick foot touched the ball in a
        substep [N], the largest kick-foot/ball net force over the substeps [N]), computed from the readings."""
        columns, signs = self._floor_counts(sens.device)
        counts = sens.index_select(-1, columns).to(torch.float32)    # found counts (a contact sensor's first value)
        kick = kick_substeps.to(torch.float32)
        return (counts[:, :2] > 0, (counts * signs).sum(-1) > 0,     # robot-floor contacts not of feet or hands
                (kick[..., 0] > 0).any(-1), kick[..., 1:].norm(dim=-1).amax(-1))


@dataclass
class SoccerScene:
    spec: mujoco.MjSpec
    model: mujoco.MjModel
    layout: SceneLayout
    robot_geoms: list[int] = field(default_factory=list)   # geoms of the robot's kinematic tree

    @property
    def blocks(self) -> dict[str, SensorBlock]:
        return self.layout.blocks

    @property
    def joint_names(self) -> list[str]:
        return joint_names()

    @property
    def robot_qpos(self) -> slice:
        return slice(0, 7 + len(self.joint_names))

    @property
    def ball_qpos(self) -> slice:
        adr = self.model.jnt_qposadr[self.model.joint("ball_joint").id]
        return slice(adr, adr + 7)

    @property
    def ball_qvel(self) -> slice:
        adr = self.model.jnt_dofadr[self.model.joint("ball_joint").id]
        return slice(adr, adr + 6)

    def body_id(self, name: str) -> int:
        return self.model.body(name).id

    def summary(self) -> dict:
        m = self.model
        robot_mass = float(m.body_subtreemass[m.body(self.layout.root_body).id])
        return {
            "bodies": m.nbody, "joints": m.njnt, "dofs": m.nv, "actuators": m.nu, "geoms": m.ngeom,
            "sensors": m.nsensor, "sensordata": m.nsensordata, "robot_mass_kg": round(robot_mass, 3),
            "total_mass_kg": round(float(m.body_subtreemass[0]), 3), "timestep_s": float(m.opt.timestep),
        }


def _apply_sim(spec: mujoco.MjSpec, sim: SimCfg) -> None:
    for key, table in (("integrator", _INTEGRATORS), ("cone", _CONES), ("solver", _SOLVERS)):
        value = getattr(sim, key)
        if value not in table:
            raise ValueError(f"sim.{key}={value!r} is not valid; choose one of {sorted(table)}")
    o = spec.option
    o.timestep = sim.timestep
    o.integrator = _INTEGRATORS[sim.integrator]
    o.cone = _CONES[sim.cone]
    o.solver = _SOLVERS[sim.solver]
    o.iterations = sim.iterations
    o.ls_iterations = sim.ls_iterations
    o.tolerance = sim.tolerance
    o.ls_tolerance = sim.ls_tolerance


def _add_world(spec: mujoco.MjSpec, scene: SceneCfg) -> None:
    spec.visual.headlight.ambient = [0.4, 0.4, 0.4]
    spec.visual.global_.offwidth, spec.visual.global_.offheight = 1280, 720
    tex = spec.add_texture(name="grid", type=mujoco.mjtTexture.mjTEXTURE_2D,
                           builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=512, height=512,
                           rgb1=[0.22, 0.45, 0.22], rgb2=[0.25, 0.5, 0.25])
    mat = spec.add_material(name="grass", texrepeat=[10, 10], reflectance=0.0)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = tex.name
    w = spec.worldbody
    w.add_light(name="sun", pos=[2.0, 0.0, 6.0], dir=[0.0, 0.0, -1.0], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL)
    w.add_geom(name=FLOOR, type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20.0, 20.0, 0.1], material="grass",
               friction=[scene.floor_friction, 0.005, 0.0001], condim=3)
    width, height = scene.target_area
    w.add_geom(name="goal_plane", type=mujoco.mjtGeom.mjGEOM_BOX, pos=[scene.goal_plane_x, 0.0, height / 2],
               size=[0.005, width / 2, height / 2], rgba=[1.0, 1.0, 1.0, 0.25], contype=0, conaffinity=0, group=1)
    target = w.add_body(name=TARGET, mocap=True, pos=[scene.goal_plane_x, 0.0, height / 2])
    target.add_geom(name="target_marker", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[0.08, 0, 0],
                    rgba=[0.9, 0.1, 0.1, 1.0], contype=0, conaffinity=0, group=1)
    add_ball(w, scene)


def add_ball(parent: mujoco.MjsBody, scene: SceneCfg) -> mujoco.MjsBody:
    """The free soccer ball; its contact parameters (priority, solref) win against floor and feet."""
    ball = parent.add_body(name=BALL, pos=list(scene.ball_nominal))
    ball.add_freejoint(name="ball_joint")
    ball.add_geom(name="ball_geom", type=mujoco.mjtGeom.mjGEOM_SPHERE, size=[scene.ball_radius, 0, 0],
                  mass=scene.ball_mass, rgba=[0.95, 0.95, 0.95, 1.0], condim=6, priority=scene.ball_priority,
                  solref=list(scene.ball_solref), solimp=list(scene.ball_solimp), friction=list(scene.ball_friction),
                  typeinertia=mujoco.mjtGeomInertia.mjINERTIA_SHELL)  # a size-5 ball is a shell: I = 2/3 m r^2
    return ball


def _add_sensors(spec: mujoco.MjSpec, robot: RobotCfg) -> dict[str, SensorBlock]:
    S, O = mujoco.mjtSensor, mujoco.mjtObj
    plan: list[tuple[str, list[tuple[str, dict]], int]] = []

    def frame(kind, objtype, names, dim):
        return [(n, dict(type=kind, objtype=objtype, objname=n)) for n in names], dim

    bodies = list(robot.tracked_bodies)
    for block, kind, dim in (("body_pos", S.mjSENS_FRAMEPOS, 3), ("body_quat", S.mjSENS_FRAMEQUAT, 4),
                             ("body_lin_vel", S.mjSENS_FRAMELINVEL, 3), ("body_ang_vel", S.mjSENS_FRAMEANGVEL, 3)):
        items, _ = frame(kind, O.mjOBJ_XBODY, bodies, dim)
        plan.append((block, items, dim))
    plan.append(("foot_site_pos", frame(S.mjSENS_FRAMEPOS, O.mjOBJ_SITE, list(robot.feet_sites), 3)[0], 3))
    imu = robot.imu_site
    plan.append(("imu_ang_vel", [("gyro", dict(type=S.mjSENS_GYRO, objtype=O.mjOBJ_SITE, objname=imu))], 3))
    plan.append(("imu_lin_vel", [("velocimeter", dict(type=S.mjSENS_VELOCIMETER, objtype=O.mjOBJ_SITE, objname=imu))], 3))
    plan.append(("imu_lin_acc", [("accelerometer", dict(type=S.mjSENS_ACCELEROMETER, objtype=O.mjOBJ_SITE, objname=imu))], 3))
    plan.append(("imu_upvector", [("upvector", dict(type=S.mjSENS_FRAMEZAXIS, objtype=O.mjOBJ_BODY, objname="world",
                                                    reftype=O.mjOBJ_SITE, refname=imu))], 3))
    for block, kind, dim in (("ball_pos", S.mjSENS_FRAMEPOS, 3), ("ball_quat", S.mjSENS_FRAMEQUAT, 4),
                             ("ball_lin_vel", S.mjSENS_FRAMELINVEL, 3), ("ball_ang_vel", S.mjSENS_FRAMEANGVEL, 3)):
        plan.append((block, frame(kind, O.mjOBJ_XBODY, [BALL], dim)[0], dim))
    (left_foot, right_foot), (left_hand, right_hand) = robot.feet_bodies, robot.hand_bodies
    support, root = robot.support_foot, robot.root_body
    contacts = [
        ("kick_foot_ball", dict(objtype=O.mjOBJ_BODY, objname=robot.kick_foot, reftype=O.mjOBJ_BODY, refname=BALL)),
        ("support_foot_ball", dict(objtype=O.mjOBJ_BODY, objname=support, reftype=O.mjOBJ_BODY, refname=BALL)),
        ("robot_ball", dict(objtype=O.mjOBJ_XBODY, objname=root, reftype=O.mjOBJ_BODY, refname=BALL)),
        ("left_foot_floor", dict(objtype=O.mjOBJ_BODY, objname=left_foot, reftype=O.mjOBJ_GEOM, refname=FLOOR)),
        ("right_foot_floor", dict(objtype=O.mjOBJ_BODY, objname=right_foot, reftype=O.mjOBJ_GEOM, refname=FLOOR)),
        ("ball_floor", dict(objtype=O.mjOBJ_BODY, objname=BALL, reftype=O.mjOBJ_GEOM, refname=FLOOR)),
        ("robot_floor", dict(objtype=O.mjOBJ_XBODY, objname=root, reftype=O.mjOBJ_GEOM, refname=FLOOR)),
        ("left_hand_floor", dict(objtype=O.mjOBJ_XBODY, objname=left_hand, reftype=O.mjOBJ_GEOM, refname=FLOOR)),
        ("right_hand_floor", dict(objtype=O.mjOBJ_XBODY, objname=right_hand, reftype=O.mjOBJ_GEOM, refname=FLOOR)),
    ]
    for name, kw in contacts:
        plan.append((f"contact_{name}", [(f"contact_{name}", dict(type=S.mjSENS_CONTACT, intprm=_CONTACT_FOUND_FORCE_NET, **kw))], 4))

    blocks: dict[str, SensorBlock] = {}
    adr = 0
    for block, items, dim in plan:
        for name, kw in items:
            spec.add_sensor(name=f"{block}:{name}", **kw)
        blocks[block] = SensorBlock(adr, len(items), dim)
        adr += len(items) * dim
    return blocks


def build_scene(robot: RobotCfg, scene: SceneCfg, sim: SimCfg) -> SoccerScene:
    """Compose and compile the soccer scene."""
    spec = mujoco.MjSpec()
    spec.modelname = "robonaldo_soccer"
    spec.compiler.degree = False
    _apply_sim(spec, sim)
    build_g1(spec, robot)  # first, so the robot's freejoint leads qpos/qvel
    _add_world(spec, scene)
    blocks = _add_sensors(spec, robot)
    model = spec.compile()
    if model.nsensordata != max(b.stop for b in blocks.values()):
        raise RuntimeError("sensor layout does not match the compiled model")
    layout = SceneLayout(blocks, list(robot.tracked_bodies), list(robot.feet_bodies), list(robot.ee_bodies),
                         robot.kick_foot, robot.root_body, robot.anchor_body)
    root = model.body(robot.root_body).id
    robot_geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] != 0
                   and model.body_rootid[model.geom_bodyid[g]] == root]
    return SoccerScene(spec=spec, model=model, layout=layout, robot_geoms=robot_geoms)


def reset_qpos(scene: SoccerScene, robot: RobotCfg, scene_cfg: SceneCfg) -> np.ndarray:
    """The nominal initial qpos: knees-bent keyframe, ball at its nominal position."""
    from robonaldo.sim.scene.g1 import default_joint_pos

    q = scene.model.qpos0.copy()
    q[0:3] = [0.0, 0.0, robot.init_height]
    q[3:7] = [1.0, 0.0, 0.0, 0.0]
    q[7:7 + 29] = default_joint_pos(robot)
    q[scene.ball_qpos] = [*scene_cfg.ball_nominal, 1.0, 0.0, 0.0, 0.0]
    return q
