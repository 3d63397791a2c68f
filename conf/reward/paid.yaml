# PAiD (Kong et al. 2026) rewards, re-implemented from the formulas of baselines.md section 2.2 (its code is
# CC BY-NC: no code copied). Absolute weights (method=paid sets method.reward_weights=table: no stage group weights,
# sigma_alpha, reward_scales or proximity relaxation). Stage I (stage=1) tracks the reference; Stage II (stage=2, and
# stage=3 for the moving-ball row) changes the tracking and adds the kick terms (`stages`). The destination is
# RoboNaldo's target point (baselines.md section 2.4), its reward stays direction-only.
name: paid
scale_by_dt: true
motion:
  motion_anchor_pos:   {weight: 1.0, sigma: 0.3, stages: [1]}     # Stage II: weight 0 (the robot may translate)
  motion_anchor_ori:   {weight: 1.0, sigma: 0.4}
  motion_body_pos:     {weight: 1.0, sigma: 0.3, stages: [1]}
  # Stage II: body position of the non-ankle bodies, and a foot-position term
  motion_body_pos_non_ankle:
    fn: motion_body_pos
    weight: 1.0
    sigma: 0.3
    stages: [2, 3]
    params: {bodies: [pelvis, left_hip_roll_link, left_knee_link, right_hip_roll_link, right_knee_link, torso_link,
                      left_shoulder_roll_link, left_elbow_link, left_wrist_yaw_link, right_shoulder_roll_link,
                      right_elbow_link, right_wrist_yaw_link]}
  motion_feet_pos:
    fn: motion_body_pos
    weight: 1.0
    sigma: 0.3
    stages: [2, 3]
    params: {bodies: [left_ankle_roll_link, right_ankle_roll_link]}
  motion_body_ori:     {weight: 1.0, sigma: 0.4}
  motion_body_lin_vel: {weight: 1.0, sigma: 1.0}
  motion_body_ang_vel: {weight: 1.0, sigma: 3.14}
task:
  target_point_proximity:            {weight: 1.0, stages: [2, 3], params: {sigma: 4.0}}
  target_point_contact:              {weight: 50.0, stages: [2, 3]}
  sideways_kick:                     {weight: 50.0, stages: [2, 3], params: {axis: [0.0, 1.0, 0.0]}}   # right kick: +y
  ball_velocity_direction_alignment: {weight: 30.0, stages: [2, 3], params: {sigma: 0.8, steps: 5}}
  ball_speed_reward:                 {weight: 10.0, stages: [2, 3], params: {sigma: 1.2, steps: 5}}
reg:
  action_rate:        {weight: -0.1, params: {max_value: 100.0}}
  joint_limit:        {weight: -10.0}
  undesired_contacts: {weight: -0.1}
  waist_action_rate:
    fn: action_rate
    weight: -0.25
    stages: [2, 3]
    params: {joints: [waist_yaw_joint, waist_roll_joint, waist_pitch_joint]}
  flat_orientation_l2: {weight: -1.0, stages: [2, 3]}                   # pelvis tilt
  feet_separation:     {weight: 0.2, stages: [2, 3], params: {min_distance: 0.24, sigma: 0.5}}
# The shot state's bookkeeping (no PAiD term reads it): RoboNaldo's values of reward/default.yaml.
goal_burst_steps: 10
goal_reset_delay_steps: 100
feet_min_contact_s: 0.25
