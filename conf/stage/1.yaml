# Stage 1 "Tracking" (paper Table "Three-stage curriculum").
id: 1
name: tracking
w_motion: 1.0
w_task: 0.0
# Table "Three-stage curriculum" gives w_reg = 0.0 for S1; the appendix prose says 0.2 "in Stages 1-2".
# We follow the table (the official code uses 0.05).
w_reg: 0.0
w_loco: 0.0               # Stage 3's locomotion terms are off
sigma_alpha: 1.0          # tracking sigma = sigma_0 / alpha (appendix "Reward terms": alpha = 2 in Stages 2-3)
ball_spawn_xy: 0.0        # no ball randomisation in Stage 1 ("---")
ball_speed_xy: 0.0        # m/s
eef_dz_termination: 0.25  # m, end-effector Delta p_z (BeyondMimic)
anchor_dz_termination: 0.25   # m; paper silent, official code 0.25 / 0.5 / 0.5
shot_threshold: 0.5       # m, d_threshold of the sparse goal signal
init_from_stage: null
# The training ball: around the motion's nominal ball within +-ball_spawn_xy, rolling at U(0, ball_speed_xy).
ball: {fn: stage_ball, params: {spawn_xy: "${stage.ball_spawn_xy}", speed_xy: "${stage.ball_speed_xy}"}}
