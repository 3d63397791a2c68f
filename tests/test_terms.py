"""Every reward, observation and termination term (and the pure event samplers) against hand-computed values.

Each test builds a small stub env (``types.SimpleNamespace``) holding exactly what the term reads, sets up a
configuration whose answer follows from plain arithmetic (done here with ``math``, never by calling the package),
and checks the term. The numbers are chosen so that a wrong sign, a sigma used as sigma^2 (every sigma here is
!= 1), a sum instead of a mean, or a swapped frame gives a different value. Quaternions are wxyz (Hamilton).
"""

from __future__ import annotations

import math
from types import SimpleNamespace as NS

import pytest
import torch

from robonaldo.task import events, observations, rewards, terminations
from robonaldo.task.managers import TermTableError, bind, term_functions
from robonaldo.task.context import RobotState

G = 9.81
R_BALL = 0.115


# -- helpers (plain math) ------------------------------------------------------------------------------------------

def t(x, dtype=torch.float32) -> torch.Tensor:
    return torch.tensor(x, dtype=dtype)


def q_axis(axis: str, deg: float) -> list[float]:
    """Unit quaternion (wxyz) of a rotation by ``deg`` about the world axis x, y or z."""
    h = math.radians(deg) / 2
    v = {"x": [1, 0, 0], "y": [0, 1, 0], "z": [0, 0, 1]}[axis]
    return [math.cos(h)] + [math.sin(h) * c for c in v]


IDENT = [1.0, 0.0, 0.0, 0.0]


def close(actual: torch.Tensor, expected, atol=1e-6, rtol=1e-5) -> None:
    torch.testing.assert_close(actual, torch.as_tensor(expected, dtype=actual.dtype), atol=atol, rtol=rtol)


def bodies(pos, quat=None, lin=None, ang=None, anchor=0) -> RobotState:
    """Body states [N, B, .] with the anchor-body and kick-foot (body 0) shortcuts the terms read (the environment's
    own type)."""
    pos = t(pos)
    n, b = pos.shape[:2]
    quat = t(quat) if quat is not None else t(IDENT).expand(n, b, 4).clone()
    lin = t(lin) if lin is not None else torch.zeros(n, b, 3)
    ang = t(ang) if ang is not None else torch.zeros(n, b, 3)
    return RobotState(pos, quat, lin, ang, anchor)


# -- motion tracking rewards: exp(-err / sigma^2) ---------------------------------------------------------------------

def test_motion_anchor_pos():
    # world 0: no error; world 1: (0.3, -0.4, 0) off -> |e|^2 = 0.25; sigma = 0.5 -> exp(-1)
    env = NS(ref=NS(anchor_pos_w=t([[1.0, 2.0, 0.8], [1.0, 2.0, 0.8]])),
             robot=NS(anchor_pos_w=t([[1.0, 2.0, 0.8], [1.3, 1.6, 0.8]])))
    close(rewards.motion_anchor_pos(env, sigma=0.5), [1.0, math.exp(-1.0)])
    close(rewards.motion_anchor_pos(env, sigma=0.25), [1.0, math.exp(-0.25 / 0.0625)])


def test_motion_anchor_ori():
    # world 0: ref = -robot (same rotation, double cover) -> 1; world 1: 60 deg yaw error; world 2: 0.3 rad roll
    robot = t([IDENT, q_axis("z", 20.0), IDENT])
    ref = t([[-1.0, 0.0, 0.0, 0.0], q_axis("z", 80.0), q_axis("x", math.degrees(0.3))])
    env = NS(ref=NS(anchor_quat_w=ref), robot=NS(anchor_quat_w=robot))
    s = 0.4
    close(rewards.motion_anchor_ori(env, sigma=s),
          [1.0, math.exp(-(math.pi / 3) ** 2 / s**2), math.exp(-0.09 / s**2)])


def test_motion_body_pos_is_the_mean_over_bodies_of_the_relative_reference():
    # body 0 off by 0.1 m, body 1 by 0.2 m: mean(0.01, 0.04) = 0.025 (a sum would give 0.05)
    robot = bodies([[[0.0, 0.0, 1.0], [0.5, 0.5, 0.5]]])
    ref = NS(body_pos_rel_w=t([[[0.1, 0.0, 1.0], [0.5, 0.3, 0.5]]]),
             body_pos_w=t([[[9.0, 9.0, 9.0], [9.0, 9.0, 9.0]]]))  # the absolute reference must not be used
    env = NS(ref=ref, robot=robot)
    close(rewards.motion_body_pos(env, sigma=0.3), [math.exp(-0.025 / 0.09)])
    # PAiD's subsets: body 1 alone -> 0.04
    env.layout = NS(tracked_indices=lambda names: [["b0", "b1"].index(n) for n in names])
    close(rewards.motion_body_pos(env, sigma=0.3, bodies=["b1"]), [math.exp(-0.04 / 0.09)])


def test_motion_body_ori_is_the_mean_squared_angle_against_the_relative_reference():
    # body 0: 0.2 rad about z, body 1: 0.4 rad about y -> mean(0.04, 0.16) = 0.1
    robot = NS(body_quat_w=t([[IDENT, IDENT]]))
    ref = NS(body_quat_rel_w=t([[q_axis("z", math.degrees(0.2)), q_axis("y", -math.degrees(0.4))]]),
             body_quat_w=t([[q_axis("x", 90.0), q_axis("x", 90.0)]]))
    close(rewards.motion_body_ori(NS(ref=ref, robot=robot), sigma=0.4), [math.exp(-0.1 / 0.16)])


def test_motion_body_lin_vel():
    # |(1,0,0)|^2 = 1 and |(0,0,2)|^2 = 4 -> mean 2.5; sigma 2 -> exp(-2.5 / 4)
    robot = NS(body_lin_vel_w=t([[[1.0, 0.0, 0.0], [0.0, 0.0, -1.0]]]))
    ref = NS(body_lin_vel_w=t([[[2.0, 0.0, 0.0], [0.0, 0.0, 1.0]]]))
    close(rewards.motion_body_lin_vel(NS(ref=ref, robot=robot), sigma=2.0), [math.exp(-2.5 / 4.0)])


def test_motion_body_ang_vel():
    # one body off by pi rad/s, one exact: mean pi^2 / 2; sigma pi -> exp(-1/2)
    robot = NS(body_ang_vel_w=t([[[0.0, 0.0, 0.0], [1.0, 2.0, 3.0]]]))
    ref = NS(body_ang_vel_w=t([[[0.0, 0.0, math.pi], [1.0, 2.0, 3.0]]]))
    close(rewards.motion_body_ang_vel(NS(ref=ref, robot=robot), sigma=math.pi), [math.exp(-0.5)])


def test_motion_feet_lin_vel_reads_only_the_feet():
    # feet are bodies 0 and 2; body 1 has a huge error that must not count; foot 2 off by 0.5 m/s
    robot = NS(body_lin_vel_w=t([[[0.0, 0.0, 0.0], [50.0, 0.0, 0.0], [0.5, 0.0, 0.0]]]))
    ref = NS(body_lin_vel_w=t([[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]]))
    env = NS(ref=ref, robot=robot, feet_idx=[0, 2])
    close(rewards.motion_feet_lin_vel(env, sigma=0.5), [math.exp(-0.125 / 0.25)])


# -- task rewards ------------------------------------------------------------------------------------------------------

def test_error_ball_to_target():
    # world 0: no contact -> 0 (even with a small distance); world 1: contacted, post-contact min 0.6 m;
    # world 2: contacted and a success (within the shot threshold) -> 1
    soccer = NS(contacted=t([False, True, True], torch.bool), success=t([False, False, True], torch.bool),
                min_dist_post=t([0.1, 0.6, 0.3]))
    s = 0.25
    close(rewards.error_ball_to_target(NS(soccer=soccer), sigma=s), [0.0, math.exp(-0.36 / s**2), 1.0])


def _ballistic_env():
    inf = float("inf")
    p = t([[1.0, 0.0, 0.2], [1.0, 0.0, R_BALL], [1.0, 0.0, 0.2], [1.0, 0.0, 0.2], [1.0, 0.0, 0.2]])
    v = t([[5.0, 1.0, 3.0], [2.0, 0.0, 0.0], [-5.0, 1.0, 3.0], [5.0, 1.0, 3.0], [5.0, 1.0, 3.0]])
    tgt = t([[3.0, 0.5, 0.4], [3.0, 0.0, R_BALL], [3.0, 0.5, 0.4], [3.0, 0.5, 0.4], [3.0, 0.5, 0.4]])
    soccer = NS(contacted=t([True, True, True, True, False], torch.bool),
                crossed=t([False, False, False, True, False], torch.bool),
                cross_point=t([[inf] * 3, [inf] * 3, [inf] * 3, [3.0, 0.8, 0.4], [0.0] * 3]))
    return NS(ball=NS(pos=p, vel=v, radius=R_BALL), target_pos=tgt, soccer=soccer)


def test_predicted_error_ball_to_target():
    env = _ballistic_env()
    s = 0.5
    # world 0: t* = (3 - 1) / 5 = 0.4 s; p_hat = (3, 0.4, 0.2 + 3 * 0.4 - g/2 * 0.16)
    z = 0.2 + 3.0 * 0.4 - 0.5 * G * 0.4**2
    d2 = 0.0 + (0.4 - 0.5) ** 2 + (z - 0.4) ** 2
    # world 1: t* = 1 s, the ballistic z (0.115 - 4.905) is clamped to the ball radius -> p_hat = target -> 1
    # world 2: moving away from the goal (t* < 0) -> 0
    # world 3: crossed: the actual crossing point, 0.3 m to the side -> exp(-0.09 / sigma^2)
    # world 4: no contact -> 0
    expected = [math.exp(-d2 / s**2), 1.0, 0.0, math.exp(-0.09 / s**2), 0.0]
    close(rewards.predicted_error_ball_to_target(env, sigma=s), expected, atol=1e-5, rtol=1e-4)
    assert env.ball.pos[1, 2] == pytest.approx(R_BALL)  # the term changes nothing it reads


def test_goal_reward_burst():
    env = NS(soccer=NS(burst_left=t([0, 1, 10], torch.long)))
    close(rewards.goal_reward_burst(env), [0.0, 1.0, 1.0])


def test_robot_ball_contact():
    sf, sg, vmin, fth = 0.5, 2.0, 2.0, 2.0
    ball = t([[1.0, 0.0, R_BALL]] * 3)
    # world 0: before contact, foot 0.5 m from the ball surface; d_hat = 3 m; ball at 5 m/s; force 1 N
    # world 1: contacted (R_contact = 1 although the foot is 2 m away); d_hat 0.5 <= sigma_g / 2 -> R_goal = 1;
    #          |v| = |(0, 3, 4)| = 5; force 10 N saturates
    # world 2: ball slower than v_min and no force: R_vel = R_force = 0 -> 0
    foot = t([[1.0 - (R_BALL + 0.5), 0.0, R_BALL], [-1.0, 0.0, R_BALL], [1.0 - R_BALL, 0.0, R_BALL]])
    env = NS(robot=NS(kick_foot_pos=foot),
             ball=NS(pos=ball, vel=t([[5.0, 0.0, 0.0], [0.0, 3.0, 4.0], [1.0, 0.0, 0.0]]), radius=R_BALL),
             soccer=NS(contacted=t([False, True, False], torch.bool), min_dist_all=t([3.0, 0.5, 1.0]),
                       kick_force=t([1.0, 10.0, 0.0])))
    r_c0 = math.exp(-0.5 / sf)                               # exp(-1)
    r_g0 = math.exp(-((3.0 - sg / 2) ** 2) / (2 * sg) ** 2)  # exp(-4 / 16)
    r_v = 1.0 - math.exp(-((5.0 - vmin) ** 2) / 10.0)        # 1 - exp(-0.9)
    expected = [(r_c0 + r_g0) * (r_v + 1.0 / fth) / 4, (1.0 + 1.0) * (r_v + 1.0) / 4, 0.0]
    close(rewards.robot_ball_contact(env, sigma_f=sf, sigma_g=sg, v_min=vmin, f_thresh=fth), expected)


def test_contact_orientation():
    # ball -> target is (3, 4, 0) / 5; foot 0.2 m off the ball surface, sigma_f 0.4 -> proximity exp(-0.5)
    ball = t([[1.0, 0.0, R_BALL]] * 4)
    target = t([[4.0, 4.0, R_BALL]] * 4)
    foot = ball.clone()
    foot[:3, 0] -= R_BALL + 0.2
    # world 0: foot moving along +x -> cos 0.6; world 1: along -x -> cos < 0 -> 0; world 2: contacted -> 0;
    # world 3: foot touching the ball (gap 0) moving straight at the target (any speed) -> 1
    vel = t([[1.0, 0.0, 0.0], [-1.0, 0.0, 0.0], [1.0, 0.0, 0.0], [6.0, 8.0, 0.0]])
    env = NS(ball=NS(pos=ball, radius=R_BALL), target_pos=target, robot=NS(kick_foot_pos=foot, kick_foot_vel=vel),
             soccer=NS(contacted=t([False, False, True, False], torch.bool)))
    close(rewards.contact_orientation(env, sigma_f=0.4), [0.6 * math.exp(-0.5), 0.0, 0.0, 1.0])


def test_ankle_ball_distance():
    # gap 0.25 m, sigma 0.5 -> 1 / (1 + 0.25) = 0.8; contacted -> 0; foot inside the ball (gap clamped) -> 1
    ball = t([[1.0, 0.0, R_BALL]] * 3)
    foot = t([[1.0, R_BALL + 0.25, R_BALL], [1.0, R_BALL + 0.25, R_BALL], [1.0, 0.05, R_BALL]])
    env = NS(ball=NS(pos=ball, radius=R_BALL), robot=NS(kick_foot_pos=foot),
             soccer=NS(contacted=t([False, True, False], torch.bool)))
    close(rewards.ankle_ball_distance(env, sigma=0.5), [0.8, 0.0, 1.0])


def test_torso_ball_distance_is_horizontal():
    # torso 0.9 m up (height must not count); ball at xy distance 1 -> ((1 - 0.3) / 0.5)^2 = 1.96 -> 1 / 2.96;
    # xy distance 0.2 < offset -> 1; contacted -> 0
    anchor = t([[0.0, 0.0, 0.9]] * 3)
    ball = t([[0.8, 0.6, R_BALL], [0.2, 0.0, R_BALL], [0.8, 0.6, R_BALL]])
    env = NS(robot=NS(anchor_pos_w=anchor), ball=NS(pos=ball), soccer=NS(contacted=t([False, False, True], torch.bool)))
    close(rewards.torso_ball_distance(env, sigma=0.5, offset=0.3), [1.0 / 2.96, 1.0, 0.0])


def test_ball_velocity():
    # post-contact speed 5 -> 5 / 6; no contact -> 0; ball at rest -> 0
    env = NS(ball=NS(vel=t([[3.0, 4.0, 0.0], [3.0, 4.0, 0.0], [0.0, 0.0, 0.0]])),
             soccer=NS(contacted=t([True, False, True], torch.bool)))
    close(rewards.ball_velocity(env), [5.0 / 6.0, 0.0, 0.0])


def test_alive():
    close(rewards.alive(NS(terminated=t([False, True], torch.bool))), [1.0, 0.0])


# -- regularization rewards (positive magnitudes; the table's weights carry the sign) ----------------------------------

def test_action_rate():
    env = NS(actions=t([[1.0, 2.0, 0.0]]), prev_actions=t([[0.5, 2.5, 0.0]]))
    close(rewards.action_rate(env), [0.5])
    # PAiD's variants: the named joints only (0.25), and the clamp (0.5 -> 0.3)
    env.scene = NS(joint_names=["a_joint", "b_joint", "c_joint"])
    close(rewards.action_rate(env, joints=["a_joint", "c_joint"]), [0.25])
    close(rewards.action_rate(env, max_value=0.3), [0.3])


def test_action_smoothness():
    # a - 2 a' + a'' = (0.25, -2, 3) -> 0.0625 + 4 + 9
    env = NS(actions=t([[1.0, 0.0, 3.0]]), prev_actions=t([[0.5, 1.0, 1.0]]), prev_prev_actions=t([[0.25, 0.0, 2.0]]))
    close(rewards.action_smoothness(env), [13.0625])


def test_feet_slip():
    # feet are bodies 0 and 2; only feet in contact count, horizontal speed only
    vel = t([[[1.0, 2.0, 5.0], [9.0, 9.0, 9.0], [3.0, 0.0, 0.0]],
             [[0.5, 0.0, 0.0], [9.0, 9.0, 9.0], [0.0, 0.5, 9.0]]])
    env = NS(robot=NS(body_lin_vel_w=vel), feet_idx=[0, 2], contacts=NS(feet=t([[True, False], [True, True]], torch.bool)))
    close(rewards.feet_slip(env), [5.0, 0.5])


def test_no_fly():
    env = NS(contacts=NS(feet=t([[False, False], [True, False], [True, True]], torch.bool)))
    close(rewards.no_fly(env), [1.0, 0.0, 0.0])


def test_joint_velocity():
    close(rewards.joint_velocity(NS(robot=NS(joint_vel=t([[1.0, -2.0, 0.5]])))), [5.25])


def test_joint_torque():
    close(rewards.joint_torque(NS(joint_torque=t([[10.0, -20.0]]))), [500.0])


def test_joint_limit_is_the_distance_beyond_the_soft_limits():
    soft = t([[-1.0, 1.0], [-0.5, 0.5], [0.0, 2.0]])
    # world 0: hi + 0.1 on joint 0, lo - 0.05 on joint 1 -> 0.15; world 1: inside -> 0;
    # world 2: lo - 0.2, hi + 0.2, exactly at hi -> 0.4
    q = t([[1.1, -0.55, 1.0], [0.0, 0.0, 1.0], [-1.2, 0.7, 2.0]])
    close(rewards.joint_limit(NS(robot=NS(joint_pos=q), soft_limits=soft)), [0.15, 0.0, 0.4], atol=1e-5)


def test_undesired_contacts():
    close(rewards.undesired_contacts(NS(contacts=NS(undesired=t([True, False], torch.bool)))), [1.0, 0.0])


def test_feet_contact_time():
    env = NS(contacts=NS(short_liftoff=t([[True, True], [True, False], [False, False]], torch.bool)))
    close(rewards.feet_contact_time(env), [2.0, 1.0, 0.0])


# -- observations ------------------------------------------------------------------------------------------------------

def test_reference_and_proprioceptive_pass_throughs():
    ref = NS(joint_pos=t([[0.1, -0.2]]), joint_vel=t([[1.0, 2.0]]))
    env = NS(ref=ref, robot=NS(imu_ang_vel=t([[0.1, 0.2, 0.3]]), imu_lin_vel=t([[1.0, 0.0, -1.0]]),
                               joint_vel=t([[3.0, -4.0]])), actions=t([[0.5, 0.25]]))
    close(observations.ref_joint_pos(env), [[0.1, -0.2]])
    close(observations.ref_joint_vel(env), [[1.0, 2.0]])
    close(observations.base_ang_vel(env), [[0.1, 0.2, 0.3]])
    close(observations.base_lin_vel(env), [[1.0, 0.0, -1.0]])
    close(observations.joint_vel(env), [[3.0, -4.0]])
    close(observations.last_action(env), [[0.5, 0.25]])


def test_joint_pos_rel_adds_the_encoder_bias_and_removes_the_default():
    env = NS(robot=NS(joint_pos=t([[0.5, -0.2]])), encoder_bias=t([[0.01, 0.02]]), default_joint_pos=t([0.3, 0.1]))
    close(observations.joint_pos_rel(env), [[0.21, -0.28]])


def test_anchor_pos_b_is_in_the_robot_anchor_frame():
    # world 0: robot yawed 90 deg (facing +y), reference 1 m ahead in world x -> (0, -1, 0) in the robot frame
    # world 1: robot not rotated -> (1, 0, 0); world 2: robot rolled 90 deg about x, reference 1 m above -> (0, 1, 0)
    robot = NS(anchor_pos_w=t([[1.0, 1.0, 0.8], [1.0, 1.0, 0.8], [0.0, 0.0, 0.8]]),
               anchor_quat_w=t([q_axis("z", 90.0), IDENT, q_axis("x", 90.0)]))
    ref = NS(anchor_pos_w=t([[2.0, 1.0, 0.8], [2.0, 1.0, 0.8], [0.0, 0.0, 1.8]]))
    close(observations.anchor_pos_b(NS(robot=robot, anchor_cue=(ref.anchor_pos_w, None))), [[0.0, -1.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]])


# rot6d (rotations.rot6d): the first two columns of R, row-major [R00, R01, R10, R11, R20, R21]
ROT6D_IDENT = [1.0, 0.0, 0.0, 1.0, 0.0, 0.0]
ROT6D_YAW_P90 = [0.0, -1.0, 1.0, 0.0, 0.0, 0.0]   # Rz(+90) = [[0, -1, 0], [1, 0, 0], [0, 0, 1]]
ROT6D_YAW_M90 = [0.0, 1.0, -1.0, 0.0, 0.0, 0.0]   # Rz(-90)


def test_anchor_ori_b_is_the_rotation_from_the_robot_to_the_reference():
    # world 0: equal (identity); world 1: reference yawed +90 from the robot;
    # world 2: robot yawed +90 from the reference
    robot = NS(anchor_quat_w=t([q_axis("z", 30.0), IDENT, q_axis("z", 90.0)]))
    ref = NS(anchor_quat_w=t([q_axis("z", 30.0), q_axis("z", 90.0), IDENT]))
    close(observations.anchor_ori_b(NS(robot=robot, anchor_cue=(None, ref.anchor_quat_w))), [ROT6D_IDENT, ROT6D_YAW_P90, ROT6D_YAW_M90])


def test_anchor_ori_b_pitch_uses_the_row_major_two_column_layout():
    # Ry(+90) = [[0, 0, 1], [0, 1, 0], [-1, 0, 0]] -> [R00, R01, R10, R11, R20, R21] = [0, 0, 0, 1, -1, 0]
    robot = NS(anchor_quat_w=t([IDENT]))
    ref = NS(anchor_quat_w=t([q_axis("y", 90.0)]))
    close(observations.anchor_ori_b(NS(robot=robot, anchor_cue=(None, ref.anchor_quat_w))), [[0.0, 0.0, 0.0, 1.0, -1.0, 0.0]])


def test_anchor_ori_b_with_rotations_that_do_not_commute():
    # robot yawed +90, reference = Rz(+90) Rx(+90): q_rob^-1 q_ref = Rx(+90) (q_ref q_rob^-1 would be Ry(+90))
    robot = NS(anchor_quat_w=t([q_axis("z", 90.0)]))
    ref = NS(anchor_quat_w=t([[0.5, 0.5, 0.5, 0.5]]))
    close(observations.anchor_ori_b(NS(robot=robot, anchor_cue=(None, ref.anchor_quat_w))), [[1.0, 0.0, 0.0, 0.0, 0.0, 1.0]])


def _framed_env():
    """Torso (tracked body 0) at the origin, unrotated; pelvis (body 1) at (1, 0, 0.7) yawed 90 deg."""
    robot = bodies([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.7]]], quat=[[IDENT, q_axis("z", 90.0)]])
    layout = NS(tracked_index=lambda name: {"torso_link": 0, "pelvis": 1}[name])
    return NS(robot=robot, layout=layout, ball=NS(pos=t([[2.0, 0.0, 0.7]])), target_pos=t([[1.0, 3.0, 0.7]]))


def test_ball_pos_b_in_the_named_body_frame():
    env = _framed_env()
    # 1 m ahead of the pelvis in world x; the pelvis faces +y -> (0, -1, 0) in its frame
    close(observations.ball_pos_b(env, frame_body="pelvis"), [[0.0, -1.0, 0.0]])
    close(observations.ball_pos_b(env, frame_body="torso_link"), [[2.0, 0.0, 0.7]])


def test_target_pos_b_in_the_named_body_frame():
    env = _framed_env()
    # 3 m to the pelvis' world +y, which is its forward axis -> (3, 0, 0)
    close(observations.target_pos_b(env, frame_body="pelvis"), [[3.0, 0.0, 0.0]])
    close(observations.target_pos_b(env, frame_body="torso_link"), [[1.0, 3.0, 0.7]])


def _anchor_yawed_env():
    """Anchor (body 0) at (1, 1, 0) yawed +90; body 1 at (1, 2, 0.5) yawed 180."""
    return NS(robot=bodies([[[1.0, 1.0, 0.0], [1.0, 2.0, 0.5]]], quat=[[q_axis("z", 90.0), q_axis("z", 180.0)]],
                           lin=[[[1.0, 0.0, 0.0], [0.0, 2.0, 3.0]]], ang=[[[0.0, 0.0, 1.0], [1.0, 0.0, 0.0]]]))


def test_body_pos_b():
    # body 1 is (0, 1, 0.5) from the anchor in world, i.e. straight ahead of the +y-facing anchor -> (1, 0, 0.5)
    close(observations.body_pos_b(_anchor_yawed_env()), [[0.0, 0.0, 0.0, 1.0, 0.0, 0.5]])


# (0.5, 0.5, 0.5, 0.5) = Rz(+90) Rx(+90) (120 deg about (1, 1, 1): x -> y -> z -> x); seen from a frame yawed +90
# it is Rx(+90) = [[1, 0, 0], [0, 0, -1], [0, 1, 0]]; the wrong-sided product would give Ry(+90)
Q_ZX = [0.5, 0.5, 0.5, 0.5]
ROT6D_ROLL_P90 = [1.0, 0.0, 0.0, 0.0, 0.0, 1.0]


def test_body_ori_b():
    # world 0: anchor relative to itself: identity; body 1 is yawed 180 - 90 = +90 relative to the anchor
    close(observations.body_ori_b(_anchor_yawed_env()), [ROT6D_IDENT + ROT6D_YAW_P90])
    # world 1: body 1 rolled +90 about the anchor's own x axis (rotations that do not commute)
    env = NS(robot=bodies([[[0.0, 0.0, 0.0], [0.0, 0.0, 0.0]]], quat=[[q_axis("z", 90.0), Q_ZX]]))
    close(observations.body_ori_b(env), [ROT6D_IDENT + ROT6D_ROLL_P90])


def test_body_lin_vel_b():
    # world (1, 0, 0) -> (0, -1, 0); world (0, 2, 3) -> (2, 0, 3) in the +y-facing anchor frame
    close(observations.body_lin_vel_b(_anchor_yawed_env()), [[0.0, -1.0, 0.0, 2.0, 0.0, 3.0]])


def test_body_ang_vel_b():
    # world (0, 0, 1) is unchanged by a yaw; world (1, 0, 0) -> (0, -1, 0)
    close(observations.body_ang_vel_b(_anchor_yawed_env()), [[0.0, 0.0, 1.0, 0.0, -1.0, 0.0]])


# -- terminations (both sides of every threshold) ----------------------------------------------------------------------

def test_anchor_height():
    # dz = 0, +0.2, -0.3, +0.3 against 0.25 (absolute value)
    env = NS(ref=NS(anchor_pos_w=t([[0.0, 0.0, 0.8]] * 4)),
             robot=NS(anchor_pos_w=t([[5.0, 5.0, 0.8], [0.0, 0.0, 0.6], [0.0, 0.0, 1.1], [0.0, 0.0, 0.5]])))
    assert terminations.anchor_height(env, threshold=0.25).tolist() == [False, False, True, True]
    assert terminations.anchor_height(env, threshold=0.35).tolist() == [False, False, False, False]


def test_anchor_drift():
    # horizontal distance 0, 0.4 (0.24, 0.32), 0.6, and a 1 m height error that must not count
    env = NS(ref=NS(anchor_pos_w=t([[1.0, 2.0, 0.8]] * 4)),
             robot=NS(anchor_pos_w=t([[1.0, 2.0, 0.8], [1.24, 2.32, 0.8], [0.4, 2.0, 0.8], [1.0, 2.0, 1.8]])))
    assert terminations.anchor_drift(env, threshold=0.5).tolist() == [False, False, True, False]
    assert terminations.anchor_drift(env, threshold=0.3).tolist() == [False, True, True, False]


def test_anchor_orientation():
    # robot rolled by theta, reference upright: |g_z^ref - g_z^rob| = 1 - cos(theta).
    # 60 deg -> 0.5; 78 deg -> 0.792; 80 deg -> 0.826; reference rolled 90, robot upright -> 1; pure yaw -> 0
    assert 1 - math.cos(math.radians(78)) < 0.8 < 1 - math.cos(math.radians(80))
    robot = t([q_axis("x", 60.0), q_axis("x", 78.0), q_axis("y", -80.0), IDENT, q_axis("z", 170.0)])
    ref = t([IDENT, IDENT, IDENT, q_axis("x", 90.0), IDENT])
    env = NS(num_envs=5, gravity_dir=t([0.0, 0.0, -1.0]), ref=NS(anchor_quat_w=ref), robot=NS(anchor_quat_w=robot))
    assert terminations.anchor_orientation(env, threshold=0.8).tolist() == [False, False, True, True, False]


def test_end_effector_height():
    # end effectors are bodies 1 and 2; body 0 (not an end effector) 1 m off must not count; xy must not count
    ref = [[0.0, 0.0, 1.0], [0.0, 0.0, 0.5], [0.0, 0.0, 0.1]]
    rob = [[[0.0, 0.0, 2.0], [0.0, 0.0, 0.5], [0.0, 0.0, 0.1]],   # non-EE off
           [[0.0, 0.0, 1.0], [0.0, 0.0, 0.5], [0.0, 0.0, 0.4]],   # EE 2: -0.3
           [[0.0, 0.0, 1.0], [3.0, 3.0, 0.7], [0.0, 0.0, 0.1]],   # EE 1: +0.2, big xy error
           [[0.0, 0.0, 1.0], [0.0, 0.0, 0.2], [0.0, 0.0, 0.1]]]   # EE 1: -0.3 the other way (ref above)
    env = NS(ee_idx=[1, 2], ref=NS(body_pos_rel_w=t([ref] * 4)), robot=NS(body_pos_w=t(rob)))
    assert terminations.end_effector_height(env, threshold=0.25).tolist() == [False, True, False, True]


def test_instability():
    qvel = torch.zeros(6, 2)
    qvel[3, 1] = -150.0
    qvel[5, 0] = 100.0  # exactly at the bound: fine
    finite = t([True, False, False, True, True, True], torch.bool)  # worlds 1, 2: a NaN/inf read as zeros
    stalled = t([False, False, False, False, True, False], torch.bool)
    env = NS(qvel_full=qvel, state_finite=finite, stalled=stalled)
    assert terminations.instability(env, max_qvel=100.0).tolist() == [False, True, True, True, True, False]


def test_nonfinite_state():
    env = NS(state_finite=t([True, False, True], torch.bool))
    assert terminations.nonfinite_state(env).tolist() == [False, True, False]


# -- events: pure samplers ---------------------------------------------------------------------------------------------

def _event_env(**kw):
    from robonaldo.core.streams import GeneratorStream

    return NS(device=torch.device("cpu"), random=GeneratorStream(torch.Generator().manual_seed(0)), **kw)


def test_goal_area_target_bounds():
    env = _event_env(goal_plane_x=5.0, target_area=(8.0, 2.0))
    x = events.goal_area_target(env, 4000)
    assert x.shape == (4000, 3)
    assert torch.all(x[:, 0] == 5.0)
    assert x[:, 1].min() >= -4.0 and x[:, 1].max() <= 4.0   # width 8 centred on y = 0
    assert x[:, 2].min() >= 0.0 and x[:, 2].max() <= 2.0    # height 2 from the ground
    # and the whole area is used
    assert x[:, 1].min() < -3.8 and x[:, 1].max() > 3.8 and x[:, 2].min() < 0.1 and x[:, 2].max() > 1.9


def _regime_env(strike=50):
    return _event_env(ball=NS(nominal=t([1.0, -0.2, R_BALL]), radius=R_BALL), motion=NS(strike_frame=strike),
                      step_dt=0.02)


def test_regime_ball_with_zero_speed_is_a_stationary_ball_at_the_aim_point():
    env = _regime_env()
    frames = t([0, 10, 49, 50, 80], torch.long)
    ball, vel = events.regime_ball(env, 5, frames, half_width=0.0, speed=[0.0, 0.0], incoming_half_angle_deg=60.0,
                                   arrival_jitter_s=0.25)
    close(ball, [[1.0, -0.2, R_BALL]] * 5)
    close(vel, torch.zeros(5, 3))
    # with a square: anywhere within +-0.5 of the nominal ball, still at rest on the ground
    ball, vel = events.regime_ball(env, 2000, torch.zeros(2000, dtype=torch.long), half_width=0.5, speed=[0.0, 0.0],
                                   incoming_half_angle_deg=0.0, arrival_jitter_s=0.0)
    assert (ball[:, 0] - 1.0).abs().max() <= 0.5 and (ball[:, 1] + 0.2).abs().max() <= 0.5
    assert (ball[:, 0] - 1.0).abs().max() > 0.45 and (ball[:, 1] + 0.2).abs().max() > 0.45
    close(ball[:, 2], torch.full((2000,), R_BALL))
    assert torch.all(vel == 0)


def test_regime_ball_rolls_at_the_robot_and_arrives_at_the_strike():
    # straight incoming (-x) at 2 m/s, strike at frame 50 (dt 0.02): from frame 40 the ball starts 0.2 s, i.e.
    # 0.4 m, beyond the aim point; from frames 50 and 60 it starts at the aim point
    env = _regime_env()
    ball, vel = events.regime_ball(env, 3, t([40, 50, 60], torch.long), half_width=0.0, speed=[2.0, 2.0],
                                   incoming_half_angle_deg=0.0, arrival_jitter_s=0.0)
    close(ball, [[1.4, -0.2, R_BALL], [1.0, -0.2, R_BALL], [1.0, -0.2, R_BALL]])
    close(vel, [[-2.0, 0.0, 0.0]] * 3)


def test_regime_ball_incoming_directions_stay_within_the_half_angle():
    env = _regime_env()
    ball, vel = events.regime_ball(env, 2000, torch.zeros(2000, dtype=torch.long), half_width=0.0, speed=[3.0, 3.0],
                                   incoming_half_angle_deg=60.0, arrival_jitter_s=0.0)
    angle = torch.rad2deg(torch.atan2(vel[:, 1], -vel[:, 0]))  # 0 = straight at the robot (-x)
    assert angle.abs().max() <= 60.0 + 1e-3 and angle.abs().max() > 55.0
    close(vel.norm(dim=-1), torch.full((2000,), 3.0))
    # it starts 3 m/s x 50 frames x 0.02 s = 3 m back along its path from the aim point
    close((ball - torch.tensor([1.0, -0.2, R_BALL])).norm(dim=-1), torch.full((2000,), 3.0), atol=1e-4, rtol=1e-5)


def test_frames_before_strike():
    def frames(strike, lead_s):
        return events.frames_before_strike(_event_env(motion=NS(strike_frame=strike), step_dt=0.02), 3,
                                           lead_s=lead_s)

    assert frames(100, 1.1).tolist() == [45, 45, 45]   # 1.1 s = 55 steps before frame 100
    assert frames(100, 0.5).tolist() == [75, 75, 75]
    assert frames(100, 0.035).tolist() == [98, 98, 98]   # 1.75 steps round to 2 (not truncated to 1)
    assert frames(100, 0.025).tolist() == [99, 99, 99]   # 1.25 steps round to 1 (not up to 2)
    assert frames(30, 1.1).tolist() == [0, 0, 0]       # clamped at the clip start
    assert frames(-1, 1.1).tolist() == [0, 0, 0]       # no strike frame
    assert frames(100, 1.1).dtype == torch.long


def test_restitution_to_dampratio():
    z = events.restitution_to_dampratio(t([1.0, 0.5, 1e-4]))
    ln_half, ln_small = math.log(0.5), math.log(1e-4)
    expected = [0.0, -ln_half / math.sqrt(math.pi**2 + ln_half**2), -ln_small / math.sqrt(math.pi**2 + ln_small**2)]
    close(z, expected)
    assert z[1] == pytest.approx(0.2154, abs=1e-4)
    # the inverse relation of a damped spring: e = exp(-z pi / sqrt(1 - z^2)) recovers 0.5
    assert math.exp(-z[1].item() * math.pi / math.sqrt(1 - z[1].item() ** 2)) == pytest.approx(0.5, rel=1e-5)
    # e -> 0 approaches critical damping, monotonically
    zz = events.restitution_to_dampratio(t([0.5, 0.1, 1e-2, 1e-3, 1e-5]))
    assert torch.all(zz[1:] > zz[:-1]) and zz[-1] > 0.96 and torch.all(zz <= 1.0)


def test_restitution_zero_is_critical_damping():
    assert events.restitution_to_dampratio(t([0.0])).item() == pytest.approx(1.0, abs=1e-3)


# -- the term tables ---------------------------------------------------------------------------------------------------

def test_bind_rejects_an_unknown_term_naming_the_valid_ones():
    with pytest.raises(TermTableError) as e:
        bind(rewards, "reward.task", "ball_speed", None, {}, leading=1)
    msg = str(e.value)
    assert "reward.task.ball_speed" in msg and "'ball_speed'" in msg and "valid terms" in msg
    for name in ("ball_velocity", "alive", "joint_limit", "motion_body_pos"):
        assert repr(name) in msg
    assert "_kick_foot_ball_gap" not in msg  # private helpers are not terms
    assert "_command_xy" not in msg
    with pytest.raises(TermTableError, match="valid terms: .*'ball_pos_b'"):
        bind(observations, "observation.actor", "x", "ball_pos_world", {}, leading=1)


def test_bind_rejects_wrong_parameters_naming_what_the_term_takes():
    with pytest.raises(TermTableError) as e:
        bind(rewards, "reward.task", "ankle_ball_distance", None, {"sigmaa": 0.5}, leading=1)
    msg = str(e.value)
    assert "rewards.ankle_ball_distance" in msg and "'sigmaa'" in msg and "it takes ['sigma']" in msg
    with pytest.raises(TermTableError, match=r"required \['frame_body'\]"):   # a missing required parameter
        bind(observations, "observation.actor", "ball_pos_b", None, {}, leading=1)
    with pytest.raises(TermTableError, match="it takes"):                      # a parameter of a parameterless term
        bind(terminations, "termination", "anchor_height", None, {"threshold": 0.25, "axis": 2}, leading=1)
    # a fitting row binds and evaluates as the plain function
    fn = bind(rewards, "reward.task", "ankle_ball_distance", None, {"sigma": 0.5}, leading=1)
    env = NS(ball=NS(pos=t([[0.0, 0.0, 0.0]]), radius=R_BALL), robot=NS(kick_foot_pos=t([[R_BALL + 0.25, 0.0, 0.0]])),
             soccer=NS(contacted=t([False], torch.bool)))
    close(fn(env), [0.8])


# -- PAiD's Stage-II terms and HDMI's interaction term (baselines.md sections 2.2 and 3) -----------------------------

def test_flat_orientation_l2_is_the_squared_tilt_of_gravity_in_the_root_frame():
    # root pitched 30 deg about y: gravity in the root frame (sin 30 ... ) -> xy^2 = sin^2(30) = 0.25; upright: 0
    robot = bodies([[[0.0, 0.0, 0.8]], [[0.0, 0.0, 0.8]]], quat=[[q_axis("y", 30)], [q_axis("z", 70)]])
    env = NS(robot=robot, root_idx=0, gravity_dir=t([0.0, 0.0, -1.0]))
    close(rewards.flat_orientation_l2(env), [0.25, 0.0], atol=1e-6)


def test_feet_separation_is_one_beyond_the_minimum_and_a_gaussian_below():
    # feet 0.3 m apart -> 1; 0.12 m -> exp(-(0.5 - 1)^2 / 0.5^2) = exp(-1); the height difference is ignored
    robot = bodies([[[0.0, 0.15, 0.0], [0.0, -0.15, 0.0]], [[0.0, 0.06, 0.0], [0.0, -0.06, 0.4]]])
    env = NS(robot=robot, feet_idx=[0, 1])
    close(rewards.feet_separation(env, min_distance=0.24, sigma=0.5), [1.0, math.exp(-1.0)])


def _soccer(contacted, contact_step, ball_at_contact=None, anchor_at_contact=None, kick_force=None):
    n = len(contacted)
    return NS(contacted=t(contacted, torch.bool), contact_step=t(contact_step, torch.long),
              ball_at_contact=t(ball_at_contact or [[0.0, 0.0, 0.0]] * n),
              anchor_at_contact=t(anchor_at_contact or [[0.0, 0.0, 0.0]] * n),
              kick_force=t(kick_force or [0.0] * n))


def test_target_point_proximity_is_frozen_at_the_first_contact():
    # world 0, no contact: anchor-ball 2 m (xy) -> exp(-4 / 16); world 1: contacted when 1 m apart -> exp(-1 / 16)
    # although the anchor is now 3 m away
    robot = NS(anchor_pos_w=t([[0.0, 0.0, 0.8], [3.0, 0.0, 0.8]]))
    env = NS(robot=robot, ball=NS(pos=t([[2.0, 0.0, 0.1], [0.0, 0.0, 0.1]])),
             soccer=_soccer([False, True], [-1, 3], ball_at_contact=[[0, 0, 0], [1.0, 0.0, 0.1]],
                            anchor_at_contact=[[0, 0, 0], [0.0, 0.0, 0.8]]))
    close(rewards.target_point_proximity(env, sigma=4.0), [math.exp(-4 / 16), math.exp(-1 / 16)])


def test_target_point_contact_and_sideways_kick_pay_once_at_the_first_contact():
    # step 7: world 0 touched now, world 1 touched at step 5, world 2 never. Foot yawed 90 deg: its +y is world -x;
    # world 0's foot moves along (-1, 1)/sqrt2 -> cos 45 deg
    q = q_axis("z", 90)
    robot = bodies([[[0.0, 0.0, 0.0]]] * 3, quat=[[q]] * 3)
    robot.body_lin_vel_w = t([[[-1.0, 1.0, 0.0]], [[-1.0, 0.0, 0.0]], [[-1.0, 0.0, 0.0]]])   # the kick foot's
    env = NS(robot=robot,
             episode_length_buf=t([7, 7, 7], torch.long), soccer=_soccer([True, True, False], [7, 5, -1]))
    close(rewards.target_point_contact(env), [1.0, 0.0, 0.0])
    close(rewards.sideways_kick(env, axis=[0.0, 1.0, 0.0]), [math.cos(math.radians(45)), 0.0, 0.0], atol=1e-6)


def test_ball_direction_and_speed_terms_last_steps_control_steps_after_contact():
    # contact at step 10 with the ball at the origin, target along +x. Step 14 (5-step window: 10..14):
    # world 0: ball moves at 60 deg off the aim, 2 m/s -> exp(-(pi/3)^2 / 0.8^2), 1 - exp(-4 / 1.44)
    # world 1: contacted at step 9 -> out of the window at step 14 -> 0
    c60, s60 = math.cos(math.radians(60)), math.sin(math.radians(60))
    env = NS(target_pos=t([[5.0, 0.0, 0.5]] * 2), ball=NS(vel=t([[2 * c60, 2 * s60, 3.0]] * 2)),
             episode_length_buf=t([14, 14], torch.long), soccer=_soccer([True, True], [10, 9]))
    close(rewards.ball_velocity_direction_alignment(env, sigma=0.8, steps=5),
          [math.exp(-(math.pi / 3) ** 2 / 0.64), 0.0], atol=1e-5)
    close(rewards.ball_speed_reward(env, sigma=1.2, steps=5), [1 - math.exp(-4 / 1.44), 0.0], atol=1e-6)


def test_eef_contact_exp_against_a_hand_computed_contact_window():
    # strike frame 100, window +-3: frames 97 and 103 are inside, 96 and 104 outside (-> 1 whatever the state).
    # Ball at the origin, target along +x: p_tgt = (-0.115, 0, 0). Foot (no rotation) at (-0.365, 0, 0) + offset
    # (0.05, 0, 0) -> 0.2 m from p_tgt; tol 0.05 -> e = 0.15. Force 4 N < F_th 10 -> g = -6.
    # inside: 5 exp(-0.15 / 0.3) exp(-6 / 40); world 3 (inside, 25 N, foot on p_tgt - offset): 5 exp(0) exp(0) = 5
    n = 5
    foot = [[-0.365, 0.0, 0.0]] * 3 + [[-0.165, 0.0, 0.0], [-0.365, 0.0, 0.0]]
    robot = bodies([[p] for p in foot])   # the kick foot is body 0
    env = NS(robot=robot, ball=NS(pos=t([[0.0, 0.0, 0.0]] * n), radius=R_BALL),
             target_pos=t([[5.0, 0.0, 0.0]] * n), frame=t([97, 103, 96, 100, 104], torch.long),
             motion=NS(strike_frame=100), soccer=_soccer([False] * n, [-1] * n, kick_force=[4.0, 4.0, 4.0, 25.0, 4.0]))
    inside = 5 * math.exp(-0.15 / 0.3) * math.exp(-6 / 40)
    r = rewards.eef_contact_exp(env, sigma_p=0.3, sigma_f=40.0, f_thresh=10.0, gain=5.0, tol=0.05, window=3,
                                offset=[0.05, 0.0, 0.0])
    close(r, [inside, inside, 1.0, 5.0, 1.0], atol=1e-5)
    # a motion without a strike frame has no contact window: 1 everywhere
    env.motion = NS(strike_frame=-1)
    close(rewards.eef_contact_exp(env, 0.3, 40.0, 10.0, 5.0, 0.05, 3, [0.05, 0.0, 0.0]), [1.0] * n)


def test_projected_gravity_and_reference_anchor_angular_velocity_in_their_frames():
    # root yawed 90 deg: gravity stays (0, 0, -1); reference anchor yawed 90 deg spinning about world x -> its -y
    robot = bodies([[[0.0, 0.0, 0.8]]], quat=[[q_axis("z", 90)]])
    ref = bodies([[[0.0, 0.0, 0.8]]], quat=[[q_axis("z", 90)]], ang=[[[2.0, 0.0, 0.0]]])
    env = NS(robot=robot, ref=ref, root_idx=0, gravity_dir=t([0.0, 0.0, -1.0]))
    close(observations.projected_gravity(env), [[0.0, 0.0, -1.0]], atol=1e-6)
    close(observations.ref_anchor_ang_vel_b(env), [[0.0, -2.0, 0.0]], atol=1e-6)


TESTED = {
    rewards: {"motion_anchor_pos", "motion_anchor_ori", "motion_body_pos", "motion_body_ori", "motion_body_lin_vel",
              "motion_body_ang_vel", "motion_feet_lin_vel", "error_ball_to_target", "predicted_error_ball_to_target",
              "goal_reward_burst", "robot_ball_contact", "contact_orientation", "ankle_ball_distance",
              "torso_ball_distance", "ball_velocity", "alive", "action_rate", "action_smoothness", "feet_slip",
              "no_fly", "joint_velocity", "joint_torque", "joint_limit", "undesired_contacts", "feet_contact_time",
              "proximity_relaxation", "kick_ankle_ball_distance", "velocity_tracking", "feet_air_time",
              "flat_orientation_l2", "feet_separation", "target_point_proximity", "target_point_contact",
              "sideways_kick", "ball_velocity_direction_alignment", "ball_speed_reward", "eef_contact_exp"},
    observations: {"ref_joint_pos", "ref_joint_vel", "anchor_pos_b", "anchor_ori_b", "base_ang_vel", "joint_pos_rel",
                   "joint_vel", "last_action", "ball_pos_b", "target_pos_b", "body_pos_b", "body_ori_b",
                   "body_lin_vel_b", "body_ang_vel_b", "base_lin_vel", "projected_gravity", "ref_anchor_ang_vel_b"},
    terminations: {"anchor_height", "anchor_orientation", "end_effector_height", "instability", "nonfinite_state",
                   "fall_height", "fall_tilt", "anchor_drift"},
}


@pytest.mark.parametrize("module", list(TESTED), ids=lambda m: m.__name__)
def test_every_term_has_a_hand_computed_test(module):
    terms = set(term_functions(module))
    assert terms - TESTED[module] == set(), f"terms without a hand-computed test in {__file__}"
    assert TESTED[module] - terms == set(), "tested terms that no longer exist"
    if module is rewards:
        assert len(terms) == 37


# -- Stage 3: proximity relaxation and the locomotion terms ----------------------------------------------------------

def test_proximity_relaxation_at_the_window_edges():
    # Eq. prox_relax with mu = 0.2, d_near = 0.35, d_far = 1.0: g = mu below d_near, 1 beyond d_far, linear between
    d = t([0.0, 0.35, 0.675, 1.0, 2.0])
    close(rewards.proximity_relaxation(d, t(0.2), 0.35, 1.0), [0.2, 0.2, 0.6, 1.0, 1.0])
    # one row per term (mu [T, 1]) against every world's distance [1, N]
    g = rewards.proximity_relaxation(t([[0.35, 0.675]]), t([[0.05], [1.0]]), 0.35, 1.0)
    close(g, [[0.05, 0.525], [1.0, 1.0]])


def test_kick_ankle_ball_distance_is_centre_to_centre():
    env = NS(robot=NS(kick_foot_pos=t([[0.3, 0.4, 0.115]])), ball=NS(pos=t([[0.0, 0.0, 0.115]])))
    close(rewards.kick_ankle_ball_distance(env), [0.5])


def _loco_env(mode, command_xy, root_vel_xy, anchor_xy=(0.0, 0.0)):
    n = len(mode)
    anchor = t([[*anchor_xy, 0.8]] * n)
    robot = NS(anchor_pos_w=anchor, body_lin_vel_w=t([[[vx, vy, 0.0]] for vx, vy in root_vel_xy]))
    command = NS(pos_w=t([[x, y, 0.8] for x, y in command_xy]))
    return NS(num_envs=n, device="cpu", robot=robot, root_idx=0,
              modes=NS(command=command, locomoting=t([m == 0 for m in mode], torch.bool)))


def test_velocity_tracking_is_goal_directed_and_capped_in_locomotion_only():
    # v* = 0.7 min(|dp|, 1) dp/|dp|: world 0 command 0.5 m ahead -> v* = (0.35, 0), robot at (0.35, 0): exp(0) = 1
    # world 1: command 3 m to the left -> v* = (0, 0.7); robot still -> exp(-0.49 / 0.25)
    # world 2: same as world 0 but kicking -> 0
    env = _loco_env([0, 0, 1], [(0.5, 0.0), (0.0, 3.0), (0.5, 0.0)], [(0.35, 0.0), (0.0, 0.0), (0.35, 0.0)])
    close(rewards.velocity_tracking(env, sigma=0.5, gain=0.7, max_dist=1.0), [1.0, math.exp(-0.49 / 0.25), 0.0])


def test_feet_air_time_rewards_landings_after_long_swings_while_asked_to_move():
    # world 0: left foot lands after 0.4 s in the air -> 0.4 - 0.15; world 1: lands after 0.1 s -> -0.05;
    # world 2: lands after 0.4 s but the command is to stand (2 mm) -> 0; world 3: kicking -> 0
    env = _loco_env([0, 0, 0, 2], [(0.5, 0.0), (0.5, 0.0), (0.002, 0.0), (0.5, 0.0)], [(0.0, 0.0)] * 4)
    env.contacts = NS(last_air_time=t([[0.4, 0.0], [0.1, 0.0], [0.4, 0.0], [0.4, 0.0]]),
                      first=t([[True, False], [True, False], [True, False], [True, False]], torch.bool))
    close(rewards.feet_air_time(env, threshold=0.15, min_command=0.01), [0.25, -0.05, 0.0, 0.0])


def test_fall_rule_terms_read_the_anchors_height_and_tilt():
    import math
    from types import SimpleNamespace

    from robonaldo.task.terminations import fall_height, fall_tilt

    tilt = math.radians(70.0)   # about x: q = (cos t/2, sin t/2, 0, 0)
    quat = torch.tensor([[1.0, 0.0, 0.0, 0.0], [math.cos(tilt / 2), math.sin(tilt / 2), 0.0, 0.0]])
    env = SimpleNamespace(robot=SimpleNamespace(anchor_pos_w=torch.tensor([[0.0, 0.0, 0.78], [0.0, 0.0, 0.3]]),
                                                anchor_quat_w=quat))
    assert fall_height(env, min_height=0.4).tolist() == [False, True]
    assert fall_tilt(env, max_tilt_deg=60.0).tolist() == [False, True]
    assert fall_tilt(env, max_tilt_deg=80.0).tolist() == [False, False]
