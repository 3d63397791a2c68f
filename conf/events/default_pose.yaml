# Resets of a method that learns without the reference (baselines.md section 5a: "train from scratch with
# default-pose init, no reference-state init"): every episode starts at the reference's first frame in the
# default standing pose, at rest, with BeyondMimic's position, heading and joint noise (as events/default.yaml).
name: default_pose
start_frame: {fn: fixed_start_frame, params: {frame: 0}}
robot_state:
  fn: default_pose_init
  params: {pos_xy: 0.05, yaw: 0.2, joint_pos: 0.1}
ball: ${stage.ball}
target: {fn: goal_area_target}
# Training episodes, as events/default.yaml's.
episodes: {kick_entry_jitter: true, goal_round_reset: true, episode_records: false}
