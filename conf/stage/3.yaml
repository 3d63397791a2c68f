# Stage 3 "Generalize" (paper Table "Three-stage curriculum", appendix "Heuristic planner",
# Eq. prox_relax and Table "Proximity-based tracking relaxation scales").
id: 3
name: generalize
w_motion: 1.0             # kick / stabilisation mode
w_motion_loco: 0.1        # locomotion mode
w_task: 1.0
w_reg: 0.25
sigma_alpha: 2.0
# Table "Reward terms": the Stage-3 "(1.0/x)" scale of each regulariser.
reward_scales: {action_rate: 1.5, action_smoothness: 2.0, no_fly: 1.25, joint_limit: 1.5, feet_contact_time: 1.2}
ball_spawn_xy: 1.0
ball_speed_xy: 5.0
eef_dz_termination: 0.5
anchor_dz_termination: 0.5
shot_threshold: 0.35
init_from_stage: 2
proximity_relaxation:
  enabled: true
  d_near: 0.35
  d_far: 1.0
  mu:
    motion_anchor_pos: 0.10
    motion_anchor_ori: 0.60
    motion_body_pos: 0.20
    motion_body_ori: 0.60
    motion_body_lin_vel: 0.20
    motion_body_ang_vel: 0.30
    motion_feet_lin_vel: 0.05
planner:
  enabled: true
  horizon_s: 0.4          # T_h
  r_thr: 0.25             # m
  h_max: 0.75             # m
  tau_kick: 240           # frame
  window: 10              # +- frames
  p_offset: [0.15, -0.1]  # m, foot-strike offset in the body frame
