# Unitree G1 29-DOF with the BeyondMimic actuator model (beyondmimic-in-mjlab section 2).
name: g1
natural_frequency_hz: 10.0    # PD natural frequency
damping_ratio: 2.0
action_scale_factor: 0.25     # action scale = factor * effort / stiffness
soft_joint_limit_factor: 0.9
init_height: 0.76             # m, pelvis height of the knees-bent keyframe
default_joint_pos:            # knees-bent keyframe; other joints 0
  left_hip_pitch_joint: -0.312
  right_hip_pitch_joint: -0.312
  left_knee_joint: 0.669
  right_knee_joint: 0.669
  left_ankle_pitch_joint: -0.363
  right_ankle_pitch_joint: -0.363
  left_elbow_joint: 0.6
  right_elbow_joint: 0.6
  left_shoulder_pitch_joint: 0.2
  right_shoulder_pitch_joint: 0.2
  left_shoulder_roll_joint: 0.2
  right_shoulder_roll_joint: -0.2
root_body: pelvis             # the floating base
anchor_body: torso_link
# The 14 tracked bodies (paper appendix "Reward terms"), in observation/reward order.
tracked_bodies: [pelvis, left_hip_roll_link, left_knee_link, left_ankle_roll_link,
  right_hip_roll_link, right_knee_link, right_ankle_roll_link, torso_link,
  left_shoulder_roll_link, left_elbow_link, left_wrist_yaw_link,
  right_shoulder_roll_link, right_elbow_link, right_wrist_yaw_link]
ee_bodies: [left_ankle_roll_link, right_ankle_roll_link, left_wrist_yaw_link, right_wrist_yaw_link]
feet_bodies: [left_ankle_roll_link, right_ankle_roll_link]
kick_foot: right_ankle_roll_link
support_foot: left_ankle_roll_link
hand_bodies: [left_wrist_roll_link, right_wrist_roll_link]   # hand-floor contacts are not "undesired"
feet_sites: [left_foot, right_foot]
imu_site: imu_in_pelvis
