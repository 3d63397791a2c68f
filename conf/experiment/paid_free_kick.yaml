# @package _global_
# Paper Table "Simulation results and ablations", row 3: PAiD
defaults:
  - override /regime: free_kick
# Budget: S1 (paid): train.max_iterations; S2 (paid): train.max_iterations.
experiment:
  row: paid_free_kick
  order: 3
  label: "PAiD"
  section: main_free_kick
  regime: free_kick
  # PAiD's stages I and II
  chain: [{stage: 1, method: paid, ablation: none}, {stage: 2, method: paid, ablation: none}]
  alive: terminations   # experiment.alive: the stage's terminations end an episode as not alive (or: fall)
  paper: {success_05: 8.2, success_10: 19.5, shot_error: 1.85, peak_speed: 4.986, contact: 67.7, alive: 67.3, success_05_std: 0.7, success_10_std: 0.5, shot_error_std: 0.026, peak_speed_std: 0.017, contact_std: 0.3, alive_std: 0.5}
