# Stage 3 "Generalize" (paper Sec. "Stage 3: Task Generalization", Table "Three-stage curriculum", appendix
# "Heuristic planner", Eq. prox_relax and Table "Proximity-based tracking relaxation scales").
id: 3
name: generalize
w_motion: 1.0             # kick and stabilization modes
w_motion_loco: 0.1        # locomotion mode ("discounted motion-tracking rewards")
w_task: 1.0
w_reg: 0.25
# "Stage 3 additionally activates velocity-tracking and feet air-time locomotion terms" (reward.loco); they track
# the planner's command, so ablation=no_planner has none.
w_loco: 1.0
sigma_alpha: 2.0
# Table "Reward terms": the Stage-3 "(1.0/x)" scale of each regulariser.
reward_scales: {action_rate: 1.5, action_smoothness: 2.0, no_fly: 1.25, joint_limit: 1.5, feet_contact_time: 1.2}
ball_spawn_xy: 1.0        # m, +- around the nominal ball (the table's +-1.0, read as +-1.0 m)
ball_speed_xy: 5.0        # m/s, launch speed U(0, 5)
eef_dz_termination: 0.5
anchor_dz_termination: 0.5
shot_threshold: 0.35      # m, d_threshold in Stage 3
init_from_stage: 2
# The training ball: launched at U(0, ball_speed_xy) toward a random point within +-ball_spawn_xy of the nominal
# ball, with randomized arrival timing. Not given by the paper: incoming directions
# within +-90 deg of straight at the robot and arrival 0.95-1.2 s after the episode starts (the official code's
# come_t; its ball also comes toward the robot).
ball:
  fn: regime_ball
  params: {half_width: "${stage.ball_spawn_xy}", speed: [0.0, "${stage.ball_speed_xy}"], incoming_half_angle_deg: 90.0, arrival_s: 1.075,
           arrival_jitter_s: 0.125}
# Eq. prox_relax: g_i(d) = mu_i + (1 - mu_i) clamp((d - d_near) / (d_far - d_near), 0, 1) multiplies each
# motion-tracking term; d is the kick ankle's distance to the ball centre (the table's d_ball).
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
# Appendix "Heuristic planner" (robonaldo/task/planner.py, robonaldo/task/modes.py). The official code differs: it steers to
# the current ball (no velocity prediction), with a factor 0.25 * clip(d, 0.1, 2) instead of 1/2 min(d, 2), and its
# kick entry is one-sided (cf 245 .. +10 frames) instead of tau_kick +- window. We keep the paper's.
planner:
  enabled: true
  horizon_s: 0.4          # T_h
  r_thr: 0.25             # m
  h_max: 0.75             # m
  tau_kick: 240           # frame, the locomotion-kick boundary
  window: 10              # +- frames, the kick entry's adaptive-sampling window
  p_offset: [0.15, -0.1]  # m, foot-strike offset in the body (heading) frame
  max_step: 2.0           # m, the cap in p_des = p_anc + 1/2 min(|p~_b - p_anc|, 2) d_b
  # Not in the paper: the official code holds the clock at frame 0 while locomoting (jump_flag).
  loco_frame: 0
  # T_stab: the paper gives none; the official code's post-kick hold is 50 frames (kick_hold: "stable" once the
  # clock is 50 frames past its kick boundary). We hold the stabilization pose 50 steps after contact.
  t_stab: 50
