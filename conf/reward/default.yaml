# Paper appendix Table "Reward terms". r = w_motion r_motion + w_task r_task + w_reg r_reg (Sec. "Reward Design"):
# three term tables; each key is a function of robonaldo/task/rewards.py (or names one with `fn`), called with `params`.
# Effective weight = weight x the stage's group weight (conf/stage) x stage.reward_scales[term] (x dt).
# sigma: base std sigma_0, divided by stage.sigma_alpha. A term whose effective weight is 0 is not evaluated.
# scale_by_dt: every term is multiplied by the control step (0.02 s), as in Isaac Lab / mjlab.
name: default
scale_by_dt: true
motion:
  motion_anchor_pos:    {weight: 0.1, sigma: 0.3}
  motion_anchor_ori:    {weight: 0.5, sigma: 0.4}
  motion_body_pos:      {weight: 1.0, sigma: 0.3}
  motion_body_ori:      {weight: 1.0, sigma: 0.4}
  motion_body_lin_vel:  {weight: 1.0, sigma: 1.0}
  motion_body_ang_vel:  {weight: 1.0, sigma: 3.14159265}
  motion_feet_lin_vel:  {weight: 1.0, sigma: 1.0}
# Constants the table names but does not give come from the official code (official-robonaldo-code.md section 2).
task:
  error_ball_to_target:           {weight: 5.0, sigma: 0.5}
  predicted_error_ball_to_target: {weight: 10.0, sigma: 1.0}
  goal_reward_burst:              {weight: 300.0}
  # Eq. interact / Eq. factors: R_contact length sigma_f (m), R_goal scale sigma_g (m), R_vel offset v_min (m/s),
  # R_force saturation f_thresh (N)
  robot_ball_contact:             {weight: 2.0, params: {sigma_f: 1.0, sigma_g: 2.0, v_min: 2.0, f_thresh: 2.0}}
  contact_orientation:            {weight: 1.0, params: {sigma_f: 1.0}}
  ankle_ball_distance:            {weight: 1.0, params: {sigma: 0.5}}
  torso_ball_distance:            {weight: 1.5, params: {sigma: 0.5, offset: 0.3}}
  ball_velocity:                  {weight: 0.5}
  alive:                          {weight: 0.5}
reg:
  action_rate:         {weight: -0.1}
  action_smoothness:   {weight: -1.0e-5}
  feet_slip:           {weight: -1.0e-2}
  no_fly:              {weight: -0.2}
  joint_velocity:      {weight: -1.0e-5}
  joint_torque:        {weight: -2.0e-7}
  joint_limit:         {weight: -10.0, always_active: true}
  undesired_contacts:  {weight: -0.1}
  feet_contact_time:   {weight: -0.05}
# "constant for 10 steps on success (delay 100)": the burst lasts goal_burst_steps; goal_reset_delay_steps after a
# success the shot round is cleared (contact, minima, success) so a later shot can score again (official code).
# Training only: evaluation measures each episode's first round.
goal_burst_steps: 10
goal_reset_delay_steps: 100
feet_min_contact_s: 0.25   # s, feet_contact_time penalises lift-off after a shorter contact (official code)
# Stage 3's locomotion terms (x stage.w_loco; Sec. "Soccer shooting task reward": "Stage 3 additionally activates
# velocity-tracking and feet air-time locomotion terms"), active in locomotion mode only. The paper gives neither
# form nor weight; these are the official code's cmd_velocity_tracking and feet_air_time (its section 2).
loco:
  # exp(-|v_root,xy - v*|^2 / sigma^2), v* = gain min(|p_des,xy - p_anc,xy|, max_dist) towards p_des
  velocity_tracking: {weight: 1.0, params: {sigma: 0.5, gain: 0.7, max_dist: 1.0}}
  # sum over feet of (t_air - threshold) at first contact, while the command asks to move (> min_command m)
  feet_air_time:     {weight: 50.0, params: {threshold: 0.15, min_command: 0.01}}
