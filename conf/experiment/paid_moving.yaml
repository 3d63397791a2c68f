# @package _global_
# Paper Table "Simulation results and ablations", row 9: PAiD
defaults:
  - override /regime: moving
# Budget: S1 (paid): train.max_iterations; S3 (paid): train.max_iterations. 2 trained stages up to stage 3: fewer iterations in all than the full chain's 3.
experiment:
  row: paid_moving
  order: 9
  label: "PAiD"
  section: main_moving
  regime: moving
  # PAiD's stage I, then stage II on moving balls
  chain: [{stage: 1, method: paid, ablation: none}, {stage: 3, method: paid, ablation: none}]
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 3.5, success_10: 9.3, shot_error: 2.149, peak_speed: 5.03, contact: 50.6, alive: 48.1, success_05_std: 0.4, success_10_std: 0.6, shot_error_std: 0.034, peak_speed_std: 0.005, contact_std: 0.6, alive_std: 0.5}
