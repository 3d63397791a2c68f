"""The deploy loop (``robonaldo sim2sim``): an exported ONNX policy driven as on the robot (paper appendix
"Deployment Details"), against a simulated robot.

The loop knows the robot only through what the robot gives: joint encoders, the IMU (attitude and gyro), a base
odometry, and the perception's ball and target measurements; and the policy only through its ONNX file and
metadata (``robonaldo.deploy.export.read_policy_file``). It never reads the training environment. Where the loop and
training must agree, the observation terms, it calls the project's term functions (``robonaldo.task.observations``,
bound from the file's layout) on a ``DeployView`` of its own estimates, so the two cannot drift apart.

- Control at 50 Hz; on entry to the policy state the history is zero-filled and a 10-step linear warm-up blends the
  measured pose q0 into the first output: q_target = (1 - t/10) q0 + (t/10) a_1 (paper "Initialization and control
  loop").
- Perception: ball measurements at 10 Hz with noise and dropout, a constant-velocity Kalman filter (the official
  fuser's parameters), estimates older than 300 ms flagged invalid (paper "Perception").
- A finite-state machine: stand, policy, damping (paper: "an immediate damping (passive) mode").
- Joint orders: per-joint observation blocks and actions in the file's order (paper "Joint-index remapping").

Every number is in ``conf/deploy`` (``DeployCfg``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np
import torch

from robonaldo.core.config import Config, KalmanCfg, PerceptionCfg
from robonaldo.deploy.export import DeployError, PolicyFile
from robonaldo.core.rotations import quat_apply, quat_conj, quat_mul, yaw_quat
from robonaldo.task.context import BallState, Reference, RobotState

STATES = ("stand", "policy", "damping")


def _t(x) -> torch.Tensor:
    return torch.as_tensor(np.asarray(x), dtype=torch.float32)


# -- the simulated robot ------------------------------------------------------------------------------------------

@dataclass
class Readings:
    """One control step of the robot's sensors (rt/lowstate and the odometry), joints in MuJoCo order."""

    joint_pos: np.ndarray   # [29] encoders (rad)
    joint_vel: np.ndarray   # [29] (rad/s)
    imu_quat: np.ndarray    # [4] pelvis attitude, wxyz
    gyro: np.ndarray        # [3] pelvis angular velocity, IMU frame (rad/s)
    base_pos: np.ndarray    # [3] odometry: pelvis position (m)


class SimRobot:
    """The robot and its world in MuJoCo: PD motors taking per-joint targets and gains (rt/lowcmd), the sensors,
    and the ball and target as the perception sees them (in the true pelvis frame)."""

    def __init__(self, scene, substeps: int):
        self.scene, self.model = scene, scene.model
        self.data = mujoco.MjData(self.model)
        self.substeps = substeps
        self.nj = len(scene.joint_names)
        self.blocks = scene.layout.blocks

    def _block(self, name: str) -> np.ndarray:
        b = self.blocks[name]
        return self.data.sensordata[b.start:b.stop]

    def set_gains(self, kp: np.ndarray, kd: np.ndarray) -> None:
        """Per-joint PD gains of the position actuators (MuJoCo order)."""
        m = self.model
        m.actuator_gainprm[:self.nj, 0] = kp
        m.actuator_biasprm[:self.nj, 1] = -kp
        m.actuator_biasprm[:self.nj, 2] = -kd

    def step(self, q_target: np.ndarray) -> tuple[bool, float]:
        """One control step of physics; returns whether the kick foot touched the ball in a substep and the
        largest contact force."""
        self.data.ctrl[:self.nj] = q_target
        found, force = False, 0.0
        for _ in range(self.substeps):
            mujoco.mj_step(self.model, self.data)
            c = self._block("contact_kick_foot_ball")
            found |= bool(c[0] > 0)
            force = max(force, float(np.linalg.norm(c[1:])))
        return found, force

    def read(self) -> Readings:
        d, nj = self.data, self.nj
        return Readings(d.qpos[7:7 + nj].copy(), d.qvel[6:6 + nj].copy(), d.qpos[3:7].copy(),
                        self._block("imu_ang_vel").copy(), d.qpos[0:3].copy())

    def in_pelvis(self, point_w: np.ndarray) -> np.ndarray:
        """A world point in the true pelvis frame: what an onboard sensor measures."""
        d = self.data
        return quat_apply(quat_conj(_t(d.qpos[3:7])), _t(point_w - d.qpos[0:3])).numpy().astype(np.float64)

    @property
    def ball_pos(self) -> np.ndarray:
        return self._block("ball_pos").copy()

    @property
    def ball_vel(self) -> np.ndarray:
        return self._block("ball_lin_vel").copy()


# -- perception ---------------------------------------------------------------------------------------------------

class BallFilter:
    """Constant-velocity Kalman filter of the ball, state [p, v] (paper: "smoothed by a constant-velocity Kalman
    filter"; Q, R, P0, jump gate and dt clip of the official fuser). Q is scaled by the prediction step."""

    def __init__(self, k: KalmanCfg):
        self.k = k
        self.x: np.ndarray | None = None
        self.P = np.eye(6)

    def reset(self) -> None:
        self.x = None

    def predict(self, dt: float) -> None:
        if self.x is None:
            return
        k = self.k
        dt = min(max(dt, k.dt_min), k.dt_max)
        F = np.eye(6)
        F[:3, 3:] = dt * np.eye(3)
        Q = np.diag([k.process_pos] * 3 + [k.process_vel] * 3) * dt
        self.x = F @ self.x
        self.P = F @ self.P @ F.T + Q

    def update(self, z: np.ndarray) -> None:
        k = self.k
        if self.x is None or np.linalg.norm(z - self.x[:3]) > k.gate_m:
            self.x = np.concatenate([z, np.zeros(3)])
            self.P = np.eye(6) * k.initial
            return
        H = np.hstack([np.eye(3), np.zeros((3, 3))])
        S = H @ self.P @ H.T + np.eye(3) * k.measurement
        K = self.P @ H.T @ np.linalg.inv(S)
        self.x = self.x + K @ (z - H @ self.x)
        self.P = (np.eye(6) - K @ H) @ self.P


class Perception:
    """Ball (LiDAR/IR) and target (AprilTag) estimates in the loop's world frame. Enabled: a measurement every
    1/rate_hz, with Gaussian noise, lost with probability ``dropout``, the ball filtered by ``BallFilter``; an
    estimate older than ``stale_s`` is invalid (and held: the filter stops predicting). Disabled: the true ball
    and target every step, as in training."""

    def __init__(self, cfg: PerceptionCfg, kalman: KalmanCfg, control_dt: float, rng: np.random.Generator):
        self.cfg, self.dt, self.rng = cfg, control_dt, rng
        self.filter = BallFilter(kalman)
        self.period = 1.0 / cfg.rate_hz
        self.reset()

    def reset(self) -> None:
        self.filter.reset()
        self.next_t = -math.inf
        self.last_ball_t = -math.inf
        self.target_w: np.ndarray | None = None
        self.last_true: np.ndarray | None = None

    def step(self, t: float, ball_b: np.ndarray, target_b: np.ndarray, to_world) -> tuple[np.ndarray, np.ndarray,
                                                                                          np.ndarray, bool]:
        """Ball position and velocity and target (world, the loop's estimate) and the ball's validity at time ``t``,
        from the true ball and target in the pelvis frame; ``to_world`` maps a pelvis-frame point to the loop's
        world frame (its estimated pelvis pose)."""
        c = self.cfg
        if not c.enabled:
            ball = to_world(ball_b)
            vel = np.zeros(3) if self.last_true is None else (ball - self.last_true) / self.dt
            self.last_true = ball
            return ball, vel, to_world(target_b), True
        valid = (t - self.last_ball_t) <= c.stale_s
        if valid:
            self.filter.predict(self.dt)
        if t + 1e-9 >= self.next_t:
            self.next_t = t + self.period
            if self.rng.random() >= c.dropout:
                self.filter.update(to_world(ball_b + self.rng.normal(0.0, c.noise_m, 3)))
                self.last_ball_t, valid = t, True
            if self.rng.random() >= c.dropout or self.target_w is None:
                self.target_w = to_world(target_b + self.rng.normal(0.0, c.target_noise_m, 3))
        if self.filter.x is None:
            return np.full(3, np.nan), np.zeros(3), self.target_w, False
        return self.filter.x[:3].copy(), self.filter.x[3:].copy(), self.target_w, valid


# -- observations -------------------------------------------------------------------------------------------------

def aligned(ref_pos: torch.Tensor, ref_quat: torch.Tensor, ref_pos_a: torch.Tensor, ref_quat_a: torch.Tensor,
            robot_pos: torch.Tensor, robot_quat: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor]:
    """The reference placed on the robot at alignment (official deploy): R = yaw(q_robot q_ref,a^-1),
    p = p_robot + R (p_ref - p_ref,a), q = R q_ref."""
    r = yaw_quat(quat_mul(robot_quat, quat_conj(ref_quat_a)))
    return robot_pos + quat_apply(r, ref_pos - ref_pos_a), quat_mul(r, ref_quat)


class ObservationBuilder:
    """The policy's observation from a ``DeployView``, by the file's layout: each term is the project's term
    function (``robonaldo.task.observations``) with the file's params; per-joint terms are put in the file's joint
    order; history terms keep ``history`` samples, oldest first, zero-filled on entry (paper) or filled with the
    first sample (as training)."""

    def __init__(self, policy: PolicyFile):
        from robonaldo.task import observations
        from robonaldo.task.managers import TermTableError, bind

        obs = policy.observation
        self.h, self.dim, self.perm = int(obs["history"]), int(obs["dim"]), policy.perm
        self.per_joint = set(obs["per_joint_terms"])
        self.terms = obs["terms"]
        try:
            self.fns = [bind(observations, "observation (ONNX metadata)", t["name"], t["fn"], t["params"], leading=1)
                        for t in self.terms]
        except TermTableError as e:
            raise DeployError(f"{policy.path}: {e}") from None
        self.hist = {t["name"]: np.zeros((self.h, t["dim"]), dtype=np.float32) for t in self.terms if t["history"]}
        self.fill_first = False

    def reset(self, zero_fill: bool) -> None:
        for h in self.hist.values():
            h[:] = 0.0
        self.fill_first = not zero_fill

    def __call__(self, view) -> np.ndarray:
        parts = []
        for t, fn in zip(self.terms, self.fns):
            try:
                y = fn(view)
            except AttributeError as e:
                y, what = None, repr(e.name)
            else:
                what = "a reading left None"
            if y is None:   # the loop does not measure it (no such attribute, or one it leaves None)
                raise DeployError(f"observation term {t['name']!r} reads {what}, which the deploy loop does not "
                                  "measure")
            x = y[0].detach().numpy().astype(np.float32)
            if x.shape != (t["dim"],):
                raise DeployError(f"observation term {t['name']!r} gives {x.shape[0]} values, the file's layout says "
                                  f"{t['dim']}")
            if t["name"] in self.per_joint:
                x = x[self.perm]
            if t["history"]:
                h = self.hist[t["name"]]
                h[:-1] = h[1:].copy()
                h[-1] = x
                if self.fill_first:
                    h[:] = x
                x = h.reshape(-1)
            parts.append(x)
        self.fill_first = False
        out = np.concatenate(parts)[None]
        if out.shape[1] != self.dim:
            raise DeployError(f"packed observation has {out.shape[1]} values, the file's layout says {self.dim}")
        return out


# -- the loop -----------------------------------------------------------------------------------------------------

class DeployLoop:
    """The on-robot controller: a finite-state machine (stand -> policy -> damping) at ``deploy.control_hz``, the
    ONNX policy with warm-up, perception, and the reference clock (with the moving-ball gate when ``gate``)."""

    def __init__(self, policy: PolicyFile, cfg: Config, robot: SimRobot, motion, rng: np.random.Generator,
                 gate: bool = False):
        import onnxruntime as ort

        from robonaldo.sim.scene import default_joint_pos

        d = cfg.deploy
        self.policy, self.cfg, self.d, self.robot, self.motion, self.gate = policy, cfg, d, robot, motion, gate
        self.dt = 1.0 / d.control_hz
        if abs(policy.control_hz - d.control_hz) > 1e-6:
            raise DeployError(f"{policy.path} was trained at {policy.control_hz:g} Hz, deploy.control_hz is "
                              f"{d.control_hz:g}")
        if policy.planner:
            raise DeployError(f"{policy.path} is a Stage-{policy.stage} policy of the planner interface (locomotion "
                              "command and kick trigger); sim2sim drives reference-clock policies (Stages 1-2) only")
        layout = robot.scene.layout
        if list(policy.robot["tracked_bodies"]) != layout.tracked_bodies:
            raise DeployError(f"{policy.path} observes the bodies {policy.robot['tracked_bodies']}, this robot's "
                              f"tracked bodies are {layout.tracked_bodies}")
        # the file's per-joint numbers in MuJoCo order, checked against the robot: a wrong order fails here
        self.default = policy.to_mujoco(policy.default_joint_pos)
        own = default_joint_pos(cfg.robot)
        if not np.allclose(self.default, own, atol=1e-6):
            j = int(np.argmax(np.abs(self.default - own)))
            raise DeployError(f"{policy.path}: its default pose mapped from the {policy.order} order differs from the "
                              f"robot's at {robot.scene.joint_names[j]} ({self.default[j]:.3f} vs {own[j]:.3f}): a "
                              "wrong joint order or another robot")
        self.scale = policy.to_mujoco(policy.action_scale)
        self.kp, self.kd = policy.to_mujoco(policy.stiffness), policy.to_mujoco(policy.damping)
        self.session = ort.InferenceSession(str(policy.path), providers=["CPUExecutionProvider"])
        inp = self.session.get_inputs()[0]
        if inp.name != "obs" or inp.shape[-1] != policy.observation["dim"]:
            raise DeployError(f"{policy.path}: input {inp.name!r} {inp.shape}, its metadata says obs "
                              f"[1, {policy.observation['dim']}]")
        self.builder = ObservationBuilder(policy)
        self.perception = Perception(d.perception, d.kalman, self.dt, rng)
        self.body_ids = [robot.model.body(b).id for b in layout.tracked_bodies]
        self.anchor = layout.tracked_index(layout.anchor_body)
        self.root = layout.tracked_index(layout.root_body)
        self.fk = mujoco.MjData(robot.model)
        self.anchor_m = motion.body_names.index(layout.anchor_body)
        self.layout = layout
        self.gravity_dir = torch.tensor([0.0, 0.0, -1.0])
        self.state, self.t, self.k = "stand", 0.0, 0
        self.log: list[tuple[float, str]] = [(0.0, "stand")]
        self.q_start = robot.read().joint_pos
        self.frame, self.triggered = 0, not gate
        self.invalid_steps = self.policy_steps = 0

    # estimates
    def estimate(self, r: Readings) -> tuple[np.ndarray, np.ndarray]:
        """The pelvis pose the loop believes: IMU attitude, odometry (or the entry position)."""
        pos = r.base_pos if self.d.odometry else self.entry_base
        return pos, r.imu_quat

    def bodies(self, r: Readings, pos: np.ndarray, quat: np.ndarray) -> RobotState:
        """The robot as the loop knows it: tracked-body poses by forward kinematics of the estimated base and the
        encoders (no body velocities), the encoders, the gyro (no linear velocity: it is not measured)."""
        self.fk.qpos[0:3], self.fk.qpos[3:7], self.fk.qpos[7:7 + len(r.joint_pos)] = pos, quat, r.joint_pos
        mujoco.mj_kinematics(self.robot.model, self.fk)
        p, q = self.fk.xpos[self.body_ids], self.fk.xquat[self.body_ids]
        z = torch.zeros(1, len(self.body_ids), 3)
        return RobotState(_t(p)[None], _t(q)[None], z, z, self.anchor, joint_pos=_t(r.joint_pos)[None],
                          joint_vel=_t(r.joint_vel)[None], imu_ang_vel=_t(r.gyro)[None])

    def reference(self, frame: int) -> Reference:
        """The reference at ``frame``, as the motion file has it (bodies in the file's order)."""
        m = self.motion
        return Reference(*(_t(getattr(m, k)[frame])[None] for k in ("body_pos_w", "body_quat_w", "body_lin_vel_w",
                                                                   "body_ang_vel_w")), self.anchor_m,
                         joint_pos=_t(m.joint_pos[frame])[None], joint_vel=_t(m.joint_vel[frame])[None])

    def ref_anchor(self, frame: int) -> tuple[torch.Tensor, torch.Tensor]:
        m = self.motion
        return _t(m.body_pos_w[frame, self.anchor_m])[None], _t(m.body_quat_w[frame, self.anchor_m])[None]

    def align(self, body) -> None:
        self.align_ref = self.ref_anchor(self.frame)
        self.align_robot = (body.anchor_pos_w.clone(), body.anchor_quat_w.clone())

    def tilt_deg(self, quat: np.ndarray) -> float:
        up = quat_apply(_t(quat)[None], torch.tensor([[0.0, 0.0, 1.0]]))[0, 2]
        return math.degrees(math.acos(float(up.clamp(-1.0, 1.0))))

    # the gate of a moving ball: hold the clock until the ball is predicted at the strike spot within lead_s
    def strike_spot(self, frame: int, body) -> np.ndarray:
        """Where the ball must be at the strike, with the reference aligned on ``body`` at ``frame``."""
        ball = _t(self.motion.ball_nominal)[None]
        pos, _ = aligned(ball, torch.tensor([[1.0, 0, 0, 0]]), *self.ref_anchor(frame), body.anchor_pos_w,
                         body.anchor_quat_w)
        return pos[0].numpy()

    def gate_open(self, ball_w, ball_v, valid, body) -> bool:
        g = self.d.moving_gate
        lead = int(round(g.lead_s / self.dt))
        if not valid or not np.isfinite(ball_w).all():
            return False
        spot = self.strike_spot(max(self.motion.strike_frame - lead, 0), body)
        dp, v = (ball_w - spot)[:2], ball_v[:2]
        v2 = float(v @ v)
        t_star = max(-float(dp @ v) / v2, 0.0) if v2 > 1e-9 else 0.0
        return float(np.linalg.norm(dp + t_star * v)) < g.radius_m and t_star <= g.lead_s

    def step(self, ball_true_w: np.ndarray, target_true_w: np.ndarray) -> tuple[bool, float]:
        """One control step: sense, decide the state, command, and step the robot."""
        fsm = self.d.fsm
        r = self.robot.read()
        if self.state != "damping" and self.tilt_deg(r.imu_quat) > fsm.damping_tilt_deg:
            self._enter("damping")
        elif self.state == "stand" and self.t + 1e-9 >= fsm.stand_s:
            self._enter("policy")
        if self.state == "stand":
            a = min(self.t / fsm.stand_ramp_s, 1.0) if fsm.stand_ramp_s > 0 else 1.0
            self.robot.set_gains(self.kp * fsm.stand_gain_scale, self.kd * fsm.stand_gain_scale)
            q_target = (1 - a) * self.q_start + a * self.default
        elif self.state == "damping":
            self.robot.set_gains(np.zeros_like(self.kd), np.full_like(self.kd, fsm.damping_kd))
            q_target = r.joint_pos
        else:
            q_target = self._policy_step(r, ball_true_w, target_true_w)
        out = self.robot.step(q_target)
        self.t += self.dt
        return out

    def _enter(self, state: str) -> None:
        self.state = state
        self.log.append((round(self.t, 6), state))
        if state == "policy":
            self.k = 0

    def _policy_step(self, r: Readings, ball_true_w, target_true_w) -> np.ndarray:
        d = self.d
        if self.k == 0:   # entry: zero-filled history, the measured pose q0, the reference aligned on the robot
            self.entry_base, self.q0 = r.base_pos.copy(), r.joint_pos.copy()
            self.builder.reset(d.zero_fill_history)
            self.actions = np.zeros_like(r.joint_pos)
            self.frame = d.moving_gate.hold_frame if self.gate else 0
            self.perception.reset()
        self.k += 1
        pos, quat = self.estimate(r)
        body = self.bodies(r, pos, quat)
        if self.k == 1:
            self.align(body)
        rb, rq = _t(pos)[None], _t(quat)[None]
        to_world = lambda p_b: (rb + quat_apply(rq, _t(p_b)[None]))[0].numpy().astype(np.float64)  # noqa: E731
        ball_w, ball_v, target_w, valid = self.perception.step(self.t, self.robot.in_pelvis(ball_true_w),
                                                               self.robot.in_pelvis(target_true_w), to_world)
        self.policy_steps += 1
        self.invalid_steps += not valid
        if not self.triggered and self.gate_open(ball_w, ball_v, valid, body):
            self.triggered = True
            self.frame = max(self.motion.strike_frame - int(round(d.moving_gate.lead_s / self.dt)), 0)
            self.align(body)   # the reference placed on the robot at the jump (as Stage 3's modes do)
        cue = aligned(*self.ref_anchor(self.frame), *self.align_ref, *self.align_robot)
        m = self.motion
        ball = BallState(_t(ball_w if np.isfinite(ball_w).all() else pos)[None], _t(ball_v)[None], m.ball_radius,
                         _t(m.ball_nominal)[None])
        view = DeployView(robot=body, ref=self.reference(self.frame), anchor_cue=cue, root_idx=self.root,
                          gravity_dir=self.gravity_dir, encoder_bias=torch.zeros(1, len(r.joint_pos)),
                          default_joint_pos=_t(self.default), actions=_t(self.actions)[None], ball=ball,
                          target_pos=_t(target_w)[None], layout=self.layout)
        self.last_obs = self.builder(view)
        a_file = self.session.run(["actions"], {"obs": self.last_obs})[0][0]
        a = self.policy.to_mujoco(a_file).astype(np.float64)
        if self.k == 1:
            self.a1 = a
        self.actions = a
        if self.triggered:
            self.frame = min(self.frame + 1, m.num_frames - 1)
        self.robot.set_gains(self.kp, self.kd)
        w = d.warmup_steps
        if self.k <= w:   # paper: q_target = (1 - t/10) q0 + (t/10) a_1
            return (1 - self.k / w) * self.q0 + (self.k / w) * (self.default + self.scale * self.a1)
        return self.default + self.scale * a


@dataclass
class DeployView:
    """What the deploy loop knows at a control step, as an ``ObservationContext`` (batch of one, the loop's world
    frame): the robot by forward kinematics with its encoders and gyro, the reference at the clock and the anchor
    cue, the last action, and the perceived ball and target."""

    robot: RobotState
    ref: Reference
    anchor_cue: tuple[torch.Tensor, torch.Tensor]
    root_idx: int
    gravity_dir: torch.Tensor
    encoder_bias: torch.Tensor
    default_joint_pos: torch.Tensor
    actions: torch.Tensor
    ball: BallState
    target_pos: torch.Tensor
    layout: object
