# @package _global_
# Paper Table "Simulation results and ablations", PPO rows; baselines.md section 5a: pure PPO on RoboNaldo's
# environment with its task and regularisation rewards (the stage's w_task, w_reg) and no motion-tracking reward
# or reference input, from the default pose and a random policy (`stage.init_from_stage=null`), with RoboNaldo's
# PPO settings. No reference, so no Stage-3 interface (its kick trigger drives the reference clock).
defaults:
  - /method/robonaldo@method
  - override /observation: no_reference
  - override /events: default_pose
  - _self_
method:
  name: ppo
  use_reference: false
  removes: [planner]
  groups: {observation: no_reference, events: default_pose}
