import mujoco
import numpy as np
import pytest

from robonaldo.sim.scene import actuator_params, body_names, joint_names, reset_qpos
from robonaldo.sim.scene.soccer import add_ball
from tests.conftest import MJ_FROM_IL, MJB_FROM_ILB, REFERENCE, require


def test_g1_has_29_joints_30_bodies_and_g1_mass(scene):
    m = scene.model
    assert len(joint_names()) == 29 and len(body_names()) == 30
    assert m.nu == 29
    assert m.body_subtreemass[m.body("pelvis").id] == pytest.approx(33.34, abs=0.01)
    assert all(m.geom_dataid[i] == -1 for i in range(m.ngeom))  # no meshes


def test_actuator_model_matches_beyondmimic_table(cfg, scene):
    act = actuator_params(cfg.robot)
    names = joint_names()
    # (stiffness, damping, effort, action scale) from beyondmimic-in-mjlab.md section 2.2
    expect = {"left_shoulder_pitch_joint": (14.2506, 0.9072, 25, 0.43858),
              "left_hip_pitch_joint": (40.1792, 2.5579, 88, 0.54755),
              "left_knee_joint": (99.0984, 6.3088, 139, 0.35066),
              "left_wrist_pitch_joint": (16.7783, 1.0681, 5, 0.07450),
              "waist_roll_joint": (28.5012, 1.8144, 50, 0.43858),
              "right_ankle_roll_joint": (28.5012, 1.8144, 50, 0.43858)}
    for j, (k, d, e, s) in expect.items():
        i = names.index(j)
        assert act.stiffness[i] == pytest.approx(k, rel=1e-4)
        assert act.damping[i] == pytest.approx(d, rel=1e-4)
        assert act.effort[i] == e and act.action_scale[i] == pytest.approx(s, rel=1e-4)
        a = scene.model.actuator(j.removesuffix("_joint"))
        assert scene.model.actuator_gainprm[a.id, 0] == pytest.approx(k, rel=1e-4)
        assert scene.model.actuator_biasprm[a.id, 2] == pytest.approx(-d, rel=1e-4)
        assert scene.model.actuator_forcerange[a.id, 1] == e


def test_forward_kinematics_reproduces_official_motion(scene):
    """FK of right_kick.npz's joint angles and root pose gives its 30 body poses.

    The npz stores float32: positions ~1 m carry ~1e-7 m rounding, compounded over the 7-link chains
    to < 1e-6 m; 1e-5 m leaves a margin while still failing on any wrong offset, axis or order
    (a wrong joint order gives errors of decimetres).
    """
    z = np.load(require(REFERENCE / "motions" / "right_kick.npz"))
    jp = z["joint_pos"][:, MJ_FROM_IL].astype(np.float64)
    bp = z["body_pos_w"][:, MJB_FROM_ILB].astype(np.float64)
    bq = z["body_quat_w"][:, MJB_FROM_ILB].astype(np.float64)
    m = scene.model
    d = mujoco.MjData(m)
    ids = [m.body(n).id for n in body_names()]
    pos_err, rot_err = 0.0, 0.0
    for t in range(jp.shape[0]):
        d.qpos[0:3], d.qpos[3:7], d.qpos[7:36] = bp[t, 0], bq[t, 0] / np.linalg.norm(bq[t, 0]), jp[t]
        mujoco.mj_kinematics(m, d)
        pos_err = max(pos_err, np.abs(d.xpos[ids] - bp[t]).max())
        q = bq[t] / np.linalg.norm(bq[t], axis=1, keepdims=True)
        rot_err = max(rot_err, np.abs(np.abs((d.xquat[ids] * q).sum(1)) - 1.0).max())
    print(f"FK max position error {pos_err:.2e} m, max 1-|<q,q_ref>| {rot_err:.2e}")
    assert pos_err < 1e-5
    assert rot_err < 1e-6


def test_sensors_agree_with_mujoco_state(cfg, scene):
    m = scene.model
    d = mujoco.MjData(m)
    d.qpos[:] = reset_qpos(scene, cfg.robot, cfg.scene)
    d.qvel[:] = np.random.default_rng(0).normal(size=m.nv) * 0.3
    mujoco.mj_forward(m, d)
    b = scene.blocks
    pos = d.sensordata[b["body_pos"].start:b["body_pos"].stop].reshape(-1, 3)
    ids = [m.body(n).id for n in cfg.robot.tracked_bodies]
    np.testing.assert_allclose(pos, d.xpos[ids], atol=1e-12)
    quat = d.sensordata[b["body_quat"].start:b["body_quat"].stop].reshape(-1, 4)
    np.testing.assert_allclose(np.abs((quat * d.xquat[ids]).sum(1)), 1.0, atol=1e-9)
    ball = d.sensordata[b["ball_pos"].start:b["ball_pos"].stop]
    np.testing.assert_allclose(ball, cfg.scene.ball_nominal, atol=1e-12)
    lin = d.sensordata[b["body_lin_vel"].start:b["body_lin_vel"].stop].reshape(-1, 3)
    vel = np.zeros(6)
    mujoco.mj_objectVelocity(m, d, mujoco.mjtObj.mjOBJ_XBODY, ids[7], vel, 0)
    np.testing.assert_allclose(lin[7], vel[3:], atol=1e-9)


def test_foot_ball_contact_sensor_fires_on_contact(cfg, scene):
    m = scene.model
    d = mujoco.MjData(m)
    q = reset_qpos(scene, cfg.robot, cfg.scene)
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    b = scene.blocks["contact_kick_foot_ball"]
    assert d.sensordata[b.start] == 0.0  # found: number of contacts
    foot = d.xpos[m.body(cfg.robot.kick_foot).id].copy()
    q[scene.ball_qpos.start:scene.ball_qpos.start + 3] = foot + np.array([0.08, 0.0, -0.02])
    d.qpos[:] = q
    mujoco.mj_forward(m, d)
    assert d.sensordata[b.start] >= 1.0
    assert np.linalg.norm(d.sensordata[b.start + 1:b.stop]) > 0.0
    other = scene.blocks["contact_support_foot_ball"]
    assert d.sensordata[other.start] == 0.0


def test_ball_drop_restitution_near_paper(cfg, scene):
    """Drop from 1 m at the training timestep: e = sqrt(h_bounce / h_drop) (paper: 0.95)."""
    m = scene.model
    d = mujoco.MjData(m)
    q = reset_qpos(scene, cfg.robot, cfg.scene)
    q[0] = -3.0
    q[scene.ball_qpos.start + 2] = 1.0 + cfg.scene.ball_radius
    d.qpos[:] = q
    z = []
    for _ in range(300):
        mujoco.mj_step(m, d)
        z.append(d.qpos[scene.ball_qpos.start + 2] - cfg.scene.ball_radius)
    z = np.array(z)
    first = int(np.argmin(z[:120]))
    e = float(np.sqrt(z[first:first + 150].max() / 1.0))
    print(f"drop-test restitution e = {e:.3f}")
    assert 0.9 < e < 1.0


@pytest.mark.parametrize("speed", [1.0, 3.0, 7.0, 12.0, 15.0])
def test_strike_restitution(cfg, speed):
    """A 1.5 kg capsule on a slide joint hits the resting ball (no gravity):
    v_ball = (1 + e) m_f v / (m_f + m_b). Default MuJoCo contacts give e < 0 here."""
    spec = mujoco.MjSpec()
    spec.option.timestep, spec.option.gravity = cfg.sim.timestep, [0, 0, 0]
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    foot = spec.worldbody.add_body(name="foot", pos=[-0.3, 0, cfg.scene.ball_radius])
    foot.add_joint(name="slide", type=mujoco.mjtJoint.mjJNT_SLIDE, axis=[1, 0, 0])
    foot.add_geom(type=mujoco.mjtGeom.mjGEOM_CAPSULE, size=[0.03, 0.05, 0], quat=[0.7071068, 0.7071068, 0, 0], mass=1.5)
    add_ball(spec.worldbody, cfg.scene).pos = [0, 0, cfg.scene.ball_radius]
    m = spec.compile()
    d = mujoco.MjData(m)
    d.qvel[0] = speed
    v_ball = 0.0
    for _ in range(200):
        mujoco.mj_step(m, d)
        v_ball = max(v_ball, d.qvel[1])
    e = v_ball * (1.5 + cfg.scene.ball_mass) / (1.5 * speed) - 1.0
    print(f"strike at {speed:4.1f} m/s: ball {v_ball:5.2f} m/s, e = {e:.3f}")
    assert 0.8 < e < 1.1
