# Stage 2 "Adapt" (paper Table "Three-stage curriculum").
id: 2
name: adapt
w_motion: 1.0
w_task: 0.8
w_reg: 0.2
w_loco: 0.0               # Stage 3's locomotion terms are off
sigma_alpha: 2.0
ball_spawn_xy: 0.75       # m, +- around the nominal ball
ball_speed_xy: 0.1        # m/s
eef_dz_termination: 0.5
anchor_dz_termination: 0.5
shot_threshold: 0.5
init_from_stage: 1
# The training ball: around the motion's nominal ball within +-ball_spawn_xy, rolling at U(0, ball_speed_xy).
ball: {fn: stage_ball, params: {spawn_xy: "${stage.ball_spawn_xy}", speed_xy: "${stage.ball_speed_xy}"}}
