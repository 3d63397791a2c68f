# Paper appendix Table "Reward terms". r = w_motion r_motion + w_task r_task + w_reg r_reg (Sec. "Reward Design"),
# with the stage weights from conf/stage. Each term is one function of robonaldo/rewards.py with the same name.
# sigma: base std sigma_0 (tracking: divided by stage.sigma_alpha). stage3_scale: the "(1.0/x)" per-stage scale.
# scale_by_dt: every term is multiplied by the control step (0.02 s), as in Isaac Lab / mjlab.
scale_by_dt: true
motion:
  motion_anchor_pos:    {weight: 0.1, sigma: 0.3}
  motion_anchor_ori:    {weight: 0.5, sigma: 0.4}
  motion_body_pos:      {weight: 1.0, sigma: 0.3}
  motion_body_ori:      {weight: 1.0, sigma: 0.4}
  motion_body_lin_vel:  {weight: 1.0, sigma: 1.0}
  motion_body_ang_vel:  {weight: 1.0, sigma: 3.14159265}
  motion_feet_lin_vel:  {weight: 1.0, sigma: 1.0}
task:
  error_ball_to_target:           {weight: 5.0, sigma: 0.5}
  predicted_error_ball_to_target: {weight: 10.0, sigma: 1.0}
  goal_reward_burst:              {weight: 300.0}
  robot_ball_contact:             {weight: 2.0}
  contact_orientation:            {weight: 1.0}
  ankle_ball_distance:            {weight: 1.0}
  torso_ball_distance:            {weight: 1.5}
  ball_velocity:                  {weight: 0.5}
  alive:                          {weight: 0.5}
reg:
  action_rate:         {weight: -0.1, stage3_scale: 1.5}
  action_smoothness:   {weight: -1.0e-5, stage3_scale: 2.0}
  feet_slip:           {weight: -1.0e-2}
  no_fly:              {weight: -0.2, stage3_scale: 1.25}
  joint_velocity:      {weight: -1.0e-5}
  joint_torque:        {weight: -2.0e-7}
  joint_limit:         {weight: -10.0, stage3_scale: 1.5, always_active: true}
  undesired_contacts:  {weight: -0.1}
  feet_contact_time:   {weight: -0.05, stage3_scale: 1.2}
# Term parameters the table names but does not give are taken from the official code (section 2 of
# official-robonaldo-code.md): the goal burst length and delay, and the interaction reward's constants.
goal_burst_steps: 10
goal_burst_delay_steps: 100
feet_min_contact_s: 0.25   # s, feet_contact_time penalises lift-off after a shorter contact (official code)
interaction:
  sigma_f: 1.0          # m, R_contact length scale
  sigma_g: 2.0          # m, R_goal scale
  v_min: 2.0            # m/s, R_vel offset
  f_thresh: 2.0         # N, R_force saturation
  distance_sigma: 0.5   # m, ankle-ball and torso-ball distance terms (official code)
  torso_ball_offset: 0.3  # m, torso-ball distance term offset (official code)
