# PAiD's policy observation (baselines.md section 2.1, 160 dims, no history: the LSTM carries the past): the
# reference joints (58), projected gravity, the reference anchor's angular velocity, base angular velocity, joints
# relative to default, joint velocities, last action (29 each), and the ball and destination in the pelvis frame.
# Noise as PAiD's code; ball and destination as RoboNaldo's (PAiD's Stage-III noise model is not released). The
# critic adds the anchor pose, body poses in the base frame and base linear velocity: 160 + 3 + 6 + 42 + 84 + 3 = 298.
# Deviation: the ball and destination are observed from Stage I on (PAiD adds them in Stage II), so that Stage II
# starts from Stage I's network with the same input layout.
name: paid
history: 1
actor_dim: 160
critic_dim: 298
actor:
  ref_joint_pos: {}
  ref_joint_vel: {}
  projected_gravity:    {noise: 0.05}
  ref_anchor_ang_vel_b: {}
  base_ang_vel:         {noise: 0.2}
  joint_pos_rel:        {noise: 0.01}
  joint_vel:            {noise: 0.5}
  last_action: {}
  ball_pos_b:           {noise: 0.03, params: {frame_body: pelvis}}
  target_pos_b:         {noise: 0.1, params: {frame_body: pelvis}}
critic_extra:
  anchor_pos_b: {}
  anchor_ori_b: {}
  body_pos_b: {}
  body_ori_b: {}
  base_lin_vel: {}
