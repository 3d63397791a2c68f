# @package _global_
# Paper Table "Simulation results and ablations", PPO rows; baselines.md section 5a: pure PPO on RoboNaldo's
# environment with its task and regularisation rewards (the stage's w_task, w_reg) and no motion-tracking reward
# or reference input, from the default pose and a random policy (`stage.init_from_stage=null`), with RoboNaldo's
# PPO settings. No reference, so no Stage-3 interface (its kick trigger drives the reference clock).
# Terminations: the stage's (termination/default: anchor and end-effector height against the reference, anchor
# orientation), although this method never observes the reference. A policy that does not follow the kick is ended
# as the reference's right ankle rises (0.56 m at frames 272-283); the paper's PPO row (alive 0.0 %) suggests it did
# the same. Evaluation's alive is this rule too (the row files' experiment.alive: terminations; `fall` evaluates with
# eval.fall_terminations instead): not ended by a termination before the time-out.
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
