# @package _global_
# Paper Table "Simulation results and ablations", row 8: AMP
defaults:
  - override /regime: moving
# Budget: S3 (amp): 3 x train.max_iterations (the 3 stages it replaces).
experiment:
  row: amp_moving
  order: 8
  label: "AMP"
  section: main_moving
  regime: moving
  # AMP from a random policy on the moving-ball task, the budget of stages 1+2+3 (baselines.md 5b)
  chain: [{stage: 3, method: amp, ablation: none, budget: 3}]
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 0.9, success_10: 3.5, shot_error: 3.575, peak_speed: 4.334, contact: 12.5, alive: 15.7, success_05_std: 0.1, success_10_std: 0.1, shot_error_std: 0.015, peak_speed_std: 0.012, contact_std: 0.2, alive_std: 0.3}
