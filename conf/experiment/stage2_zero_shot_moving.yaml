# @package _global_
# Paper Table "Simulation results and ablations", row 10: Stage~2 zero-shot
defaults:
  - override /regime: moving
# Budget: S1 (robonaldo): train.max_iterations; S2 (robonaldo): train.max_iterations.
experiment:
  row: stage2_zero_shot_moving
  order: 10
  label: "Stage~2 zero-shot"
  section: main_moving
  regime: moving
  # the Stage-2 policy evaluated on moving balls
  chain: [{stage: 1, method: robonaldo, ablation: none}, {stage: 2, method: robonaldo, ablation: none}]
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 1.9, success_10: 7.2, shot_error: 3.159, peak_speed: 4.25, contact: 15.3, alive: 37.4, success_05_std: 0.1, success_10_std: 0.1, shot_error_std: 0.003, peak_speed_std: 0.009, contact_std: 0.4, alive_std: 0.2}
