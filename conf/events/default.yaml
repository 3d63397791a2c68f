# Reset samplers of training episodes, functions of robonaldo/task/events.py. An evaluation regime (conf/regime)
# replaces some of them with its own.
name: default
start_frame: {fn: sampled_start_frame}        # motion.sampling: adaptive | uniform | start
# Reference-state initialisation with BeyondMimic's noise (the paper follows BeyondMimic for Stage 1).
robot_state:
  fn: reference_state_init
  params: {pos_xy: 0.05, pos_z: 0.01, roll_pitch: 0.1, yaw: 0.2, lin_vel: [0.5, 0.5, 0.2],
           ang_vel: [0.52, 0.52, 0.78], joint_pos: 0.1}
# The stage's ball (Table "Three-stage curriculum"), sampled as conf/stage says.
ball: ${stage.ball}
target: {fn: goal_area_target}               # uniform on the goal plane's target area (scene.target_area)
# Training episodes: the kick entry jittered, a scored round reset, no per-episode records.
episodes: {kick_entry_jitter: true, goal_round_reset: true, episode_records: false}
